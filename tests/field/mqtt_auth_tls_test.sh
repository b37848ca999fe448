#!/usr/bin/env bash
# Tier 4, no root: ipt-bridge and ipt-node-sim against a real mosquitto that only takes TLS with a
# client certificate and a user name/password from a mosquitto_passwd file, all made at test time
# (openssl: a CA, a server certificate for 127.0.0.1/localhost, a client certificate).
#  1. config that can never work refuses to start with 78 before any connection: an application id
#     that is not ChirpStack's UUID (and the shipped bridge-mqtt.yaml's empty one), json: false,
#     an unreadable CA file, a certificate without its key;
#  2. a wrong password: the broker refuses (CONNACK "not authorised") and the bridge exits 78
#     naming the broker, the user and the reason;
#  3. a CA that did not sign the broker's certificate: the bridge says "certificate verify failed"
#     and keeps retrying (libmosquitto's own loop thread would stop for good after a TLS error);
#  4. the right credentials over TLS: every reading arrives exactly once; meanwhile a 4 MB message
#     (over transport.mqtt_max_message_bytes) and a 60 kB uplink whose base64 `data` is longer
#     than any frame are rejected undecoded with a clear error, the bridge keeps running, and its
#     RSS does not grow with the message.
#   mqtt_auth_tls_test.sh BIN_DIR PROFILES DOMAIN SOURCE_DIR
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}; src=${4:?}
here=$(cd "$(dirname "$0")" && pwd)
FIELD_WORK=$(mktemp -d /tmp/ipt-field-mqtt-tls-XXXXXX)
source "$here/lib.sh"
trap 'field_cleanup; [ -n "${KEEP_WORK:-}" ] || rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
for tool in openssl mosquitto_passwd mosquitto_pub sqlite3; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool not installed (deploy/packages.txt, tests/packages.txt)"; exit 77; }
done
mosquitto_bin=$(command -v mosquitto || echo /usr/sbin/mosquitto)
[ -x "$mosquitto_bin" ] || { echo "SKIP: mosquitto not installed"; exit 77; }
port=$((18800 + domain))
common=(--profiles "$profiles" --domain "$domain" --log-level info)
app=5f0c1d2e-8a4b-4c3d-9e6f-7a8b9c0d1e2f   # a ChirpStack v4 application id (UUID)
w=$FIELD_WORK
rc=0
fail() { field_log "FAIL: $*"; rc=1; }
pass() { field_log "ok: $*"; }

# --- certificates (valid 2 days, RSA 2048) and the password file
mkcert() {  # NAME SUBJECT EXT_FILE: key + certificate signed by the test CA
  openssl req -new -newkey rsa:2048 -nodes -keyout "$w/$1.key" -subj "$2" -out "$w/$1.csr" 2>/dev/null &&
  openssl x509 -req -in "$w/$1.csr" -CA "$w/ca.crt" -CAkey "$w/ca.key" -CAcreateserial -days 2 \
    -extfile "$3" -out "$w/$1.crt" 2>/dev/null
}
openssl req -x509 -newkey rsa:2048 -nodes -keyout "$w/ca.key" -subj "/CN=ipt test CA" -days 2 -out "$w/ca.crt" 2>/dev/null ||
  { echo "openssl could not make the CA"; exit 1; }
openssl req -x509 -newkey rsa:2048 -nodes -keyout "$w/other-ca.key" -subj "/CN=another CA" -days 2 -out "$w/other-ca.crt" 2>/dev/null
printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\nextendedKeyUsage=serverAuth\n' > "$w/server.ext"
printf 'extendedKeyUsage=clientAuth\n' > "$w/client.ext"
mkcert server "/CN=localhost" "$w/server.ext" && mkcert client "/CN=ipt-bridge" "$w/client.ext" ||
  { echo "openssl could not sign the certificates"; exit 1; }
touch "$w/passwd"
mosquitto_passwd -b "$w/passwd" ipt-bridge 'bridge secret' && mosquitto_passwd -b "$w/passwd" chirpstack 'cs secret' ||
  { echo "mosquitto_passwd failed"; exit 1; }
chmod 0600 "$w/passwd"  # mosquitto 2.0 warns about world-readable password files

# Started as root, mosquitto would drop to user "mosquitto", which cannot read our 0700 folder.
cat > "$w/mosquitto.conf" <<CONF
user $(id -un)
per_listener_settings false
allow_anonymous false
password_file $w/passwd
persistence false
listener $port 127.0.0.1
cafile $w/ca.crt
certfile $w/server.crt
keyfile $w/server.key
require_certificate true
CONF
field_start broker timeout 170 "$mosquitto_bin" -c "$w/mosquitto.conf"
field_wait 10 bash -c "exec 3<>/dev/tcp/127.0.0.1/$port" 2>/dev/null || { field_log "broker did not listen on $port"; cat "$w/broker.log"; exit 1; }
tlsargs=(-h 127.0.0.1 -p "$port" --cafile "$w/ca.crt" --cert "$w/client.crt" --key "$w/client.key" -u chirpstack -P 'cs secret')

