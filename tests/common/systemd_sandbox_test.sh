#!/usr/bin/env bash
# The hardened units of deploy/systemd still work under systemd: systemd 252 becomes PID 1 of
# fresh pid/mount/uts/ipc/cgroup namespaces (like a container; nothing of the host's systemd
# state is used), the ipt account comes from ipt.sysusers.conf and its directories from
# ipt.tmpfiles.conf, and all 9 shipped units run with every sandbox line as shipped. Changed for
# the bench only: paths (build tree, configs here), no network-online.target/mosquitto, the
# discovery server on 127.0.0.1 (QoS set "field", UDPv4 on loopback only), the GRBL board is
# ipt-fake-grbl's pty (made root:dialout 0660 as udev makes a ttyUSB) and the LoRa modem
# ipt-node-sim's pty in /run/ipt. Checked: every unit reaches READY and stays up 2.5 watchdog
# periods without a restart, runs as ipt with no capabilities, NoNewPrivs and seccomp; data
# flows (fleet sees vehicle-1 over the discovery server; the bridge reads frames from the
# node sim's pty and the archive stores readings; the actuator talks GRBL on its pty), /metrics
# passes promtool (when installed), and every unit stops cleanly (exit 0, Result=success).
# Needs root, unshare, systemd not PID 1 and the cgroup v1 hybrid layout; else skips (77).
#   systemd_sandbox_test.sh BIN_DIR SOURCE_DIR DOMAIN DS_PORT
set -u
bin=$(realpath "${1:?BIN_DIR}"); src=$(realpath "${2:?SOURCE_DIR}"); domain=${3:?DOMAIN}; ds_port=${4:?DS_PORT}
skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root (namespaces, cgroups)"
[ "$(ps -o comm= -p 1)" != systemd ] || skip "systemd is PID 1 here: start the units with systemctl instead"
command -v unshare >/dev/null && command -v nsenter >/dev/null || skip "unshare/nsenter (util-linux) missing"
[ -x /lib/systemd/systemd ] && command -v systemd-sysusers >/dev/null || skip "systemd not installed"
for c in cpu cpuacct cpuset memory devices freezer blkio pids systemd unified; do
  [ -d /sys/fs/cgroup/$c ] || skip "no /sys/fs/cgroup/$c: only the cgroup v1 hybrid layout is handled"
