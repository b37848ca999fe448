#!/usr/bin/env bash
# The shipped systemd units (deploy/systemd/) are valid and sandboxed:
#  - `systemd-analyze verify` prints nothing for any of them, with ExecStart pointed at the built
#    executables (so a renamed or unbuilt binary, a misspelt key or a bad value fails);
#  - `systemd-analyze security --offline=yes` rates each below MAX (4.0), and a copy of one unit
#    with its sandbox lines removed rates at or above MAX (so the score parsing can fail);
#  - the units that open a tty keep the host's /dev, allow the tty majors and add group dialout;
#    every ipt-discovery/mosquitto in After= is also in Wants=;
#  - ipt.sysusers.conf and ipt.tmpfiles.conf, applied by systemd-sysusers/systemd-tmpfiles to a
#    scratch root, make the ipt account and its state/runtime directories (ipt:ipt, 0750).
# systemd need not be PID 1: verify and --offline security read unit files only.
#   systemd_units_test.sh BIN_DIR UNIT_DIR [MAX]
set -u
bin=${1:?BIN_DIR}; units=${2:?UNIT_DIR}; max=${3:-4.0}
bin=$(realpath "$bin"); units=$(realpath "$units")  # ExecStart= and sysusers want absolute paths
for tool in systemd-analyze systemd-sysusers systemd-tmpfiles; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool not installed (Debian package systemd)"; exit 77; }
done
work=$(mktemp -d /tmp/ipt-units-XXXXXX)
trap 'rm -rf "$work"' EXIT
trap 'exit 1' INT TERM
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

shopt -s nullglob
unit_files=("$units"/*.service)
[ ${#unit_files[@]} -ge 9 ] || fail "expected the 9 units in $units, found ${#unit_files[@]}"
mkdir "$work/units"
for u in "${unit_files[@]}"; do
  sed -e "s#/usr/local/bin/#$bin/#g" -e "s#/usr/local/lib/ipt/#$units/#g" "$u" > "$work/units/$(basename "$u")"
done

# 1. verify: silent and exit 0.
out=$(cd "$work/units" && systemd-analyze verify --man=no ./*.service 2>&1); rc=$?
if [ $rc -ne 0 ] || [ -n "$out" ]; then fail "systemd-analyze verify (exit $rc): $out"; else
  echo "ok   systemd-analyze verify: ${#unit_files[@]} units, no message"; fi

# 2. security score of each unit.
score_of() {  # prints the overall exposure of unit file $1
  systemd-analyze security --offline=yes --no-pager "$1" 2>&1 |
    sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\) .*/\1/p'
}
for u in "$work"/units/*.service; do
  s=$(score_of "$u")
  if [ -z "$s" ]; then fail "$(basename "$u"): no exposure level in systemd-analyze security output"; continue; fi
  if awk -v s="$s" -v m="$max" 'BEGIN { exit !(s < m) }'; then
    echo "ok   $(basename "$u"): exposure $s < $max"
  else
    fail "$(basename "$u"): exposure $s >= $max"
    systemd-analyze security --offline=yes --no-pager "$u" 2>&1 | grep '✗'
  fi
done
# The unhardened unit of before (User/Group, NoNewPrivileges, ProtectSystem/Home, PrivateTmp
# only) must fail the same check, or the check measures nothing.
grep -vE '^(CapabilityBoundingSet|AmbientCapabilities|UMask|PrivateMounts|PrivateDevices|DevicePolicy|DeviceAllow|Protect(Kernel|Control|Clock|Hostname|Proc)|Restrict|LockPersonality|MemoryDenyWriteExecute|RemoveIPC|SystemCall)' \
  "$work/units/ipt-estimator.service" > "$work/unhardened.service"
s=$(score_of "$work/unhardened.service")
if [ -n "$s" ] && awk -v s="$s" -v m="$max" 'BEGIN { exit !(s >= m) }'; then
  echo "ok   control: the estimator unit without its sandbox lines rates $s >= $max"
else fail "control: the estimator unit without its sandbox lines rates '$s', expected >= $max"; fi

# 3. What the sandbox must leave: the tty for the units that open one; Wants= beside After=.
prop() { sed -n "s/^$2=//p" "$1"; }  # every value of key $2 in unit file $1
for name in ipt-actuator ipt-bridge; do
  u="$units/$name.service"
  [ "$(prop "$u" PrivateDevices)" != "yes" ] || fail "$name: PrivateDevices=yes would hide its serial tty"
  [ "$(prop "$u" DevicePolicy)" = "closed" ] || fail "$name: DevicePolicy is not closed"
  allow=$(prop "$u" DeviceAllow | tr '\n' ' ')
  for d in "char-ttyUSB rw" "char-ttyACM rw"; do
    case " $allow" in *" $d "*) ;; *) fail "$name: DeviceAllow lacks '$d' (has: $allow)";; esac
  done
  prop "$u" SupplementaryGroups | grep -qw dialout || fail "$name: not in group dialout (the ttys are root:dialout 0660)"
done
for u in "${unit_files[@]}"; do
  wants=" $(prop "$u" Wants | tr '\n' ' ') "
  for dep in $(prop "$u" After); do
    case "$dep" in ipt-*|mosquitto.service)
      case "$wants" in *" $dep "*) ;; *) fail "$(basename "$u"): After=$dep without Wants=$dep";; esac;;
    esac
  done
done
echo "ok   tty access and Wants= checked (failures above, if any)"

# 4. sysusers.d and tmpfiles.d into a scratch root (the tools resolve ipt from the root's passwd).
root="$work/root"; mkdir -p "$root/etc"
if ! out=$(systemd-sysusers --root="$root" "$units/ipt.sysusers.conf" 2>&1); then fail "systemd-sysusers: $out"; fi
entry=$(grep -s '^ipt:' "$root/etc/passwd")
IFS=: read -r _ _ uid gid _ home shell <<<"$entry"
[ -n "$entry" ] && [ "$home" = /var/lib/ipt ] && [ "$shell" = /usr/sbin/nologin ] && grep -q "^ipt:x:$gid:" "$root/etc/group" ||
  fail "sysusers: ipt account wrong: '$entry'"
if ! out=$(systemd-tmpfiles --root="$root" --create "$units/ipt.tmpfiles.conf" 2>&1); then fail "systemd-tmpfiles: $out"; fi
for d in /var/lib/ipt /run/ipt; do
  st=$(stat -c '%u:%g %a' "$root$d" 2>/dev/null)
  [ "$st" = "$uid:$gid 750" ] || fail "tmpfiles: $d is '$st', expected '$uid:$gid 750'"
done
[ $fails -eq 0 ] && echo "ok   sysusers made ipt ($uid:$gid), tmpfiles made /var/lib/ipt and /run/ipt"

echo "systemd units: $fails failure(s)"
[ $fails -eq 0 ]
