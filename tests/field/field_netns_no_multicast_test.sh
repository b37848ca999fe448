#!/usr/bin/env bash
# Tier 4, root only: set "field" of deploy/qos/profiles.xml uses no multicast at all (issue 16
# item 7: every process joined 239.255.0.1 and bound the multicast port, and the discovery server
# listened on 7411, domain 0's port, whatever the domain). Four network namespaces
# (tests/field/netns_lib.sh); in each, iptables rules count and drop every packet to 224.0.0.0/4
# (IGMP joins included). The discovery server runs through its wrapper
# deploy/systemd/ipt-discovery-server.sh with the environment and arguments ipt-launch gives it
# (deploy/field.yaml); an ipt-dds-probe publisher (vehicle) and two subscribers (gateway, and
# fleet beside the server) exchange reliable state samples through it. While they run: no socket in any namespace is a member of
# 239.255.0.1 or bound to the domain's multicast ports (7400 + 250 d, 7401 + 250 d), the server
# listens on 11811 and on its domain's user-unicast port (7411 + 250 d), not on domain 0's; after:
# every sample arrived and 0 multicast packets were counted in every namespace.
#   field_netns_no_multicast_test.sh BIN_DIR SOURCE_DIR DOMAIN
set -u
bin=${1:?}; src=${2:?}; DOMAIN=${3:?}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
source "$here/netns_lib.sh"
netns_require
command -v ss >/dev/null || netns_skip "ss (iproute2) not installed"
netns_init
FIELD_WORK=$(mktemp -d /tmp/ipt-field-nomc-XXXXXX)
trap 'field_cleanup; netns_teardown; [ "${KEEP:-0}" = 1 ] || rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
netns_setup   # each namespace: iptables -A OUTPUT/INPUT -d 224.0.0.0/4 -j DROP (they count)
rc=0
check() {  # check DESCRIPTION COMMAND...
  if "${@:2}"; then field_log "ok   $1"; else field_log "FAIL $1"; rc=1; fi
}
profiles="$FIELD_WORK/profiles.xml"
netns_profiles "$src/deploy/qos/profiles.xml" "$profiles"
common=(--profiles "$profiles" --qos-set field --domain "$DOMAIN" --log-level info)
mc_meta=$(( 7400 + 250 * DOMAIN )); mc_user=$(( 7401 + 250 * DOMAIN )); uc_user=$(( 7411 + 250 * DOMAIN ))

# The discovery server as deploy/field.yaml starts it: the manifest's env, ipt-launch's arguments.
# An address the host does not have refuses to start (it used to say "Server is running").
ip netns exec "$(ns gantry)" env IPT_DS_ADDRESS="${NETNS_ADDR[fleet]}" TMPDIR="$FIELD_WORK" timeout 20 \
  "$src/deploy/systemd/ipt-discovery-server.sh" --domain "$DOMAIN" > "$FIELD_WORK/wrong-host.log" 2>&1
wrong_rc=$?
check "wrapper on a host without IPT_DS_ADDRESS: exit 78 naming the address ($wrong_rc)" \
  bash -c "[ $wrong_rc = 78 ] && grep -q 'IPT_DS_ADDRESS ${NETNS_ADDR[fleet]} is not an address of this host' '$FIELD_WORK/wrong-host.log'"
field_start discovery ip netns exec "$(ns fleet)" env TMPDIR="$FIELD_WORK" IPT_DS_ADDRESS="${NETNS_ADDR[fleet]}" IPT_DS_PORT=11811 \
  IPT_DS_ID=0 IPT_QOS_SET=field IPT_DOMAIN_ID="$DOMAIN" timeout 90 "$src/deploy/systemd/ipt-discovery-server.sh" \
  --profiles "$profiles" --domain "$DOMAIN"
# (Fast DDS binds its UDP sockets to any address and filters by locator.)
field_wait 10 bash -c "ip netns exec $(ns fleet) ss -Huln | grep -q ':11811 '" ||
  { field_log "the discovery server does not listen on port 11811"; cat "$FIELD_WORK/discovery.log"; exit 1; }
field_start sub ip netns exec "$(ns gateway)" timeout 80 "$bin/ipt-dds-probe" "${common[@]}" sub --role state \
  --instances 4 --count 10 --timeout-s 60
# A second one on the fleet host, beside the server (as ipt-node-archive and ipt-fleet are): its
# user port must not collide with the server's.
field_start sub2 ip netns exec "$(ns fleet)" timeout 80 "$bin/ipt-dds-probe" "${common[@]}" sub --role state \
  --instances 4 --count 10 --timeout-s 60
field_start pub ip netns exec "$(ns vehicle)" timeout 80 "$bin/ipt-dds-probe" "${common[@]}" pub --role state \
  --instances 4 --count 10 --period-s 0.6 --wait-match-s 60 --linger-s 4

# While both run (the subscriber has its first sample, the publisher goes on for 5 s): sockets
# and group memberships.
field_wait 60 bash -c "grep -q '^got ' '$FIELD_WORK/sub.log' && grep -q '^got ' '$FIELD_WORK/sub2.log'" ||
  field_log "a subscriber got nothing in 60 s"
for h in "${NETNS_HOSTS[@]}"; do
  ss_out=$(in_ns "$h" ss -Hulnp)
  # /proc/net/igmp lists groups by hex address in network order read as little-endian: 239.255.0.1 = 0100FFEF.
  check "$h: no socket joined 239.255.0.1" bash -c "! ip netns exec $(ns "$h") grep -qi 0100FFEF /proc/net/igmp"
  check "$h: nothing bound to the multicast ports $mc_meta/$mc_user" bash -c "! grep -Eq ':($mc_meta|$mc_user) ' <<< '$ss_out'"
  echo "$h sockets:"; echo "$ss_out" | sed 's/^/    /'
done
fleet_ss=$(in_ns fleet ss -Hulnp)
check "discovery server listens on 11811" grep -q ":11811 " <<< "$fleet_ss"
check "discovery server listens on its domain's user port $uc_user" grep -Eq ":$uc_user .*fast-discovery|:$uc_user .*fastdds" <<< "$fleet_ss"
if [ "$DOMAIN" != 0 ]; then
  check "discovery server does not listen on domain 0's ports (7410/7411)" bash -c "! grep -Eq ':741[01] ' <<< '$fleet_ss'"
fi

wait "$(field_pid sub)"; sub_rc=$?
wait "$(field_pid sub2)"; sub2_rc=$?
wait "$(field_pid pub)"; pub_rc=$?
check "exchange: the subscriber beside the server got all 4 x 10 samples (exit $sub2_rc)" [ "$sub2_rc" = 0 ]
check "exchange: the subscriber got all 4 x 10 samples (exit $sub_rc)" [ "$sub_rc" = 0 ]
check "exchange: the publisher matched and published (exit $pub_rc)" [ "$pub_rc" = 0 ]
field_stop discovery
for h in "${NETNS_HOSTS[@]}"; do
  n=$(in_ns "$h" iptables -L -v -x -n | awk '$9 == "224.0.0.0/4" || $8 == "224.0.0.0/4" {s += $1} END {print s + 0}')
  check "$h: $n multicast packets counted (0 expected)" [ "$n" = 0 ]
done
[ $rc -eq 0 ] && echo "field no multicast: PASS" || { echo "field no multicast: FAIL"; tail -n 20 "$FIELD_WORK"/*.log; }
exit $rc
