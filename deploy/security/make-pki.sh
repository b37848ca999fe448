#!/usr/bin/env bash
# DDS-Security material for the `secure` QoS set of deploy/qos/profiles.xml (Fast DDS built-in
# plugins DDS:Auth:PKI-DH, DDS:Access:Permissions, DDS:Crypto:AES-GCM-GMAC), made with Debian's
# openssl CLI:
#   - an identity CA and a permissions CA (EC prime256v1, self-signed), made once per site: a
#     second run into the same --out directory reuses them, so a new vehicle or node is added
#     without touching the others;
#   - one identity (key + certificate signed by the identity CA) per component instance: vehicle-1's
#     estimator is not vehicle-2's;
#   - governance.p7s: unauthenticated participants refused, join access control, discovery and
#     liveliness encrypted, every RTPS message signed; commands, node data and acks encrypted and
#     authenticated, streams and states signed (the rules are written beside each one below);
#   - one permissions document per identity granting exactly the topics its component publishes and
#     subscribes (the README's topic table, read from the components' code), default DENY;
#   - governance and permissions signed by the permissions CA (S/MIME, openssl smime -sign -text).
#
#   deploy/security/make-pki.sh --out DIR [options] INSTANCE/COMPONENT...
#   e.g. deploy/security/make-pki.sh --out /etc/ipt/security vehicle-1/estimator vehicle-1/mission \
#          vehicle-1/sensor gantry-1/actuator gateway-1/bridge fleet/archive fleet/monitor operator/missionctl
#
# COMPONENT is one of: sensor estimator mission actuator bridge archive monitor missionctl node-sim
# sysfs-feeder (what the permissions grant; the INSTANCE part is free: a host or vehicle name).
# Options:
#   --out DIR             where everything goes (made if missing; CA keys stay in DIR/ca, mode 0600)
#   --days N              identity certificate lifetime from now, days (default 365)
#   --start STAMP --end STAMP   identity certificate validity instead of --days, openssl ca format
#                         YYYYMMDDHHMMSSZ (UTC); e.g. a validity in the past makes an expired one
#   --ca-days N           lifetime of new CAs, days (default 3650)
#   --not-before ISO --not-after ISO   validity written in the permissions documents, UTC
#                         YYYY-MM-DDTHH:MM:SS (default: now .. now + --days)
#   --domains MIN-MAX     DDS domain ids governed and granted (default 0-232)
#   --force               overwrite an existing identity (re-issue: new key and certificate)
# Layout of DIR (the `secure` profile reads it through IPT_SEC_DIR and IPT_SEC_IDENTITY):
#   ca/identity_ca.pem ca/permissions_ca.pem governance.p7s            shared by every host
#   ca/*.key ca/db/                                                    never leave the signing host
#   INSTANCE/COMPONENT/{key.pem,cert.pem,permissions.xml,permissions.p7s}   one per process
# Exit: 0 done, 64 usage error, 69 openssl missing, 1 openssl failed.
set -euo pipefail

usage() { sed -n '2,40p' "$0" | sed 's/^# \{0,1\}//'; }
die_usage() { echo "make-pki.sh: $*" >&2; echo "Run with --help for usage." >&2; exit 64; }

out=""; days=365; start=""; end=""; ca_days=3650; not_before=""; not_after=""; domains="0-232"; force=0
ids=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --days) days=${2:?}; shift 2 ;;
    --start) start=${2:?}; shift 2 ;;
    --end) end=${2:?}; shift 2 ;;
    --ca-days) ca_days=${2:?}; shift 2 ;;
    --not-before) not_before=${2:?}; shift 2 ;;
    --not-after) not_after=${2:?}; shift 2 ;;
    --domains) domains=${2:?}; shift 2 ;;
    --force) force=1; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) die_usage "unknown option '$1'" ;;
    *) ids+=("$1"); shift ;;
  esac
