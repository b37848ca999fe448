# Network namespaces for the field tests (root). Source after lib.sh; needs FIELD_WORK and DOMAIN.
# Hosts vehicle, gantry, gateway, fleet: one namespace each, eth0 = a veth into bridge ${NETNS_TAG}br
# in the root namespace, addresses 10.177.<domain>.1..4; multicast dropped in every namespace.
netns_skip() { echo "SKIP: $*"; exit 77; }

netns_require() {
  [ "$(id -u)" -eq 0 ] || netns_skip "needs root (CI runs as root)"
  command -v ip >/dev/null && ip netns list >/dev/null 2>&1 || netns_skip "ip netns unavailable"
  command -v iptables >/dev/null || netns_skip "iptables not installed"
  command -v fastdds >/dev/null || netns_skip "fastdds (fastdds-tools) not installed"
}

NETNS_HOSTS=(vehicle gantry gateway fleet)
netns_init() {
  NETNS_TAG="ipf${DOMAIN}"   # interface names are at most 15 characters
  NETNS_NET="${NETNS_NET:-10.177.${DOMAIN}}"   # the mission test uses deploy/site.env's 10.77.0
  declare -gA NETNS_ADDR=([vehicle]=$NETNS_NET.1 [gantry]=$NETNS_NET.2 [gateway]=$NETNS_NET.3 [fleet]=$NETNS_NET.4)
  # The discovery server's address for every participant of set "field" (a site file's IPT_DS_ADDRESS).
  export IPT_DS_ADDRESS="${NETNS_ADDR[fleet]}"
}
ns() { echo "${NETNS_TAG}-$1"; }
in_ns() { local h=$1; shift; ip netns exec "$(ns "$h")" "$@"; }

netns_teardown() {
  local h
  for h in "${NETNS_HOSTS[@]}"; do ip netns del "$(ns "$h")" 2>/dev/null; done
  for h in "${NETNS_HOSTS[@]}"; do ip link del "${NETNS_TAG}${h:0:3}" 2>/dev/null; done
  ip link del "${NETNS_TAG}br" 2>/dev/null
  while iptables -D FORWARD -i "${NETNS_TAG}br" -o "${NETNS_TAG}br" -j ACCEPT 2>/dev/null; do :; done
  return 0
}

netns_setup() {
  local h n host_if
  netns_teardown
  ip link add "${NETNS_TAG}br" type bridge || netns_skip "cannot create a bridge device"
  ip link set "${NETNS_TAG}br" up
  # With br_netfilter loaded, bridged frames traverse the root FORWARD chain; a host whose policy
  # is DROP (e.g. with docker) would cut the test network. Accept within our bridge (removed on exit).
  iptables -I FORWARD -i "${NETNS_TAG}br" -o "${NETNS_TAG}br" -j ACCEPT 2>/dev/null
  for h in "${NETNS_HOSTS[@]}"; do
    n=$(ns "$h"); host_if="${NETNS_TAG}${h:0:3}"
    ip netns add "$n"
    ip link add "$host_if" type veth peer name eth0 netns "$n"
    ip link set "$host_if" master "${NETNS_TAG}br" up
    ip -n "$n" addr add "${NETNS_ADDR[$h]}/24" dev eth0
    ip -n "$n" link set eth0 up
    ip -n "$n" link set lo up
    ip netns exec "$n" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP
    ip netns exec "$n" iptables -A INPUT -d 224.0.0.0/4 -j DROP
  done
  in_ns gateway iptables -N IPT_LOSS
  in_ns gateway iptables -A INPUT -i eth0 -j IPT_LOSS
  in_ns gateway iptables -A OUTPUT -o eth0 -j IPT_LOSS
  if command -v ping >/dev/null; then
    in_ns vehicle ping -c1 -W2 "${NETNS_ADDR[fleet]}" >/dev/null || { field_log "namespaces cannot reach each other"; exit 1; }
  fi
}

# netns_loss PROBABILITY: every packet crossing the gateway's link (either way) is dropped with
# this probability (0 = none); netns_cut on|off: drop everything on it.
netns_loss() {
  in_ns gateway iptables -F IPT_LOSS
  if [ "$1" != 0 ]; then
    in_ns gateway iptables -A IPT_LOSS -m statistic --mode random --probability "$1" -j DROP ||
      netns_skip "iptables statistic match unavailable"
  fi
}
netns_cut() {
  if [ "$1" = on ]; then in_ns gateway iptables -I IPT_LOSS 1 -j DROP; else in_ns gateway iptables -D IPT_LOSS -j DROP; fi
}

# The profiles file with the "field" set's discovery server at the fleet namespace's address.
netns_profiles() { sed "s/10\.77\.0\.4/${NETNS_ADDR[fleet]}/" "$1" > "$2"; }

# --- the documented path: deploy/site.env and ipt-launch per namespace -----------------------------
# netns_use_site ROOT: the namespaces get deploy/site.env's network (fleet = its IPT_DS_ADDRESS,
# which must end in .4). Call before netns_init.
netns_use_site() {
  local ds; ds=$(sed -n 's/^IPT_DS_ADDRESS=//p' "$1/deploy/site.env")
  [ "${ds##*.}" = 4 ] || { field_log "deploy/site.env: IPT_DS_ADDRESS '$ds': the namespaces put the fleet host at .4"; exit 1; }
  NETNS_NET=${ds%.*}
}
# netns_site_folders HOST: the host's copy of the site file ($FIELD_WORK/HOST/etc/site.env) with
# its state and log folders in $FIELD_WORK/HOST (the namespaces share one file system).
netns_site_folders() {
  sed -i -e "s#^IPT_STATE_DIR=.*#IPT_STATE_DIR=$FIELD_WORK/$1/state#" -e "s#^IPT_LOG_DIR=.*#IPT_LOG_DIR=$FIELD_WORK/$1/log#" \
      "$FIELD_WORK/$1/etc/site.env"
}
# netns_launched_pid LAUNCHER_LOG COMPONENT: pid of the component's newest start by ipt-launch.
netns_launched_pid() { sed -n "s/.*started $2 (pid \([0-9]*\).*/\1/p" "$1" | tail -n 1; }
