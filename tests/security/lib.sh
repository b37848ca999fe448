# Shared by the DDS-Security tests: real processes, a PKI made at test time in a temporary
# directory by deploy/security/make-pki.sh, everything stopped and removed on exit.
#   SEC_BIN=... SEC_ROOT=...; source lib.sh; sec_init NAME DOMAIN; sec_pki IDENTITY...
#   sec_start NAME IDENTITY|plain CMD...   (secure QoS set with that identity, or a plain participant)
set -u
SEC_PIDS=()
SEC_FAIL=0
sec_log() { printf '[%s %s] %s\n' "$(date +%H:%M:%S)" "$SEC_NAME" "$*"; }
sec_cleanup() {
  local rc=$?
  for p in "${SEC_PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${SEC_PIDS[@]}"; do
    for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
  done
  wait 2>/dev/null
  if [ $rc -ne 0 ] || [ $SEC_FAIL -ne 0 ]; then
    sec_log "FAILED; logs:"
    for f in "$SEC_TMP"/*.log; do [ -f "$f" ] && { echo "== $f"; sed 's/\x1b\[[0-9;]*m//g' "$f" | tail -n 25; }; done
  fi
  rm -rf "$SEC_TMP"
}
sec_init() {
  SEC_NAME=$1 SEC_DOMAIN=$2
  command -v openssl > /dev/null || { echo "SKIP: openssl not installed (tests/packages.txt lists it)"; exit 77; }
  SEC_TMP=$(mktemp -d "${TMPDIR:-/tmp}/ipt-$1.XXXXXX")
  trap sec_cleanup EXIT
  trap 'exit 130' INT TERM
  unset IPT_QOS_SET IPT_SEC_DIR IPT_SEC_IDENTITY
}
sec_pki() {  # sec_pki [make-pki options] IDENTITY...   (into $SEC_TMP/pki)
  "$SEC_ROOT/deploy/security/make-pki.sh" --out "$SEC_TMP/pki" "$@" >> "$SEC_TMP/make-pki.log" 2>&1 || {
    sec_log "make-pki.sh $* failed"; cat "$SEC_TMP/make-pki.log"; exit 1; }
}
# Runs CMD as IDENTITY on the secure set (or "plain": default set, no credentials), in the foreground
# (sec_run) or the background (sec_start; SEC_PID_<name> is its pid). Logs go to $SEC_TMP/NAME.log.
sec_env() {
  if [ "$1" = plain ]; then echo env -u IPT_QOS_SET -u IPT_SEC_DIR -u IPT_SEC_IDENTITY
  else echo env IPT_QOS_SET=secure IPT_SEC_DIR="$SEC_TMP/pki" IPT_SEC_IDENTITY="$1"; fi
}
sec_start() {
  local name=$1 id=$2; shift 2
  $(sec_env "$id") "$@" >> "$SEC_TMP/$name.log" 2>&1 &
  SEC_PIDS+=($!)
  eval "SEC_PID_${name//-/_}=$!"
}
sec_run() {  # sets SEC_RC
  local name=$1 id=$2; shift 2
  timeout 60 $(sec_env "$id") "$@" >> "$SEC_TMP/$name.log" 2>&1
  SEC_RC=$?
}
sec_wait_log() {  # sec_wait_log NAME ERE TIMEOUT_S
  local end=$(( $(date +%s) + $3 ))
  while [ "$(date +%s)" -lt "$end" ]; do
    grep -Eq "$2" "$SEC_TMP/$1.log" 2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}
sec_check() {  # sec_check DESCRIPTION COMMAND...
  local what=$1; shift
  if "$@"; then sec_log "ok   $what"; else sec_log "FAIL $what"; SEC_FAIL=1; fi
}
# Log checks see the text without Fast DDS's colour escapes.
plain_log() { sed 's/\x1b\[[0-9;]*m//g' "$SEC_TMP/$1.log" 2>/dev/null; }
in_log() { plain_log "$1" | grep -Eq "$2"; }
not_in_log() { ! plain_log "$1" | grep -Eq "$2"; }
count_log() { plain_log "$1" | grep -Ec "$2" || true; }
sec_finish() {
  [ $SEC_FAIL -eq 0 ] && sec_log "PASSED" || sec_log "FAILED"
  exit $SEC_FAIL
}
