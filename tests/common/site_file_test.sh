#!/usr/bin/env bash
# Tier 3: one site file for every process (issue 16). Real executables, real launcher:
#  - a component given --site takes its domain, QoS set and vehicle id from it (flags win);
#  - a bad site file (unknown key, key twice, bad value, set "field" without IPT_DS_ADDRESS),
#    set "field" without any site or IPT_DS_ADDRESS, and (root) a discovery server this host has
#    no route to: exit 78 with a message naming what is wrong;
#  - the discovery-server wrapper reads the same file (78 without the address, or with one this
#    host does not have);
#  - ipt-launch --site: every child gets IPT_SITE_FILE, starts in IPT_STATE_DIR, its output is
#    appended to IPT_LOG_DIR/<name>.log, both folders are created; --dry-run prints them.
#   site_file_test.sh BIN_DIR SOURCE_DIR DOMAIN
set -u
bin=${1:?}; src=${2:?}; domain=${3:?}
work=$(mktemp -d /tmp/ipt-site-test-XXXXXX)
trap 'rm -rf "$work"' EXIT
fails=0
ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
# expect_78 WHAT PATTERN CMD...: exits 78 and its output contains PATTERN.
expect_78() {
  local what=$1 pat=$2; shift 2
  local out rc
  out=$(timeout 20 "$@" 2>&1); rc=$?
  if [ "$rc" = 78 ] && grep -qF -- "$pat" <<< "$out"; then ok "$what: exit 78, '$pat'"
  else fail "$what: exit $rc, output: $(tail -n 3 <<< "$out")"; fi
}
cfg="$src/deploy/configs/sensor-sim.yaml"
prof=(--profiles "$src/deploy/qos/profiles.xml")

# A one-host site (QoS set "") on this test's domain, vehicle-7.
printf 'IPT_DOMAIN_ID=%s\nIPT_QOS_SET=""\nIPT_VEHICLE_ID=vehicle-7\nIPT_STATE_DIR=%s/state\nIPT_LOG_DIR=%s/log\n' \
  "$domain" "$work" "$work" > "$work/one.env"
out=$(timeout 4 "$bin/ipt-sensor" "${prof[@]}" --config "$cfg" --site "$work/one.env" 2>&1)
grep -q "vehicle vehicle-7 driver sim at .* domain $domain" <<< "$out" &&
  ok "ipt-sensor --site: vehicle id and domain from the site file" || fail "ipt-sensor --site: $(head -n 3 <<< "$out")"
out=$(IPT_SITE_FILE="$work/one.env" timeout 4 "$bin/ipt-sensor" "${prof[@]}" --config "$cfg" --set vehicle_id=vehicle-8 2>&1)
grep -q "vehicle vehicle-8 driver sim at .* domain $domain" <<< "$out" &&
  ok "IPT_SITE_FILE works like --site, and --set wins over the site" || fail "IPT_SITE_FILE + --set: $(head -n 3 <<< "$out")"

printf 'IPT_DOMAIN_ID=%s\nIPT_DS_ADDRESS=127.0.0.1\nIPT_COLOUR=blue\n' "$domain" > "$work/unknown.env"
expect_78 "unknown key" "unknown.env:3: unknown key IPT_COLOUR" "$bin/ipt-sensor" "${prof[@]}" --site "$work/unknown.env"
printf 'IPT_DOMAIN_ID=1\nIPT_DS_ADDRESS=127.0.0.1\nIPT_DOMAIN_ID=2\n' > "$work/twice.env"
expect_78 "key twice" "twice.env:3: IPT_DOMAIN_ID is given twice" "$bin/ipt-estimator" "${prof[@]}" --site "$work/twice.env"
printf 'IPT_DOMAIN_ID=%s\n' "$domain" > "$work/nods.env"
expect_78 "set field, no address" "IPT_DS_ADDRESS is not set" "$bin/ipt-mission" "${prof[@]}" --site "$work/nods.env"
printf 'IPT_DS_ADDRESS=10.77.0.256\n' > "$work/badip.env"
expect_78 "bad address" "not a dotted IPv4 address" "$bin/ipt-missionctl" "${prof[@]}" --site "$work/badip.env" status
expect_78 "missing site file" "cannot be read" "$bin/ipt-node-archive" "${prof[@]}" --site "$work/absent.env"
expect_78 "set field without a site" "is a discovery-server client: the discovery server's address is not set" \
  env -u IPT_DS_ADDRESS -u IPT_SITE_FILE "$bin/ipt-sensor" "${prof[@]}" --config "$cfg" --qos-set field --domain "$domain"
expect_78 "launcher, bad site" "unknown key IPT_COLOUR" "$bin/ipt-launch" "$src/deploy/field-sim.yaml" --host vehicle \
  --site "$work/unknown.env" --dry-run
