#!/usr/bin/env bash
# Two separate processes exchange typed samples through deploy/qos/profiles.xml.
#   smoke_test.sh BIN_DIR PROFILES ROLE DOMAIN [late]
# live: subscriber first, publisher waits for the match, every sample must arrive (stream: the last).
# late: publisher writes first and lingers; a late-joining subscriber must receive the last sample of
#       every instance (transient local state), for more instances than Fast DDS's default limit of 10.
set -u
bin=${1:?}; profiles=${2:?}; role=${3:?}; domain=${4:?}; mode=${5:-live}
probe="$bin/ipt-dds-probe"
common=(--profiles "$profiles" --domain "$domain" --log-level warn)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT

if [ "$mode" = late ]; then
  timeout 40 "$probe" "${common[@]}" pub --role "$role" --instances 12 --count 6 --period-s 0.02 \
      --wait-match-s 0 --linger-s 20 & pids+=($!)
  sleep 2   # the publisher has written everything before the reader exists
  timeout 30 "$probe" "${common[@]}" sub --role "$role" --instances 12 --count 6 --timeout-s 15
  rc=$?
else
  timeout 30 "$probe" "${common[@]}" sub --role "$role" --instances 2 --count 20 --timeout-s 20 &
  sub=$!; pids+=($sub)
  timeout 30 "$probe" "${common[@]}" pub --role "$role" --instances 2 --count 20 --period-s 0.02 \
      --wait-match-s 15 & pids+=($!)
  wait "$sub"; rc=$?
fi
echo "smoke $role $mode: exit $rc"
exit $rc
