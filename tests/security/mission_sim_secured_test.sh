#!/usr/bin/env bash
# The main job secured: tests/system/mission_sim_test.sh (deploy/sim-local.yaml, every component a
# separate process) on the `secure` QoS set, each component with its own identity (the manifest's
# IPT_SEC_IDENTITY), ipt-missionctl as operator/missionctl; it must end DONE as it does unsecured.
# Meanwhile a plain participant on the same domain listens for GantryState (published by the
# actuator all along) and must receive nothing.
#   mission_sim_secured_test.sh BIN_DIR SOURCE_DIR DOMAIN
SEC_BIN=$1 SEC_ROOT=$2; source "$(dirname "$0")/lib.sh"
sec_init security_mission_sim "$3"
sec_pki --days 1 gantry-1/actuator vehicle-1/sensor vehicle-1/estimator vehicle-1/mission fleet/archive \
  node-1/node-sim gateway-1/bridge operator/missionctl
sec_start eavesdropper plain timeout 100 "$SEC_BIN/ipt-dds-probe" --domain "$SEC_DOMAIN" sub --role state --any-sample --timeout-s 90
IPT_QOS_SET=secure IPT_SEC_DIR="$SEC_TMP/pki" IPT_SEC_IDENTITY=operator/missionctl SYS_TEST_NAME=mission_sim_secured \
  "$SEC_ROOT/tests/system/mission_sim_test.sh" "$SEC_BIN" "$SEC_ROOT" "$SEC_DOMAIN"
rc=$?
sec_check "the secured main job passed (mission_sim_test.sh exit $rc)" [ $rc -eq 0 ]
sec_check "the plain eavesdropper received no GantryState" not_in_log eavesdropper "^got "
sec_finish
