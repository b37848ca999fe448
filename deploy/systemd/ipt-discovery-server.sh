#!/bin/sh
# Fast DDS discovery server of the field deployment (fleet host). Configured by the site file
# (--site FILE or IPT_SITE_FILE, as ipt-launch --site passes it; deploy/site.env), else by the
# same variables in the environment (the unit's EnvironmentFile=/etc/ipt/site.env):
#   IPT_DS_ADDRESS (listen address, required: one of this host's addresses), IPT_DS_PORT (11811),
#   IPT_DS_ID (0: GUID prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41, the one of
#   field:ipt_participant in qos/profiles.xml), IPT_DOMAIN_ID (0; or --domain N, as ipt-launch
#   appends it). Other ipt-launch options (--config, --profiles, --log-level) are ignored.
# Like the "field" participants it uses no multicast: `fastdds discovery -l/-p` alone would also
# open Fast DDS's default user locator, port 7411 (domain 0's) whatever the domain, so the server
# is described by a generated XML profile instead: metatraffic on IPT_DS_ADDRESS:IPT_DS_PORT,
# user traffic on IPT_DS_ADDRESS:7411 + 250 x domain, no multicast locator, UDPv4 only, 1400-byte
# datagrams (as transport field_udp of qos/profiles.xml). Exit 78 on a bad setting.
fail() { echo "ipt-discovery-server: invalid config: $*" >&2; exit 78; }
site=${IPT_SITE_FILE:-}
domain_arg=
while [ $# -gt 0 ]; do
  case $1 in
    --domain) domain_arg=${2:-}; shift ;;
    --domain=*) domain_arg=${1#--domain=} ;;
    --site) site=${2:-}; shift ;;
    --site=*) site=${1#--site=} ;;
  esac
  shift
done
# The site file's discovery keys, read as text (never sourced); ipt-launch and the components
# validate the whole file with the same rules (components/common/src/site.cpp).
if [ -n "$site" ]; then
  [ -r "$site" ] || fail "site file $site cannot be read"
  n=0
  while IFS= read -r line || [ -n "$line" ]; do
    n=$((n + 1))
    case $line in ''|'#'*) continue ;; esac
    key=${line%%=*}; value=${line#*=}
    case $value in \"*\") value=${value#\"}; value=${value%\"} ;; \'*\') value=${value#\'}; value=${value%\'} ;; esac
    case $key in
      IPT_DS_ADDRESS) IPT_DS_ADDRESS=$value ;;
      IPT_DS_PORT) IPT_DS_PORT=$value ;;
      IPT_DS_ID) IPT_DS_ID=$value ;;
      IPT_DOMAIN_ID) IPT_DOMAIN_ID=$value ;;
      IPT_QOS_SET|IPT_VEHICLE_ID|IPT_STATE_DIR|IPT_LOG_DIR|IPT_SEC_DIR) ;;
      *) fail "$site:$n: unknown key '$key'" ;;
    esac
  done < "$site"
fi
domain=${domain_arg:-${IPT_DOMAIN_ID:-0}}
[ -n "${IPT_DS_ADDRESS:-}" ] || fail "IPT_DS_ADDRESS is not set: set it in the site file (${site:-/etc/ipt/site.env}) to the fleet host's address on the field network"
port=${IPT_DS_PORT:-11811}
id=${IPT_DS_ID:-0}
case $domain in ''|*[!0-9]*) fail "domain '$domain': expected 0..232" ;; esac
[ "$domain" -le 232 ] || fail "domain '$domain': expected 0..232"
case $port in ''|*[!0-9]*) fail "IPT_DS_PORT '$port': expected a UDP port" ;; esac
[ "$port" -ge 1 ] && [ "$port" -le 65535 ] || fail "IPT_DS_PORT '$port': expected 1..65535"
case $id in ''|*[!0-9]*) fail "IPT_DS_ID '$id': expected 0..255" ;; esac
[ "$id" -le 255 ] || fail "IPT_DS_ID '$id': expected 0..255"
case $IPT_DS_ADDRESS in *[!0-9.]*) fail "IPT_DS_ADDRESS '$IPT_DS_ADDRESS': expected an IPv4 address" ;; esac
# An address this host does not have would print "Server is running" and serve nobody
# (checked when `ip` can list the addresses; 0.0.0.0 = every interface).
if [ "$IPT_DS_ADDRESS" != 0.0.0.0 ] && addrs=$(ip -o -4 addr show 2>/dev/null) && [ -n "$addrs" ] &&
   ! printf '%s\n' "$addrs" | grep -q "inet $IPT_DS_ADDRESS/"; then
  fail "IPT_DS_ADDRESS $IPT_DS_ADDRESS is not an address of this host (it has: $(printf '%s\n' "$addrs" | awk '{printf "%s ", $4}'))"
fi
user_port=$((7411 + 250 * domain))
# One file per user, address and port (two servers never share one), rewritten at every start;
# the unit has its own /tmp (PrivateTmp=yes).
xml="${RUNTIME_DIRECTORY:-${TMPDIR:-/tmp}}/ipt-discovery-$(id -u)-$IPT_DS_ADDRESS-$port.xml"
cat > "$xml" <<XML || fail "cannot write its XML profile $xml"
<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ds_udp</transport_id>
      <type>UDPv4</type>
      <maxMessageSize>1400</maxMessageSize>
      <sendBufferSize>262144</sendBufferSize>
      <receiveBufferSize>262144</receiveBufferSize>
      <non_blocking_send>true</non_blocking_send>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ipt_discovery_server" is_default_profile="true">
    <rtps>
      <prefix>44.53.$(printf '%02x' "$id").5f.45.50.52.4f.53.49.4d.41</prefix>
      <userTransports><transport_id>ds_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>$IPT_DS_ADDRESS</address><port>$user_port</port></udpv4></locator>
      </defaultUnicastLocatorList>
      <builtin>
        <discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>$IPT_DS_ADDRESS</address><port>$port</port></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <avoid_builtin_multicast>true</avoid_builtin_multicast>
      </builtin>
    </rtps>
  </participant>
</profiles>
XML
echo "ipt-discovery-server: profile $xml: id $id on $IPT_DS_ADDRESS:$port (user traffic :$user_port, domain $domain), no multicast"
exec fastdds discovery -x "$xml"