# bridge.yaml with transport overrides: bridge_yaml FILE KEY: VALUE...
bridge_yaml() {
  local f=$1; shift
  { echo "store: {path: $w/bridge.sqlite}"
    echo "dds: {republish_s: 2}"
    echo "transport:"
    echo "  backend: mqtt"
    echo "  mqtt_port: $port"
    for kv in "$@"; do echo "  $kv"; done; } > "$f"
}
good=("application_id: $app" "mqtt_username: ipt-bridge" "mqtt_password: bridge secret"
      "mqtt_tls_ca_file: $w/ca.crt" "mqtt_tls_cert_file: $w/client.crt" "mqtt_tls_key_file: $w/client.key")

# run_refused NAME EXPECTED_TEXT CONFIG: the bridge must exit 78 within 20 s and say EXPECTED_TEXT.
run_refused() {
  local name=$1 want=$2 cfg=$3 code
  timeout 20 "$bin/ipt-bridge" "${common[@]}" --config "$cfg" > "$w/$name.log" 2>&1; code=$?
  if [ "$code" -eq 78 ] && grep -qF -- "$want" "$w/$name.log"; then
    pass "$name: exit 78, '$(grep -m1 -F -- "$want" "$w/$name.log" | cut -c1-200)'"
  else
    fail "$name: exit $code, wanted 78 and '$want'"; tail -n 5 "$w/$name.log" >&2
  fi
}

# --- 1. config that can never work
bridge_yaml "$w/b-name.yaml" "application_id: ipt-field" "${good[@]:1}"
run_refused app_id_not_uuid "'ipt-field' is not a ChirpStack v4 application id" "$w/b-name.yaml"
bridge_yaml "$w/b-upper.yaml" "application_id: ${app^^}" "${good[@]:1}"
run_refused app_id_uppercase "is not a ChirpStack v4 application id" "$w/b-upper.yaml"
sed "s|^  path: .*|  path: \"$w/shipped.sqlite\"|" "$src/deploy/configs/bridge-mqtt.yaml" > "$w/b-shipped.yaml"
run_refused shipped_config "transport.application_id is empty" "$w/b-shipped.yaml"
bridge_yaml "$w/b-proto.yaml" "${good[@]}" "mqtt_json: false"
run_refused protobuf "only JSON payloads are" "$w/b-proto.yaml"
bridge_yaml "$w/b-noca.yaml" "${good[@]:0:3}" "mqtt_tls_ca_file: $w/missing-ca.crt"
run_refused missing_ca "MQTT TLS CA file '$w/missing-ca.crt' cannot be read" "$w/b-noca.yaml"
bridge_yaml "$w/b-nokey.yaml" "${good[@]:0:5}"
run_refused cert_without_key "certificate and its key go together" "$w/b-nokey.yaml"

# --- 2. wrong password: refused by the broker, exit 78 naming broker, user and reason
bridge_yaml "$w/b-badpw.yaml" "${good[0]}" "mqtt_username: ipt-bridge" "mqtt_password: wrong" "${good[@]:3}"
run_refused wrong_password "MQTT broker 127.0.0.1:$port (TLS) refused user 'ipt-bridge': Connection Refused: not authorised" "$w/b-badpw.yaml"

# --- 3. a CA that did not sign the broker's certificate: no connection, a clear TLS error
bridge_yaml "$w/b-otherca.yaml" "${good[@]:0:3}" "mqtt_tls_ca_file: $w/other-ca.crt" "${good[@]:4}"
field_start bridge_otherca timeout 60 "$bin/ipt-bridge" "${common[@]}" --config "$w/b-otherca.yaml"
if field_wait 15 grep -q "certificate verify failed" "$w/bridge_otherca.log"; then
  pass "untrusted broker certificate: '$(grep -m1 "certificate verify failed" "$w/bridge_otherca.log" | cut -c1-200)'"
else
  fail "no 'certificate verify failed' from a bridge trusting another CA"; tail -n 5 "$w/bridge_otherca.log" >&2
fi
# libmosquitto's own loop thread stops for good after a TLS error; ours must keep retrying.
unknown_ca() { [ "$(grep -c "alert unknown ca" "$w/broker.log")" -ge "$1" ]; }
if field_wait 15 unknown_ca 3; then pass "the bridge kept retrying the handshake ($(grep -c "alert unknown ca" "$w/broker.log") attempts)"
else fail "the bridge stopped retrying after a TLS error ($(grep -c "alert unknown ca" "$w/broker.log") attempts)"; fi
grep -q "mqtt: connected" "$w/bridge_otherca.log" && fail "the bridge connected to a broker its CA did not sign"
field_stop bridge_otherca TERM

# --- 4. the right credentials over TLS, both sides; oversized input mid-upload
bridge_yaml "$w/bridge.yaml" "${good[@]}"
cat > "$w/node.yaml" <<YAML
node: {radio_id: 9}
store: {path: $w/node.store, history_days: 10, interval_s: 21600}
radio:
  duty_cycle: 0.2
  uplink: {p_good_to_bad: 0.1, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.5}
  downlink: {p_good_to_bad: 0.1, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.5}