done
[ -n "$out" ] || die_usage "--out DIR is required"
[ ${#ids[@]} -gt 0 ] || die_usage "no identity given (INSTANCE/COMPONENT, e.g. vehicle-1/estimator)"
[[ "$days" =~ ^[1-9][0-9]*$ ]] || die_usage "--days '$days': expected a positive number of days"
[[ "$ca_days" =~ ^[1-9][0-9]*$ ]] || die_usage "--ca-days '$ca_days': expected a positive number of days"
stamp='^[0-9]{14}Z$'
if [ -n "$start$end" ]; then
  [[ "$start" =~ $stamp && "$end" =~ $stamp ]] || die_usage "--start/--end: both needed, as YYYYMMDDHHMMSSZ (UTC)"
  [[ "$start" < "$end" ]] || die_usage "--start $start is not before --end $end"
fi
iso='^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}$'
[ -z "$not_before" ] || [[ "$not_before" =~ $iso ]] || die_usage "--not-before '$not_before': expected YYYY-MM-DDTHH:MM:SS (UTC)"
[ -z "$not_after" ] || [[ "$not_after" =~ $iso ]] || die_usage "--not-after '$not_after': expected YYYY-MM-DDTHH:MM:SS (UTC)"
[[ "$domains" =~ ^([0-9]+)-([0-9]+)$ ]] || die_usage "--domains '$domains': expected MIN-MAX, e.g. 0-232"
dmin=${BASH_REMATCH[1]}; dmax=${BASH_REMATCH[2]}
[ "$dmin" -le "$dmax" ] && [ "$dmax" -le 232 ] || die_usage "--domains '$domains': expected 0 <= MIN <= MAX <= 232"
command -v openssl > /dev/null || { echo "make-pki.sh: openssl not found (Debian package openssl)" >&2; exit 69; }

# What each component publishes and subscribes: exactly its Writer<>/Reader<> in components/ (grep
# topics::k), the README's "Topics and QoS roles" table. Not granted on purpose:
#   NodeDataAck to anyone but the archive (the node deletes data on it; the mission's and the fleet
#   monitor's own acks are informational, and their writers are skipped when refused);
#   MissionCommand to anyone but the operator's ipt-missionctl (the mission only reads it);
#   GantryCommand to anyone but the estimator and the mission.
grants() {  # COMPONENT -> "PUB topics|SUB topics"
  case "$1" in
    sensor) echo "TransmitterSample MeasurementAnswer|MeasurementRequest GantryState" ;;
    estimator) echo "GantryCommand MeasurementRequest AlignmentEstimate ParticleCloud|AlignmentControl GantryState MeasurementAnswer TransmitterSample" ;;
    mission) echo "MissionStatus MissionRecord AlignmentControl GantryCommand MeasurementRequest|MissionCommand GantryState AlignmentEstimate TransmitterSample ReceiverSample MeasurementAnswer NodeStatus NodeData" ;;
    actuator) echo "GantryState|GantryCommand" ;;
    bridge) echo "ReceiverSample NodeStatus NodeData MeasurementAnswer|MeasurementRequest NodeDataAck" ;;
    archive) echo "NodeDataAck|NodeData" ;;
    monitor) echo "|MissionStatus MissionRecord AlignmentEstimate ParticleCloud GantryState NodeStatus NodeData" ;;
    missionctl) echo "MissionCommand|MissionStatus" ;;
    node-sim) echo "|GantryState TransmitterSample" ;;
    sysfs-feeder) echo "|GantryState" ;;
    *) return 1 ;;
  esac
}
for id in "${ids[@]}"; do
  [[ "$id" =~ ^[A-Za-z0-9][A-Za-z0-9_.-]*/[a-z-]+$ ]] || die_usage "identity '$id': expected INSTANCE/COMPONENT, e.g. vehicle-1/estimator"
  grants "${id#*/}" > /dev/null || die_usage "identity '$id': unknown component '${id#*/}' (sensor estimator mission actuator bridge archive monitor missionctl node-sim sysfs-feeder)"
done

