#!/usr/bin/env bash
# Authentication (PKI-DH) refuses what it must:
#   - an expired identity certificate (issued by our identity CA, valid 2020-01-01..2020-02-01):
#     Fast DDS refuses it in validate_local_identity, the participant is never created;
#   - valid certificate but expired permissions (validity 2020-01..2020-02): refused the same way;
#   - an identity from another CA (a rogue PKI made by the same script, so everything else is well
#     formed): the participant starts, but the secured actuator refuses the handshake; its
#     commands match no reader and are executed by nobody;
#   - control: a valid identity from our CA with the same permissions is matched and obeyed.
#   auth_test.sh BIN_DIR SOURCE_DIR DOMAIN
SEC_BIN=$1 SEC_ROOT=$2; source "$(dirname "$0")/lib.sh"
sec_init security_auth "$3"
sec_pki gantry-1/actuator vehicle-1/estimator
sec_pki --start 20200101000000Z --end 20200201000000Z --not-before 2020-01-01T00:00:00 --not-after 2099-01-01T00:00:00 vehicle-9/estimator
sec_pki --not-before 2020-01-01T00:00:00 --not-after 2020-02-01T00:00:00 vehicle-8/estimator
sec_check "vehicle-9's certificate is expired" sh -c "! openssl x509 -in '$SEC_TMP/pki/vehicle-9/estimator/cert.pem' -noout -checkend 0 > /dev/null"
# The rogue: its own CAs (a PKI made by the same script), the same identity name and permissions:
# the only difference is who signed them.
"$SEC_ROOT/deploy/security/make-pki.sh" --out "$SEC_TMP/rogue" vehicle-1/estimator >> "$SEC_TMP/make-pki.log" 2>&1
cfg="$SEC_ROOT/deploy/configs"
common=(--domain "$SEC_DOMAIN" --profiles "$SEC_ROOT/deploy/qos/profiles.xml")
sec_start actuator gantry-1/actuator "$SEC_BIN/ipt-actuator" "${common[@]}" --config "$cfg/actuator-sim.yaml" --set vehicle_id=probe-0
sec_check "secured actuator up" sec_wait_log actuator "ipt-actuator: vehicle probe-0" 20

sec_run expired-cert vehicle-9/estimator "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 3 --wait-match-s 5
sec_check "expired certificate: no participant (exit $SEC_RC)" [ "$SEC_RC" -ne 0 ]
sec_check "... refused by PKI-DH validate_local_identity" in_log expired-cert "Function validate_local_identity"
sec_run expired-perm vehicle-8/estimator "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 3 --wait-match-s 5
sec_check "expired permissions: no participant (exit $SEC_RC)" [ "$SEC_RC" -ne 0 ]
sec_check "... refused at participant creation" in_log expired-perm "cannot create participant"

timeout 60 env IPT_QOS_SET=secure IPT_SEC_DIR="$SEC_TMP/rogue" IPT_SEC_IDENTITY=vehicle-1/estimator \
  "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 3 --wait-match-s 8 >> "$SEC_TMP/rogue.log" 2>&1
SEC_RC=$?
sec_check "identity from another CA: the participant starts but matches no reader (exit $SEC_RC)" \
  sh -c "[ $SEC_RC -eq 1 ] && grep -q 'no reader matched on ipt/GantryCommand' '$SEC_TMP/rogue.log'"
sleep 1
sec_check "the actuator executed nothing so far" not_in_log actuator "command [0-9]+ -> "

sec_run valid vehicle-1/estimator "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 3 --wait-match-s 15
sec_check "control: a valid identity is matched (exit $SEC_RC)" [ "$SEC_RC" -eq 0 ]
sec_check "control: ... and obeyed" sec_wait_log actuator "command 3 -> " 5
sec_finish
