#!/usr/bin/env bash
# `ipt-bench dds-loop` end to end, briefly (50 rounds): it starts its echo, ipt-sensor and
# ipt-actuator, gets every round trip of the four paths answered (none lost), prints the table and
# the project/echo ratio, and leaves no process behind. Figures, not a timing assertion: the
# figures in the docs come from a long run (docs/results/README.md).
#   dds_loop_smoke_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
out=$(timeout 120 "$bin/ipt-bench" dds-loop --rounds 50 --profiles "$profiles" --domain "$domain" 2>&1)
rc=$?
echo "$out"
[ "$rc" -eq 0 ] || { echo "FAIL: ipt-bench dds-loop exited $rc"; exit 1; }
for path in "measurement, raw echo" "measurement, ipt-sensor" "gantry command, raw echo" "gantry command, ipt-actuator"; do
  line=$(printf '%s\n' "$out" | grep -F "$path ") || { echo "FAIL: no row for '$path'"; exit 1; }
  lost=$(echo "$line" | awk '{print $NF}')
  [ "$lost" = 0 ] || { echo "FAIL: '$path' lost $lost of 50"; exit 1; }
done
printf '%s\n' "$out" | grep -q "project / raw echo at p50: measurement [0-9.]*x, gantry command [0-9.]*x" ||
  { echo "FAIL: no ratio line"; exit 1; }
left=$(pgrep -f "domain $domain" | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: $left processes left on domain $domain"; pkill -f "domain $domain"; exit 1; }
echo "dds-loop smoke: PASS"
