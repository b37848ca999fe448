#!/usr/bin/env bash
# A participant with a valid identity but another component's permissions (the sensor's:
# TransmitterSample and MeasurementAnswer out, MeasurementRequest and GantryState in) cannot publish
# GantryCommand, MissionCommand or NodeDataAck: Access-Permissions refuses to create the writer
# ("topic not found in allow rule", Fast DDS Permissions.cpp check_create_datawriter), the real
# programs stop with an error, and the secured actuator executes nothing. Each refusal has its
# control: the identity the permissions grant the topic to creates the same writer and is obeyed.
#   permissions_test.sh BIN_DIR SOURCE_DIR DOMAIN
SEC_BIN=$1 SEC_ROOT=$2; source "$(dirname "$0")/lib.sh"
sec_init security_permissions "$3"
sec_pki gantry-1/actuator vehicle-1/sensor vehicle-1/estimator vehicle-1/mission fleet/archive operator/missionctl
cfg="$SEC_ROOT/deploy/configs"
common=(--domain "$SEC_DOMAIN" --profiles "$SEC_ROOT/deploy/qos/profiles.xml")
sec_start actuator gantry-1/actuator "$SEC_BIN/ipt-actuator" "${common[@]}" --config "$cfg/actuator-sim.yaml" --set vehicle_id=probe-0
sec_check "secured actuator up" sec_wait_log actuator "ipt-actuator: vehicle probe-0" 20

# GantryCommand as the sensor: ipt-dds-probe cannot create the writer.
sec_run gantry-as-sensor vehicle-1/sensor "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 5 --wait-match-s 5
sec_check "GantryCommand writer refused to the sensor identity (exit $SEC_RC)" [ "$SEC_RC" -ne 0 ]
sec_check "... by the permissions plugin" in_log gantry-as-sensor "ipt/GantryCommand topic not found in allow rule"
sleep 1
sec_check "the actuator executed nothing" not_in_log actuator "command [0-9]+ -> "
sec_run gantry-as-estimator vehicle-1/estimator "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 2 --wait-match-s 15
sec_check "control: the estimator identity's GantryCommand writer works (exit $SEC_RC)" [ "$SEC_RC" -eq 0 ]
sec_check "control: ... and the actuator obeys it" sec_wait_log actuator "command 2 -> " 5

# MissionCommand as the sensor: ipt-missionctl cannot create its writer; as the operator it can.
sec_start mission vehicle-1/mission "$SEC_BIN/ipt-mission" "${common[@]}" --config "$cfg/mission.yaml"
sec_check "secured mission up" sec_wait_log mission "ipt-mission ready" 20
sec_run mission-as-sensor vehicle-1/sensor "$SEC_BIN/ipt-missionctl" "${common[@]}" --wait-peer-s 5 abort
sec_check "MissionCommand writer refused to the sensor identity (exit $SEC_RC)" [ "$SEC_RC" -ne 0 ]
sec_check "... by the permissions plugin" in_log mission-as-sensor "ipt/MissionCommand topic not found in allow rule"
sec_run mission-as-operator operator/missionctl "$SEC_BIN/ipt-missionctl" "${common[@]}" --log-level info --wait-peer-s 15 abort --timeout 10
sec_check "control: the operator identity's MissionCommand reaches the mission" sec_wait_log mission "MissionCommand [0-9]+ kind" 10
# ipt-missionctl re-sends its command until answered: count distinct command ids.
ids=$(grep -oE "MissionCommand [0-9]+ kind" "$SEC_TMP/mission.log" | sort -u | wc -l)
sec_check "the sensor's attempt never reached it (distinct MissionCommands received: $ids)" [ "$ids" -eq 1 ]

# NodeDataAck as the sensor: ipt-node-archive (whose ack releases node data) cannot start; as the
# archive it can. The mission itself is refused the writer too (its ack is informational).
sec_run archive-as-sensor vehicle-1/sensor "$SEC_BIN/ipt-node-archive" "${common[@]}" --config "$cfg/node-archive.yaml" \
  --set archive.path="$SEC_TMP/a1.sqlite"
sec_check "NodeDataAck writer refused to the sensor identity (ipt-node-archive exit $SEC_RC)" [ "$SEC_RC" -ne 0 ]
sec_check "... by the permissions plugin" in_log archive-as-sensor "ipt/NodeDataAck topic not found in allow rule"
sec_check "the mission identity is refused NodeDataAck as well" in_log mission "ipt/NodeDataAck topic not found in allow rule"
sec_start archive fleet/archive "$SEC_BIN/ipt-node-archive" "${common[@]}" --config "$cfg/node-archive.yaml" \
  --set archive.path="$SEC_TMP/a2.sqlite"
sleep 3
sec_check "control: the archive identity runs ipt-node-archive" kill -0 "$SEC_PID_archive"
sec_check "control: ... with no security error" not_in_log archive "SECURITY Error"
sec_finish
