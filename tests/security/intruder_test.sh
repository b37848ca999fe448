#!/usr/bin/env bash
# An intruder without credentials (a plain Fast DDS participant: default QoS set, no identity) on
# the domain of a secured gantry and a secured mission is matched by nobody and obeyed by nobody:
#   - a secured ipt-actuator (sim driver) and a plain one listen for the same vehicle's GantryCommand;
#     the intruder's commands (ipt-dds-probe, reliable, it waits for a reader) reach the plain
#     actuator, which executes them (the observation works), and never the secured one;
#   - a peer with a valid identity and GantryCommand permission (the estimator's) is obeyed by the
#     secured actuator, and its encrypted commands are not seen by the plain one;
#   - a plain ipt-missionctl never finds the secured ipt-mission (exit 69) and the mission receives
#     no MissionCommand.
#   intruder_test.sh BIN_DIR SOURCE_DIR DOMAIN
SEC_BIN=$1 SEC_ROOT=$2; source "$(dirname "$0")/lib.sh"
sec_init security_intruder "$3"
sec_pki gantry-1/actuator vehicle-1/estimator vehicle-1/mission
cfg="$SEC_ROOT/deploy/configs"
common=(--domain "$SEC_DOMAIN" --profiles "$SEC_ROOT/deploy/qos/profiles.xml")
# Both gantries belong to vehicle "probe-0", the key ipt-dds-probe's commands carry.
sec_start actuator-secure gantry-1/actuator "$SEC_BIN/ipt-actuator" "${common[@]}" --config "$cfg/actuator-sim.yaml" --set vehicle_id=probe-0
sec_start actuator-plain plain "$SEC_BIN/ipt-actuator" "${common[@]}" --config "$cfg/actuator-sim.yaml" --set vehicle_id=probe-0
sec_check "secured actuator up" sec_wait_log actuator-secure "ipt-actuator: vehicle probe-0" 20
sec_check "plain actuator up" sec_wait_log actuator-plain "ipt-actuator: vehicle probe-0" 20

# The intruder: plain participant, 5 MOVE_TO commands once a reader matched.
sec_run intruder plain "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 5 --wait-match-s 10 --period-s 0.1
sec_check "the intruder's commands went out (a reader matched: the plain actuator; exit $SEC_RC)" [ "$SEC_RC" -eq 0 ]
sec_check "the plain actuator executed them (observation works)" sec_wait_log actuator-plain "^.*command 5 -> " 5
sleep 1
sec_check "the secured actuator executed none ($(count_log actuator-secure 'command [0-9]+ -> ') commands)" \
  not_in_log actuator-secure "command [0-9]+ -> "

# An authorised commander (the estimator's identity): ids 1..3 again, obeyed by the secured gantry only.
sec_run commander vehicle-1/estimator "$SEC_BIN/ipt-dds-probe" "${common[@]}" pub --role command --count 3 --wait-match-s 15 --period-s 0.1
sec_check "the estimator identity's commands matched a reader (exit $SEC_RC)" [ "$SEC_RC" -eq 0 ]
sec_check "the secured actuator executed them" sec_wait_log actuator-secure "command 3 -> " 5
sec_check "the plain actuator saw none of them (still 5 commands: $(count_log actuator-plain 'command [0-9]+ -> '))" \
  [ "$(count_log actuator-plain 'command [0-9]+ -> ')" -eq 5 ]

# MissionCommand from the intruder: a plain ipt-missionctl never finds the secured mission.
sec_start mission vehicle-1/mission "$SEC_BIN/ipt-mission" "${common[@]}" --config "$cfg/mission.yaml"
sec_check "secured mission up" sec_wait_log mission "ipt-mission ready" 20
sec_run missionctl plain "$SEC_BIN/ipt-missionctl" "${common[@]}" --log-level info --wait-peer-s 6 recharge --truth 0.5,0.5 --timeout 10
sec_check "the plain missionctl found no mission (exit $SEC_RC, 69 expected)" [ "$SEC_RC" -eq 69 ]
sec_check "the secured mission received no MissionCommand" not_in_log mission "MissionCommand [0-9]+ kind"
sec_finish
