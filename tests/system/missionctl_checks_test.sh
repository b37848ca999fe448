#!/usr/bin/env bash
# ipt-missionctl's bad values and peer wait (issue 12), real processes over DDS:
#  - every bad operator value is a usage error (64) naming the option and its bound, before
#    anything is sent: --energy 1e308, -1, nan; a 33-character --node
#    (MissionCommand.node_id is string<32>); --timeout nan;
#  - a key given twice in a config refuses to start (78) naming the key, the file and both lines,
#    for ipt-missionctl and ipt-mission; an id over its IDL bound in ipt-mission's config too;
#  - missionctl started before ipt-mission waits for it (a log line per 5 s attempt) and succeeds;
#    with nobody there it gives up after --wait-peer-s with 69 and says why.
#   missionctl_checks_test.sh BIN_DIR SOURCE_DIR DOMAIN
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init missionctl_checks "$3"
ctl() { timeout 60 "$SYS_BIN/ipt-missionctl" --domain "$SYS_DOMAIN" "$@" > "$SYS_TMP/ctl.out" 2>&1; echo $? > "$SYS_TMP/ctl.rc"; }
rc() { cat "$SYS_TMP/ctl.rc"; }
out() { cat "$SYS_TMP/ctl.out"; }

long_id=$(printf 'n%.0s' $(seq 1 33))
for bad in "--energy 1e308|--energy: '1e308': expected 0 (the mission's default) or a finite value in (0, 100000] J" \
           "--energy -1|--energy: '-1': expected 0" \
           "--energy nan|--energy: 'nan': expected 0" \
           "--node $long_id|--node: '$long_id' has 33 characters: expected 1..32 (the IDL bound of MissionCommand.node_id)" \
           "--timeout nan|--timeout: 'nan': expected a finite number in [1, 86400] s"; do
  args=${bad%%|*}; want=${bad#*|}
  # shellcheck disable=SC2086
  ctl --wait-peer-s 2 recharge $args
  sys_check "recharge $args: exit 64 ($(rc))" [ "$(rc)" = 64 ]
  sys_check "recharge $args: names the option and bound ($(head -n1 "$SYS_TMP/ctl.out"))" grep -qF -- "$want" "$SYS_TMP/ctl.out"
done

printf 'vehicle_id: vehicle-1\ntimeout_s: 60\nvehicle_id: vehicle-2\n' > "$SYS_TMP/dup.yaml"
ctl --config "$SYS_TMP/dup.yaml" status
sys_check "missionctl with a key given twice: exit 78 ($(rc))" [ "$(rc)" = 78 ]
sys_check "names the key, file and lines ($(out | tail -n1))" \
  grep -qF "$SYS_TMP/dup.yaml: line 3: duplicate key 'vehicle_id' (first given at line 1)" "$SYS_TMP/ctl.out"
printf 'faults:\n  startup_wait_s: 5\naligning:\n  timeout_s: 60\nfaults:\n  startup_wait_s: 50\n' > "$SYS_TMP/mdup.yaml"
timeout 30 "$SYS_BIN/ipt-mission" --domain "$SYS_DOMAIN" --config "$SYS_TMP/mdup.yaml" > "$SYS_TMP/m.out" 2>&1; r=$?
sys_check "ipt-mission with a key given twice: exit 78 ($r)" [ "$r" = 78 ]
sys_check "names the key in both copies of its section ($(tail -n1 "$SYS_TMP/m.out"))" \
  grep -qF "line 6: duplicate key 'faults.startup_wait_s' (first given at line 2)" "$SYS_TMP/m.out"
printf 'vehicle_id: %s\n' "v$long_id" > "$SYS_TMP/mlong.yaml"
timeout 30 "$SYS_BIN/ipt-mission" --domain "$SYS_DOMAIN" --config "$SYS_TMP/mlong.yaml" > "$SYS_TMP/m.out" 2>&1; r=$?
sys_check "ipt-mission with a 34-character vehicle_id: exit 78 ($r), not cut to 32" [ "$r" = 78 ]
sys_check "says the bound ($(tail -n1 "$SYS_TMP/m.out"))" grep -qF "expected 1..32 characters (34 given" "$SYS_TMP/m.out"

# Nobody there: bounded wait, then 69 with the reason.
t0=$(date +%s.%N)
ctl --wait-peer-s 6 status
t1=$(date +%s.%N)
sys_check "no ipt-mission: exit 69 ($(rc))" [ "$(rc)" = 69 ]
sys_check "after the bound, not before ($(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}') s >= 6 s)" \
  awk -v a="$t0" -v b="$t1" 'BEGIN{exit !(b-a >= 6 && b-a < 20)}'
sys_check "logged the attempts ($(grep -c 'waiting for ipt-mission' "$SYS_TMP/ctl.out"))" \
  grep -q "waiting for ipt-mission (vehicle vehicle-1) on domain $SYS_DOMAIN (attempt 2, 5 s of 6 s)" "$SYS_TMP/ctl.out"
sys_check "says why it gives up" grep -q "no ipt-mission for vehicle vehicle-1 on domain $SYS_DOMAIN within 6 s" "$SYS_TMP/ctl.out"

# missionctl first, ipt-mission 7 s later: the wait bridges the gap.
timeout 60 "$SYS_BIN/ipt-missionctl" --domain "$SYS_DOMAIN" --wait-peer-s 40 status > "$SYS_TMP/late.out" 2>&1 &
ctl_pid=$!
SYS_PIDS+=($ctl_pid)
sleep 7
sys_start mission "$SYS_BIN/ipt-mission" --domain "$SYS_DOMAIN" --config "$SYS_ROOT/deploy/configs/mission.yaml"
wait "$ctl_pid"; r=$?
cat "$SYS_TMP/late.out" >> "$SYS_TMP/missionctl.log"
sys_check "missionctl started 7 s before ipt-mission: exit 0 ($r)" [ "$r" = 0 ]
sys_check "it logged its wait ($(grep -m1 'waiting for' "$SYS_TMP/late.out"))" grep -q "waiting for ipt-mission .*(attempt 2, 5 s of 40 s)" "$SYS_TMP/late.out"
sys_check "and printed the mission's status" grep -q '^RESULT {' "$SYS_TMP/late.out"
sys_finish
