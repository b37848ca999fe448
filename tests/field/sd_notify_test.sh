#!/usr/bin/env bash
# The field-link executables speak sd_notify like a Type=notify unit expects: READY=1 once set up,
# WATCHDOG=1 repeatedly while the main loop turns (WATCHDOG_USEC set), STOPPING=1 on SIGTERM.
# A python3 datagram socket plays systemd's notify socket.
#   sd_notify_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
work=$(mktemp -d /tmp/ipt-field-notify-XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$work"' EXIT
trap 'exit 1' INT TERM
python3 - "$work/notify.sock" "$work/messages" <<'PY' &
import socket, sys, time
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(sys.argv[1]); s.settimeout(0.5)
end = time.time() + 20
with open(sys.argv[2], "w") as out:
    while time.time() < end:
        try:
            out.write(s.recv(4096).decode().replace("\n", " ") + "\n"); out.flush()
        except socket.timeout:
            pass
PY
pids+=($!)
for _ in $(seq 1 50); do [ -S "$work/notify.sock" ] && break; sleep 0.1; done
printf 'archive: {path: %s/a.sqlite}\n' "$work" > "$work/archive.yaml"
NOTIFY_SOCKET="$work/notify.sock" WATCHDOG_USEC=1000000 timeout 20 "$bin/ipt-node-archive" \
    --profiles "$profiles" --domain "$domain" --log-level warn --config "$work/archive.yaml" &
app=$!; pids+=($app)
sleep 4
kill -TERM "$app"; wait "$app"; rc=$?
sleep 1
ready=$(grep -c 'READY=1' "$work/messages"); dog=$(grep -c 'WATCHDOG=1' "$work/messages"); stop=$(grep -c 'STOPPING=1' "$work/messages")
echo "sd_notify: READY=$ready WATCHDOG=$dog STOPPING=$stop exit=$rc"
[ "$rc" -eq 0 ] && [ "$ready" -eq 1 ] && [ "$dog" -ge 4 ] && [ "$stop" -eq 1 ]