mkdir -p "$out/ca/db"
out=$(cd "$out" && pwd)
umask 077
ssl() {  # openssl with its output kept for the error message
  local log; log=$(openssl "$@" 2>&1) || { echo "make-pki.sh: openssl $1 failed:" >&2; echo "$log" >&2; exit 1; }
}
newkey() { ssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1"; }

# Subject of an identity: O=IPT, OU=instance, CN=component. Permissions name it the same way.
subject_dn() { echo "CN=${1#*/},OU=${1%%/*},O=IPT"; }

make_ca() {  # NAME CN
  local name=$1 cn=$2
  [ -s "$out/ca/$name.pem" ] && [ -s "$out/ca/$name.key" ] && return 0
  newkey "$out/ca/$name.key"
  ssl req -x509 -new -sha256 -key "$out/ca/$name.key" -days "$ca_days" -subj "/O=IPT/CN=$cn" \
      -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
      -out "$out/ca/$name.pem"
  echo "made $name (${ca_days} days): $out/ca/$name.pem" >&2
}
make_ca identity_ca "IPT identity CA"
make_ca permissions_ca "IPT permissions CA"
chmod 644 "$out/ca/identity_ca.pem" "$out/ca/permissions_ca.pem"

# `openssl ca` signs the identities: it takes -days or -startdate/-enddate (openssl 3.0's x509 -req
# has no way to set a start date) and keeps a database of what it issued (ca/db/index.txt).
cnf="$out/ca/db/openssl-ca.cnf"
cat > "$cnf" <<EOF
[ ca ]
default_ca = identity
[ identity ]
dir = $out/ca
database = \$dir/db/index.txt
new_certs_dir = \$dir/db
serial = \$dir/db/serial
certificate = \$dir/identity_ca.pem
private_key = \$dir/identity_ca.key
default_md = sha256
policy = anything
unique_subject = no
copy_extensions = none
x509_extensions = leaf
[ anything ]
organizationName = supplied
organizationalUnitName = supplied
commonName = supplied
[ leaf ]
basicConstraints = critical,CA:FALSE
keyUsage = critical,digitalSignature,keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF
[ -f "$out/ca/db/index.txt" ] || : > "$out/ca/db/index.txt"
[ -f "$out/ca/db/serial" ] || openssl rand -hex 8 > "$out/ca/db/serial"

smime_sign() {  # IN OUT
  ssl smime -sign -text -in "$1" -out "$2" -signer "$out/ca/permissions_ca.pem" -inkey "$out/ca/permissions_ca.key"
  chmod 644 "$2"
}

# ---- governance: one domain rule for every granted domain ----
topic_rule() {  # EXPRESSION METADATA_PROTECTION DATA_PROTECTION COMMENT
  cat <<EOF
        <!-- $4 -->
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
EOF
}
{
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- IPT governance (made by deploy/security/make-pki.sh, signed by the permissions CA). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <!-- A participant without a valid identity is not discovered, matched or answered. -->
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <!-- Joining the domain needs a permissions document signed by our permissions CA. -->
      <enable_join_access_control>true</enable_join_access_control>
      <!-- Who is there and what it offers (builtin discovery) is not readable off the network. -->
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <!-- Every RTPS message is authenticated (a MAC per receiver): nothing unsigned, heartbeats and
           gaps included, is accepted. -->
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
EOF
  for t in GantryCommand MissionCommand AlignmentControl MeasurementRequest MeasurementAnswer; do
    topic_rule "ipt/$t" ENCRYPT ENCRYPT "command: moves the gantry, runs a mission or asks for a measurement: encrypted and authenticated"
  done
  for t in NodeData NodeDataAck; do
    topic_rule "ipt/$t" ENCRYPT ENCRYPT "node data and its acknowledgement (the node deletes data on an ack): encrypted and authenticated"
  done
  # data_protection_kind SIGN loses every sample in Fast DDS 2.9.1 (the reader logs "[SECURITY Error]
  # Error decoding encoded payload () -> Function decode_serialized_payload" for each one, with or
  # without rtps protection; docs/security.md): the payload is AES-GCM encrypted instead,
  # which authenticates it too, and the submessages around it are signed (GMAC).
  topic_rule "ipt/*" SIGN ENCRYPT "streams, states and records: submessages signed, payload authenticated (AES-GCM)"
  topic_rule "*" ENCRYPT ENCRYPT "any other topic: encrypted; nobody is granted one"
  cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
} > "$out/governance.xml"
smime_sign "$out/governance.xml" "$out/governance.p7s"
chmod 644 "$out/governance.xml"

# ---- identities and their permissions ----
iso_now=$(date -u +%Y-%m-%dT%H:%M:%S)
iso_end=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
if [ -n "$start" ]; then  # the permissions follow the certificate's validity unless told otherwise
  iso_now=$(date -u -d "${start:0:8} ${start:8:2}:${start:10:2}:${start:12:2}" +%Y-%m-%dT%H:%M:%S)
  iso_end=$(date -u -d "${end:0:8} ${end:8:2}:${end:10:2}:${end:12:2}" +%Y-%m-%dT%H:%M:%S)
fi
nb=${not_before:-$iso_now}; na=${not_after:-$iso_end}
[[ "$nb" < "$na" ]] || die_usage "permissions validity: not_before $nb is not before not_after $na"

for id in "${ids[@]}"; do
  comp=${id#*/}; inst=${id%%/*}; dir="$out/$id"
  if [ -s "$dir/cert.pem" ] && [ "$force" -eq 0 ]; then
    echo "make-pki.sh: identity $id exists in $dir (use --force to re-issue it)" >&2; exit 64
  fi
  mkdir -p "$dir"
  newkey "$dir/key.pem"
  ssl req -new -sha256 -key "$dir/key.pem" -subj "/O=IPT/OU=$inst/CN=$comp" -out "$dir/req.csr"
  if [ -n "$start" ]; then
    ssl ca -batch -config "$cnf" -notext -in "$dir/req.csr" -out "$dir/cert.pem" -startdate "$start" -enddate "$end"
  else
    ssl ca -batch -config "$cnf" -notext -in "$dir/req.csr" -out "$dir/cert.pem" -days "$days"
  fi
  rm -f "$dir/req.csr"
  chmod 644 "$dir/cert.pem"
  IFS='|' read -r pub sub < <(grants "$comp")
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of $id ($comp), made by deploy/security/make-pki.sh. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$inst.$comp">
      <subject_name>$(subject_dn "$id")</subject_name>
      <validity>
        <not_before>$nb</not_before>
        <not_after>$na</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
EOF
    if [ -n "$pub" ]; then
      echo "        <publish><topics>"
      for t in $pub; do echo "          <topic>ipt/$t</topic>"; done
      echo "        </topics></publish>"
    fi
    if [ -n "$sub" ]; then
      echo "        <subscribe><topics>"
      for t in $sub; do echo "          <topic>ipt/$t</topic>"; done
      echo "        </topics></subscribe>"
    fi
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } > "$dir/permissions.xml"
  smime_sign "$dir/permissions.xml" "$dir/permissions.p7s"
  chmod 644 "$dir/permissions.xml"
  chmod 600 "$dir/key.pem"
  echo "identity $id: $(openssl x509 -in "$dir/cert.pem" -noout -enddate), permissions $nb .. $na" >&2
done
