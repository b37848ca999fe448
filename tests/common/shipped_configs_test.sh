#!/usr/bin/env bash
# Every shipped config in deploy/configs/ is valid for the component that reads it: each key exists
# in that component's schema (`--print-config` with `--config` refuses unknown keys, wrong types
# and out-of-range values with exit 78). A config no component is mapped to fails the test, so a
# new file cannot go unchecked.
#   shipped_configs_test.sh BIN_DIR CONFIG_DIR
set -u
bin=${1:?}; dir=${2:?}
fail=0; n=0
for f in "$dir"/*.yaml; do
  base=$(basename "$f" .yaml)
  case "$base" in
    actuator-fake-grbl) exe=ipt-fake-grbl ;;
    actuator-*) exe=ipt-actuator ;;
    bridge-*) exe=ipt-bridge ;;
    estimator) exe=ipt-estimator ;;
    fleet-bench) exe=ipt-fleet-bench ;;
    fleet-sim) exe=ipt-fleet-sim ;;
    fleet) exe=ipt-fleet ;;
    mission) exe=ipt-mission ;;
    node-archive) exe=ipt-node-archive ;;
    node-sim-*) exe=ipt-node-sim ;;
    sensor-sysfs-feeder) exe=ipt-sysfs-feeder ;;
    sensor-*) exe=ipt-sensor ;;
    *) echo "FAIL $base.yaml: no component is mapped to it (add it to $0)"; fail=1; continue ;;
  esac
  if [ ! -x "$bin/$exe" ]; then
    echo "skip $base.yaml: $exe not built"
    continue
  fi
  if out=$("$bin/$exe" --config "$f" --print-config 2>&1 >/dev/null); then
    echo "ok   $base.yaml ($exe)"
    n=$((n + 1))
  else
    echo "FAIL $base.yaml ($exe): $out"
    fail=1
  fi
done
[ "$n" -gt 0 ] || { echo "FAIL: no config checked"; exit 1; }
[ "$fail" -eq 0 ] && echo "all $n shipped configs valid" || exit 1
