#!/usr/bin/env bash
# Every ipt-* executable in BIN_DIR answers --help and --version (exit 0), rejects an unknown flag
# or a malformed --qos-set (exit 64), and an invalid config file or a QoS set the profiles file does
# not define (exit 78), with a message naming the problem.
set -u
bin_dir=${1:?usage: cli_convention_test.sh BIN_DIR}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'this_key_does_not_exist_anywhere: 1\n' > "$tmp/bad.yaml"
fail=0
count=0
for exe in "$bin_dir"/ipt-*; do
  [ -x "$exe" ] || continue
  name=$(basename "$exe")
  count=$((count + 1))
  timeout 10 "$exe" --help > "$tmp/out" 2>&1; rc=$?
  [ $rc -eq 0 ] || { echo "FAIL $name --help: exit $rc"; fail=1; }
  timeout 10 "$exe" --version > "$tmp/out" 2>&1; rc=$?
  if [ $rc -ne 0 ] || ! grep -q "$name" "$tmp/out"; then echo "FAIL $name --version: exit $rc: $(cat "$tmp/out")"; fail=1; fi
  timeout 10 "$exe" --no-such-flag-xyz > "$tmp/out" 2>&1; rc=$?
  [ $rc -eq 64 ] || { echo "FAIL $name unknown flag: exit $rc (want 64)"; fail=1; }
  timeout 10 "$exe" --qos-set Bad-Name > "$tmp/out" 2>&1; rc=$?
  if [ $rc -ne 64 ] || ! grep -q "Bad-Name" "$tmp/out"; then echo "FAIL $name bad --qos-set: exit $rc (want 64 naming it)"; fail=1; fi
  # Tools with subcommands need one after the top-level options: take the first listed.
  sub=$(timeout 10 "$exe" --help 2>/dev/null | awk '/^Subcommands:/{f=1;next} f&&NF{print $1; exit}')
  timeout 10 "$exe" --config "$tmp/bad.yaml" $sub > "$tmp/out" 2>&1; rc=$?
  if [ $rc -ne 78 ] || ! grep -q "this_key_does_not_exist_anywhere" "$tmp/out"; then
    echo "FAIL $name invalid config: exit $rc (want 78 naming the key): $(head -c 300 "$tmp/out")"; fail=1
  fi
  IPT_QOS_SET=Bad-Name timeout 10 "$exe" $sub > "$tmp/out" 2>&1; rc=$?
  if [ $rc -ne 64 ] || ! grep -q "Bad-Name" "$tmp/out"; then echo "FAIL $name bad IPT_QOS_SET: exit $rc (want 64 naming it)"; fail=1; fi
  # A QoS set the profiles file does not define refuses to start (78), naming it.
  timeout 10 "$exe" --qos-set nosuchset $sub > "$tmp/out" 2>&1; rc=$?
  if [ $rc -ne 78 ] || ! grep -q "nosuchset:ipt_participant" "$tmp/out"; then
    echo "FAIL $name unknown --qos-set: exit $rc (want 78 naming it): $(head -c 300 "$tmp/out")"; fail=1
  fi
  # A --set override is validated like the file: an unknown key refuses to start.
  if timeout 10 "$exe" --help 2>/dev/null | grep -q -- "--set"; then
    timeout 10 "$exe" --set this_key_does_not_exist_anywhere=1 $sub > "$tmp/out" 2>&1; rc=$?
    if [ $rc -ne 78 ] || ! grep -q "this_key_does_not_exist_anywhere" "$tmp/out"; then
      echo "FAIL $name bad --set: exit $rc (want 78 naming the key): $(head -c 300 "$tmp/out")"; fail=1
    fi
  fi
  [ $fail -eq 0 ] && echo "ok   $name"
done
[ $count -gt 0 ] || { echo "FAIL no executables in $bin_dir"; exit 1; }
# A set with a participant profile but without a role: the first entity of that role refuses (78),
# naming the missing profile, instead of failing as an internal error.
if [ -x "$bin_dir/ipt-dds-probe" ]; then
  cat > "$tmp/partial.xml" <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="partial:ipt_participant"><rtps/></participant>
</profiles>
XML
  timeout 10 "$bin_dir/ipt-dds-probe" --profiles "$tmp/partial.xml" --qos-set partial --domain 139 \
      pub --role state --wait-match-s 0 > "$tmp/out" 2>&1; rc=$?
  if [ $rc -ne 78 ] || ! grep -q "partial:state_writer" "$tmp/out"; then
    echo "FAIL ipt-dds-probe missing role profile: exit $rc (want 78 naming it): $(head -c 300 "$tmp/out")"; fail=1
  else
    echo "ok   missing role profile -> 78"
  fi
fi
exit $fail