upload: {report_period_s: 3, ack_timeout_s: 3, window_chunks: 3}
transport:
  backend: mqtt
  mqtt_port: $port
  application_id: $app
  mqtt_username: chirpstack
  mqtt_password_file: $w/cs.pw
  mqtt_tls_ca_file: $w/ca.crt
  mqtt_tls_cert_file: $w/client.crt
  mqtt_tls_key_file: $w/client.key
plant: {model: fixed, fixed_v: 0}
sim: {seed: 5}
YAML
printf 'cs secret\n' > "$w/cs.pw"
echo "archive: {path: $w/archive.sqlite}" > "$w/archive.yaml"
field_start bridge timeout 170 "$bin/ipt-bridge" "${common[@]}" --config "$w/bridge.yaml"
field_start archive timeout 170 "$bin/ipt-node-archive" "${common[@]}" --config "$w/archive.yaml"
field_wait 15 grep -q "mqtt: connected to 127.0.0.1:$port (TLS) as ipt-bridge" "$w/bridge.log" ||
  { fail "the bridge did not connect over TLS"; tail -n 20 "$w"/bridge.log; exit 1; }
pass "bridge connected over TLS as ipt-bridge"
field_start node timeout 170 "$bin/ipt-node-sim" "${common[@]}" --config "$w/node.yaml"
field_wait 15 grep -q "mqtt: connected to 127.0.0.1:$port (TLS) as chirpstack" "$w/node.log" ||
  { fail "the node sim did not connect over TLS"; tail -n 20 "$w"/node.log; exit 1; }
field_wait 60 bash -c "[ \$(sqlite3 $w/archive.sqlite 'SELECT COUNT(*) FROM readings' 2>/dev/null || echo 0) -ge 5 ]" ||
  { fail "no data reached the archive in 60 s over TLS"; tail -n 20 "$w"/*.log; exit 1; }

bridge_pid=$(pgrep -P "$(field_pid bridge)" ipt-bridge)
rss_kb() { awk '/^VmRSS/{print $2}' "/proc/$bridge_pid/status"; }
rss0=$(rss_kb)
up="application/$app/device/70b3d5ff00000009/event/up"
# 4 MB, 64 times the default limit: never copied or decoded.
head -c 3000000 /dev/urandom | base64 -w0 > "$w/big.b64"
printf '{"deviceInfo":{"devEui":"70b3d5ff00000009"},"fPort":10,"data":"%s"}' "$(cat "$w/big.b64")" > "$w/big.json"
mosquitto_pub "${tlsargs[@]}" -t "$up" -f "$w/big.json" || fail "mosquitto_pub of the 4 MB message failed"
# 60 kB, under the limit, but its data could never be one of our frames: refused before base64 decoding.
head -c 45000 /dev/urandom | base64 -w0 > "$w/mid.b64"
printf '{"deviceInfo":{"devEui":"70b3d5ff00000009"},"fPort":10,"data":"%s"}' "$(cat "$w/mid.b64")" > "$w/mid.json"
mosquitto_pub "${tlsargs[@]}" -t "$up" -f "$w/mid.json" || fail "mosquitto_pub of the 60 kB message failed"
big_bytes=$(stat -c %s "$w/big.json")
if field_wait 10 grep -q "rejected input (too large" "$w/bridge.log"; then
  pass "4 MB message: '$(grep -m1 "rejected input (too large" "$w/bridge.log" | sed 's/.*bridge: //' | cut -c1-200)'"
  grep -q "$big_bytes B message on $up" "$w/bridge.log" || fail "the too-large error does not name the size and topic"
else
  fail "the bridge did not reject the 4 MB message"
fi
if field_wait 10 grep -q "base64 characters, more than the 68 of a 51-byte payload (not decoded)" "$w/bridge.log"; then
  pass "60 kB data field: '$(grep -m1 "base64 characters" "$w/bridge.log" | sed 's/.*bridge: //' | cut -c1-160)'"
else
  fail "the bridge did not refuse the long data field before decoding"
fi
sleep 1
rss1=$(rss_kb)
field_log "bridge RSS ${rss0} kB before, ${rss1} kB after a ${big_bytes} B and a 60 kB message"
[ $((rss1 - rss0)) -lt 12000 ] || fail "bridge RSS grew by $((rss1 - rss0)) kB on the rejected messages"
kill -0 "$bridge_pid" 2>/dev/null && pass "bridge still running" || fail "the bridge died on the large messages"

field_wait 120 all_delivered "$w/node.store" "$w/archive.sqlite" || field_log "not everything delivered within the time limit"
field_stop node TERM
check_exactly_once "$w/node.store" "$w/archive.sqlite" && pass "every reading exactly once over TLS" || fail "readings lost or duplicated"
[ $rc -eq 0 ] && echo "mqtt auth/tls: PASS" || { echo "mqtt auth/tls: FAIL"; tail -n 15 "$w"/bridge.log "$w"/node.log "$w"/broker.log; }
exit $rc
