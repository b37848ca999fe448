#!/usr/bin/env bash
# ipt-launch supervision beyond "restart N times" (issue 12):
#  - backoff: failures in a row wait delay_s, 2 x, 4 x, ... capped at max_delay_s;
#  - budget reset: a child that ran stable_s before failing gets its whole budget back, so a
#    component that crashes once a day is not given up on after max_restarts days;
#  - watchdog: a real component (ipt-estimator, which pings sd_notify WATCHDOG=1 from its main
#    loop at half of WATCHDOG_USEC, as under a unit's WatchdogSec=) is left alone while it pings,
#    is killed and restarted within watchdog_s when frozen (SIGSTOP), and the new one is left alone;
#  - a child that never notifies is never killed by the watchdog (armed by the first ping);
#  - a WATCHDOG=1 sent by another process (systemd-notify from a shell) does not count for it.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init launch_watchdog_backoff "$3"
sys_wait() { local end=$(( $(date +%s) + $1 )); shift; while [ "$(date +%s)" -lt "$end" ]; do "$@" && return 0; sleep 0.1; done; return 1; }
cat > "$SYS_TMP/m.yaml" <<YAML
version: 1
defaults: {stop_timeout_s: 2}
components:
  - name: crasher
    executable: /bin/false
    restart: {policy: on-failure, max_restarts: 5, delay_s: 0.2, max_delay_s: 1}
  - name: daily
    executable: $SYS_TMP/daily.sh
    restart: {policy: on-failure, max_restarts: 1, delay_s: 0.1, stable_s: 1}
  - name: estimator
    executable: ipt-estimator
    args: [--log-level, warn]
    watchdog_s: 2
    restart: {policy: on-failure, max_restarts: 3, delay_s: 0.5}
  - name: quiet
    executable: $SYS_TMP/quiet.sh
    watchdog_s: 1
YAML
# (ipt-launch appends --domain N to every child: the shell scripts ignore it.)
printf '#!/bin/sh\nexec sleep 60\n' > "$SYS_TMP/quiet.sh"; chmod +x "$SYS_TMP/quiet.sh"
printf '#!/bin/sh\nsleep 1.2\nexit 3\n' > "$SYS_TMP/daily.sh"; chmod +x "$SYS_TMP/daily.sh"
timeout 40 "$SYS_BIN/ipt-launch" "$SYS_TMP/m.yaml" --domain "$SYS_DOMAIN" > "$SYS_TMP/out.log" 2>&1 &
launcher=$!
pid_of() { sed -n "s/.*started $1 (pid \([0-9]*\)).*/\1/p; s/.*started $1 (pid \([0-9]*\),.*/\1/p" "$SYS_TMP/out.log" | tail -n 1; }
sys_wait 10 grep -q "estimator: watchdog armed" "$SYS_TMP/out.log"
sleep 5   # 2.5 watchdog periods of pinging
sys_check "a pinging component is not killed (5 s at watchdog_s 2)" bash -c "! grep -q 'estimator (pid .*no WATCHDOG' '$SYS_TMP/out.log'"
first=$(pid_of estimator)
# Another process pings for it: must not count (the sender's pid is checked).
sock=$(tr '\0' '\n' < "/proc/$first/environ" | sed -n 's/^NOTIFY_SOCKET=//p')
kill -STOP "$first"
t0=$(date +%s.%N)
if command -v systemd-notify >/dev/null && [ -n "$sock" ]; then
  for _ in 1 2 3 4 5 6; do NOTIFY_SOCKET=$sock systemd-notify WATCHDOG=1 2>/dev/null; sleep 0.5; done &
fi
sys_wait 6 grep -q "estimator (pid $first): no WATCHDOG=1" "$SYS_TMP/out.log"
t1=$(date +%s.%N)
sys_check "a frozen component (SIGSTOP) is killed by the watchdog despite foreign pings ($(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}') s)" \
  grep -q "estimator (pid $first): no WATCHDOG=1 for 2.[0-9] s" "$SYS_TMP/out.log"
sys_wait 5 bash -c "[ \$(grep -c 'started estimator (pid' '$SYS_TMP/out.log') -ge 2 ]"
second=$(pid_of estimator)
sys_check "and restarted (pid $first -> ${second:-none})" bash -c "[ -n '$second' ] && [ '$second' != '$first' ] && kill -0 '$second'"
sleep 5
sys_check "the restarted one is left alone while it pings" bash -c "kill -0 '$second' && ! grep -q 'estimator (pid $second): no WATCHDOG' '$SYS_TMP/out.log'"
quiet=$(pid_of quiet)
sys_check "a child that never notifies is not killed by its watchdog (watchdog_s 1, 15 s up)" \
  bash -c "[ -n '$quiet' ] && kill -0 '$quiet' && ! grep -q 'quiet (pid [0-9]*): no WATCHDOG' '$SYS_TMP/out.log'"
delays=$(sed -n 's/.*restarting crasher in \([0-9.]*\) s.*/\1/p' "$SYS_TMP/out.log" | tr '\n' ' ')
sys_check "backoff: crasher waited 0.2 0.4 0.8 1.0 1.0 s (got '$delays')" [ "$delays" = "0.2 0.4 0.8 1.0 1.0 " ]
sys_check "after 5 quick failures the crasher is given up" grep -q "crasher exited with code 1" "$SYS_TMP/out.log"
dstarts=$(grep -c "started daily (pid" "$SYS_TMP/out.log")
sys_check "budget reset: 'daily' (max_restarts 1, stable_s 1, fails after 1.2 s) was started $dstarts times (>= 5)" [ "$dstarts" -ge 5 ]
sys_check "the reset is logged" grep -q "daily ran 1 s (>= stable_s 1 s) before failing: restart budget and delay reset" "$SYS_TMP/out.log"
kill -TERM "$launcher"; wait "$launcher"
sys_check "nothing left running" bash -c "! kill -0 '$second' 2>/dev/null"
sys_finish