done
command -v sqlite3 >/dev/null || skip "sqlite3 missing"
# A container may give root neither writable cgroups nor new pid/cgroup namespaces: probe both.
probe=/sys/fs/cgroup/pids/ipt-sandbox-probe-$$
mkdir "$probe" 2>/dev/null && rmdir "$probe" || skip "cannot create a cgroup under /sys/fs/cgroup (read-only or not delegated)"
unshare -C -m -p -f -u -i --mount-proc true 2>/dev/null || skip "unshare of cgroup/mount/pid namespaces is not permitted here"
# /run and /var/lib become private tmpfs inside (the host's state stays untouched)
case "$bin/ $src/" in */run/*|*/var/lib/*) skip "build or source tree under /run or /var/lib, which the namespace hides";; esac

work=$(mktemp -d /tmp/ipt-sandbox-XXXXXX); chmod 755 "$work"
cg=ipt-sandbox-$$
launcher=""
cleanup() {
  if [ -n "$launcher" ] && kill -0 "$launcher" 2>/dev/null; then
    kill -9 "$(pgrep -P "$launcher" | head -1)" 2>/dev/null  # the namespace's PID 1: the namespace dies with it
    sleep 1; kill -9 "$launcher" 2>/dev/null
  fi
  wait 2>/dev/null
  for c in cpu cpuacct cpuset memory devices freezer blkio pids systemd unified; do
    [ -d /sys/fs/cgroup/$c/$cg ] && find /sys/fs/cgroup/$c/$cg -depth -type d -exec rmdir {} + 2>/dev/null
  done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok   $*"; }

units="ipt-discovery ipt-fleet ipt-node-archive ipt-estimator ipt-mission ipt-sensor ipt-actuator ipt-node-sim ipt-bridge"
T=/run/ipt-test
# Inside: PID 1 of the namespaces, prepares a private world, then becomes systemd.
cat > "$work/inner.sh" <<EOF
#!/bin/bash
set -eu
mount -t tmpfs -o mode=755 tmpfs /sys/fs/cgroup
for c in cpu cpuacct cpuset memory devices freezer blkio pids; do
  mkdir /sys/fs/cgroup/\$c; mount -t cgroup -o \$c cgroup /sys/fs/cgroup/\$c
done
mkdir /sys/fs/cgroup/systemd; mount -t cgroup -o none,name=systemd cgroup /sys/fs/cgroup/systemd
mkdir /sys/fs/cgroup/unified; mount -t cgroup2 cgroup2 /sys/fs/cgroup/unified
mount -t tmpfs -o mode=755 tmpfs /run
mkdir -p $T /run/systemd/system; mount --bind $work $T
mount -t tmpfs -o mode=755 tmpfs /var/lib
mkdir -p $T/root/etc; cp /etc/passwd /etc/group /etc/shadow /etc/gshadow $T/root/etc/
systemd-sysusers --root=$T/root $src/deploy/systemd/ipt.sysusers.conf
for f in passwd group shadow gshadow; do mount --bind $T/root/etc/\$f /etc/\$f; done
systemd-tmpfiles --create $src/deploy/systemd/ipt.tmpfiles.conf
$bin/ipt-fake-grbl --link /run/ipt/grbl --path-file $T/grbl.path > $T/fake-grbl.log 2>&1 &
for i in \$(seq 50); do [ -s $T/grbl.path ] && break; sleep 0.1; done
chgrp dialout "\$(cat $T/grbl.path)"; chmod 660 "\$(cat $T/grbl.path)"
cp $T/units/* /run/systemd/system/
exec env -i container=ipt-test PATH=/usr/sbin:/usr/bin:/sbin:/bin /lib/systemd/systemd --system \
  --unit=ipt-test.target --log-level=notice
EOF
chmod +x "$work/inner.sh"

# Configs: the shipped ones, pointed at the bench's ptys and state directory.
mkdir -p "$work/cfg" "$work/units"
d=$src/deploy/configs
sed -e "s#<address>10.77.0.4</address><port>11811</port>#<address>127.0.0.1</address><port>$ds_port</port>#" \
    -e 's#<transport_id>field_udp</transport_id>#&<interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>#' \
    "$src/deploy/qos/profiles.xml" > "$work/cfg/profiles.xml"
# The site file every unit reads (EnvironmentFile= and IPT_SITE_FILE): deploy/site.env, pointed at
# the loopback discovery server and this test's domain.
sed -e "s/^IPT_DOMAIN_ID=.*/IPT_DOMAIN_ID=$domain/" -e "s/^IPT_DS_ADDRESS=.*/IPT_DS_ADDRESS=127.0.0.1/" \
    -e "s/^IPT_DS_PORT=.*/IPT_DS_PORT=$ds_port/" "$src/deploy/site.env" > "$work/cfg/site.env"
sed 's#port: "/dev/ttyUSB0"#port: "/run/ipt/grbl"#' "$d/actuator-grbl.yaml" > "$work/cfg/ipt-actuator.yaml"
printf 'store:\n  path: "/var/lib/ipt/bridge.sqlite"\ntransport:\n  backend: "serial"\n  serial_port: "/run/ipt/lora-modem"\ndds:\n  required_acker: "fleet-archive"\n' \
  > "$work/cfg/ipt-bridge.yaml"