if [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
  # A network namespace with only lo (down): no route to any discovery server.
  printf 'IPT_DOMAIN_ID=%s\nIPT_DS_ADDRESS=10.77.0.4\n' "$domain" > "$work/far.env"
  expect_78 "unroutable discovery server" "discovery server 10.77.0.4:11811 (IPT_DS_ADDRESS, IPT_DS_PORT) is unreachable from this host: Network is unreachable" \
    unshare -n "$bin/ipt-sensor" "${prof[@]}" --config "$cfg" --site "$work/far.env"
else
  echo "skip unroutable discovery server (needs root for unshare -n)"
fi

# The discovery-server wrapper.
w="$src/deploy/systemd/ipt-discovery-server.sh"
expect_78 "wrapper, site without the address" "IPT_DS_ADDRESS is not set: set it in the site file ($work/nods.env)" \
  env -u IPT_DS_ADDRESS TMPDIR="$work" sh "$w" --site "$work/nods.env"
printf 'IPT_DOMAIN_ID=%s\nIPT_DS_ADDRESS=192.0.2.77\n' "$domain" > "$work/notmine.env"
expect_78 "wrapper, address not of this host" "IPT_DS_ADDRESS 192.0.2.77 is not an address of this host" \
  env -u IPT_DS_ADDRESS IPT_SITE_FILE="$work/notmine.env" TMPDIR="$work" sh "$w"
expect_78 "wrapper, unknown key" "unknown.env:3: unknown key 'IPT_COLOUR'" env TMPDIR="$work" sh "$w" --site "$work/unknown.env"

# ipt-launch --site: a child that prints where it runs and what it got (and ignores the
# --domain N the launcher appends).
printf '#!/bin/sh\necho "cwd=$(pwd) site=$IPT_SITE_FILE domain=$IPT_DOMAIN_ID vehicle=$IPT_VEHICLE_ID"\n' > "$work/show.sh"
chmod +x "$work/show.sh"
cat > "$work/m.yaml" <<YAML
version: 1
components:
  - name: show
    host: local
    executable: $work/show.sh
    restart: {policy: never}
YAML
dry=$(timeout 20 "$bin/ipt-launch" "$work/m.yaml" --site "$work/one.env" --dry-run 2>&1)
grep -qF "  folder:  $work/state  (IPT_STATE_DIR of the site file)" <<< "$dry" &&
  grep -qF "  log:     $work/log/show.log  (IPT_LOG_DIR of the site file)" <<< "$dry" &&
  grep -qF "  env:     IPT_SITE_FILE=$work/one.env  (--site)" <<< "$dry" &&
  ok "--dry-run prints the child's folder, log file and IPT_SITE_FILE" || fail "--dry-run: $dry"
[ ! -e "$work/state" ] && ok "--dry-run creates nothing" || fail "--dry-run created $work/state"
out=$(timeout 20 "$bin/ipt-launch" "$work/m.yaml" --site "$work/one.env" --until show 2>&1); rc=$?
line="cwd=$work/state site=$work/one.env domain=$domain vehicle=vehicle-7"
[ "$rc" = 0 ] && grep -qxF "[show] $line" <<< "$out" && ok "the child runs in IPT_STATE_DIR with the site's environment" ||
  fail "launch --site: exit $rc: $out"
grep -qxF "$line" "$work/log/show.log" 2>/dev/null && ok "its output is appended to IPT_LOG_DIR/show.log" ||
  fail "log file: $(cat "$work/log/show.log" 2>&1)"
[ "$(stat -c %a "$work/state")" = 750 ] && ok "state folder created 0750" || fail "state folder mode $(stat -c %a "$work/state")"

# deploy/field.yaml runs its components as ipt when the launcher is root (user: ipt), like the units.
if [ "$(id -u)" = 0 ]; then
  printf 'IPT_DOMAIN_ID=%s\nIPT_DS_ADDRESS=127.0.0.1\nIPT_STATE_DIR=%s/fstate\n' "$domain" "$work" > "$work/field.env"
  out=$(timeout 20 "$bin/ipt-launch" "$src/deploy/field.yaml" --host fleet --site "$work/field.env" --dry-run 2>&1); rc=$?
  if id ipt >/dev/null 2>&1; then
    [ "$rc" = 0 ] && grep -q "^  user:    ipt (uid" <<< "$out" && ok "field.yaml as root: every component runs as ipt" ||
      fail "field.yaml as root: exit $rc: $(tail -n 3 <<< "$out")"
  else
    [ "$rc" = 78 ] && grep -qF "user: ipt: no such user; create it with: systemd-sysusers" <<< "$out" &&
      ok "field.yaml as root without the ipt account: exit 78 with the command that creates it" ||
      fail "field.yaml as root, no ipt: exit $rc: $(tail -n 3 <<< "$out")"
  fi
fi

[ $fails -eq 0 ] && echo "site file: PASS" || echo "site file: FAIL ($fails)"
[ $fails -eq 0 ]