sed 's#serial_link: "/tmp/ipt-lora-modem"#serial_link: "/run/ipt/lora-modem"#' "$d/node-sim-serial.yaml" > "$work/cfg/ipt-node-sim.yaml"
sed -e 's#^  port: 8780#  port: 0#' -e 's#^  port_file: ""#  port_file: "/var/lib/ipt/fleet.port"#' "$d/fleet.yaml" > "$work/cfg/ipt-fleet.yaml"
cp "$d/estimator.yaml" "$work/cfg/ipt-estimator.yaml"; cp "$d/mission.yaml" "$work/cfg/ipt-mission.yaml"
cp "$d/sensor-sim.yaml" "$work/cfg/ipt-sensor.yaml"; cp "$d/node-archive.yaml" "$work/cfg/ipt-node-archive.yaml"
chmod -R a+rX "$work/cfg"
# A tree under /tmp would be hidden by PrivateTmp=yes: bind it into the unit's private /tmp.
binds=""
case "$bin/ $src/" in /tmp/*|*" /tmp/"*) binds="BindReadOnlyPaths=$bin $src/deploy/systemd $src/components/physics/data\n";; esac
for u in "$src"/deploy/systemd/*.service; do
  n=$(basename "$u")
  sed -e "s#/usr/local/bin/#$bin/#g" -e "s#/usr/local/lib/ipt/#$src/deploy/systemd/#g" -e "s#/etc/ipt/#$T/cfg/#g" \
      -e 's/ mosquitto.service//g' -e 's/network-online.target ipt-discovery.service/ipt-discovery.service/' \
      -e '/^Wants=network-online.target$/d' -e '/^After=network-online.target$/d' \
      -e 's/^\[Unit\]$/[Unit]\nDefaultDependencies=no/' \
      -e "s#^\[Service\]\$#[Service]\n${binds}StandardOutput=append:$T/$n.log\nStandardError=inherit#" "$u" > "$work/units/$n"
done
printf '[Unit]\nDescription=ipt sandbox test\nDefaultDependencies=no\n' > "$work/units/ipt-test.target"
# inner.sh copies them to /run/systemd/system (a tmpfs there) before systemd starts.

for c in cpu cpuacct cpuset memory devices freezer blkio pids systemd unified; do mkdir /sys/fs/cgroup/$c/$cg; done
cat /sys/fs/cgroup/cpuset/cpuset.cpus > /sys/fs/cgroup/cpuset/$cg/cpuset.cpus
cat /sys/fs/cgroup/cpuset/cpuset.mems > /sys/fs/cgroup/cpuset/$cg/cpuset.mems
setsid sh -c "for c in cpu cpuacct cpuset memory devices freezer blkio pids systemd unified; do
                echo \$\$ > /sys/fs/cgroup/\$c/$cg/cgroup.procs; done
              exec unshare -C -m -p -f -u -i --mount-proc --propagation private $work/inner.sh" \
  > "$work/launch.log" 2>&1 < /dev/null &
launcher=$!
pid1=""
for _ in $(seq 100); do pid1=$(pgrep -P "$launcher" | head -1); [ -n "$pid1" ] && [ "$(ps -o comm= -p "$pid1")" = systemd ] && break; sleep 0.2; done
[ -n "$pid1" ] && [ "$(ps -o comm= -p "$pid1")" = systemd ] || { cat "$work/launch.log"; fail "systemd did not start"; exit 1; }
ns() { timeout 60 nsenter -t "$pid1" -m -p -C -u -i "$@"; }
for _ in $(seq 100); do [ "$(ns systemctl is-system-running 2>/dev/null)" = running ] && break; sleep 0.2; done
st=$(ns systemctl is-system-running 2>&1); [ "$st" = running ] || { cat "$work/launch.log"; fail "systemd is not running: $st"; exit 1; }
ok "systemd $(ns systemctl --version | head -1 | awk '{print $2}') is PID 1 of its namespaces"
st=$(ns stat -c '%U:%G %a' /var/lib/ipt /run/ipt | tr '\n' ' ')
[ "$st" = "ipt:ipt 750 ipt:ipt 750 " ] && ok "tmpfiles: /var/lib/ipt and /run/ipt are ipt:ipt 0750" || fail "tmpfiles made '$st'"

for u in $units; do
  ns systemctl start "$u" || fail "$u did not start: $(ns systemctl status "$u" --no-pager 2>&1 | tail -n 3)"
done
sleep 25  # 2.5 x WatchdogSec=10: a unit that stopped kicking its watchdog would have been restarted
for u in $units; do
  s=$(ns systemctl show -p ActiveState,SubState,NRestarts,MainPID,StatusText "$u" | sort | tr '\n' ' ')
  case "$s" in *"ActiveState=active "*"NRestarts=0 "*"SubState=running "*) ok "$u: $s";;
               *) fail "$u: $s"; ns tail -n 5 "$T/$u.service.log";; esac
  pid=$(ns systemctl show -p MainPID --value "$u")
  p=$(ns grep -E '^(Uid|CapEff|CapBnd|NoNewPrivs|Seccomp):' "/proc/$pid/status" | tr -s '\t ' ' ' | tr '\n' ';')
  ipt_uid=$(ns id -u ipt)
  case "$p" in "Uid: $ipt_uid $ipt_uid $ipt_uid $ipt_uid;CapEff: 0000000000000000;CapBnd: 0000000000000000;NoNewPrivs: 1;Seccomp: 2;") ;;
               *) fail "$u: process credentials '$p'";; esac
done
port=$(ns cat /var/lib/ipt/fleet.port 2>/dev/null)
vehicles=$(curl -s --max-time 5 "http://127.0.0.1:$port/api/vehicles")
case "$vehicles" in *'"vehicle-1"'*) ok "ipt-fleet (port $port) sees vehicle-1 through the discovery server";;
                    *) fail "ipt-fleet sees no vehicle-1: ${vehicles:0:200}";; esac
if command -v promtool >/dev/null; then
  out=$(curl -s --max-time 5 "http://127.0.0.1:$port/metrics" | promtool check metrics 2>&1) && [ -z "$out" ] &&
    ok "/metrics of the sandboxed monitor passes promtool" || fail "promtool: $out"
fi
ns grep -q "controller says 'Grbl" "$T/ipt-actuator.service.log" && ok "ipt-actuator talks GRBL on its root:dialout 0660 pty" ||
  fail "ipt-actuator never heard the controller: $(ns tail -n 3 "$T/ipt-actuator.service.log")"
ns grep -qE "frames ok=[1-9]" "$T/ipt-bridge.service.log" && ok "ipt-bridge reads frames from ipt-node-sim's pty in /run/ipt" ||
  fail "ipt-bridge got no frame: $(ns tail -n 3 "$T/ipt-bridge.service.log")"
n=$(ns sqlite3 /var/lib/ipt/node-archive.sqlite 'SELECT COUNT(*) FROM readings' 2>&1)
[ "${n:-0}" -gt 0 ] 2>/dev/null && ok "ipt-node-archive stored $n readings in its StateDirectory" || fail "archive readings: $n"
acl=$(ns cat /sys/fs/cgroup/devices/system.slice/ipt-actuator.service/devices.list | tr '\n' ' ')
case "$acl" in *"c 136:* rw"*) ok "ipt-actuator device ACL: $acl";; *) fail "ipt-actuator device ACL: $acl";; esac

ns systemctl stop $units
for u in $units; do
  s=$(ns systemctl show -p Result,ExecMainStatus "$u" | sort | tr '\n' ' ')
  [ "$s" = "ExecMainStatus=0 Result=success " ] || fail "$u stopped with $s"
done
[ $fails -eq 0 ] && ok "every unit stopped cleanly (exit 0)"
ns systemctl poweroff >/dev/null 2>&1
for _ in $(seq 100); do kill -0 "$launcher" 2>/dev/null || break; sleep 0.2; done
echo "systemd sandbox: $fails failure(s)"
[ $fails -eq 0 ]
