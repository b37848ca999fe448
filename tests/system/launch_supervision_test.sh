#!/usr/bin/env bash
# ipt-launch supervision with stand-in children (no DDS): log prefixes, restart on failure up to
# max_restarts, no restart after exit 78, --until returns that component's code, SIGTERM stops a
# child that ignores SIGTERM with SIGKILL, nothing is left running, and --dry-run prints what
# really runs (overrides applied).
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init launch_supervision "$3"
cat > "$SYS_TMP/m.yaml" <<'YAML'
version: 1
defaults: {stop_timeout_s: 1}
components:
  - name: worker
    executable: /bin/sh
    args: [-c, "echo out-line; echo err-line >&2; sleep 1.5; exit 7"]
  - name: crasher
    executable: /bin/sh
    args: [-c, "echo crash-run; exit 3"]
    restart: {policy: on-failure, max_restarts: 2, delay_s: 0.1}
  - name: badconfig
    executable: /bin/sh
    args: [-c, "echo bad-run; exit 78"]
    restart: {policy: on-failure, max_restarts: 5, delay_s: 0.1}
  - name: stubborn
    executable: /bin/sh
    args: [-c, "trap '' TERM; echo $$ > ${IPT_RUN_DIR}/stubborn.pid; exec sleep 60"]
YAML
timeout 30 "$SYS_BIN/ipt-launch" "$SYS_TMP/m.yaml" --until worker > "$SYS_TMP/out.log" 2> "$SYS_TMP/err.log"
rc=$?
sys_check "--until returns the component's exit code ($rc)" [ $rc = 7 ]
sys_check "stdout lines are prefixed" grep -q '^\[worker\] out-line$' "$SYS_TMP/out.log"
sys_check "stderr lines are prefixed" grep -q '^\[worker\] err-line$' "$SYS_TMP/err.log"
sys_check "on-failure restarted twice (3 runs)" [ "$(grep -c '^\[crasher\] crash-run$' "$SYS_TMP/out.log")" = 3 ]
sys_check "exit 78 is not restarted (1 run)" [ "$(grep -c '^\[badconfig\] bad-run$' "$SYS_TMP/out.log")" = 1 ]
sys_check "a child ignoring SIGTERM was killed" grep -q 'stubborn did not stop.*SIGKILL' "$SYS_TMP/err.log"
pid=$(cat "$SYS_TMP/stubborn.pid" 2>/dev/null)
sys_check "nothing left running" bash -c "! kill -0 ${pid:-999999} 2>/dev/null"
# SIGTERM to the launcher stops everything.
timeout 30 "$SYS_BIN/ipt-launch" "$SYS_TMP/m.yaml" --only stubborn > "$SYS_TMP/out2.log" 2>&1 &
lp=$!
for _ in $(seq 1 50); do [ -s "$SYS_TMP/stubborn.pid" ] && [ "$(cat "$SYS_TMP/stubborn.pid")" != "$pid" ] && break; sleep 0.1; done
kill -TERM $lp; wait $lp; rc=$?
pid2=$(cat "$SYS_TMP/stubborn.pid")
sys_check "SIGTERM: launcher exits 0 ($rc)" [ $rc = 0 ]
sys_check "SIGTERM: children gone" bash -c "! kill -0 $pid2 2>/dev/null"
# --qos-set reaches every child as IPT_QOS_SET, over the manifest's env.
cat > "$SYS_TMP/q.yaml" <<'YAML'
components:
  - name: q
    executable: /bin/sh
    args: [-c, "echo qos=$IPT_QOS_SET"]
    env: {IPT_QOS_SET: other}
YAML
timeout 30 "$SYS_BIN/ipt-launch" "$SYS_TMP/q.yaml" --qos-set field --until q > "$SYS_TMP/q.log" 2>&1
sys_check "--qos-set field reaches the child" grep -q '^\[q\] qos=field$' "$SYS_TMP/q.log"
timeout 30 "$SYS_BIN/ipt-launch" "$SYS_TMP/q.yaml" --until q > "$SYS_TMP/q2.log" 2>&1
sys_check "without it the manifest's env holds" grep -q '^\[q\] qos=other$' "$SYS_TMP/q2.log"
# --dry-run prints what will really run: the --config-for file (not the manifest's), --arg,
# --domain and --qos-set applied; its "run:" line, executed by a shell, gives the child exactly
# the argv and environment the launcher gives it.
cat > "$SYS_TMP/show.sh" <<'SH'
#!/bin/sh
echo "argv=$*"
echo "env=$IPT_QOS_SET/$IPT_DOMAIN_ID/$SHOW_X"
SH
chmod +x "$SYS_TMP/show.sh"
: > "$SYS_TMP/manifest-cfg.yaml"; : > "$SYS_TMP/override.yaml"
cat > "$SYS_TMP/d.yaml" <<YAML
components:
  - name: show
    executable: $SYS_TMP/show.sh
    config: $SYS_TMP/manifest-cfg.yaml
    env: {SHOW_X: "from manifest", IPT_QOS_SET: other}
YAML
dargs=("$SYS_TMP/d.yaml" --config-for "show=$SYS_TMP/override.yaml" --arg show=--extra --domain 33 --qos-set field)
timeout 30 "$SYS_BIN/ipt-launch" "${dargs[@]}" --dry-run > "$SYS_TMP/dry.log" 2>&1; rc=$?
cat "$SYS_TMP/dry.log"
sys_check "--dry-run exits 0 ($rc)" [ $rc = 0 ]
sys_check "--dry-run names the --config-for file and the manifest's it replaced" \
  grep -qF "config:  $SYS_TMP/override.yaml  (--config-for; the manifest's was $SYS_TMP/manifest-cfg.yaml)" "$SYS_TMP/dry.log"
run_line=$(sed -n 's/^  run:     //p' "$SYS_TMP/dry.log")
sys_check "--dry-run's command line has the override, not the manifest's config" \
  bash -c "[[ '$run_line' == *'--config $SYS_TMP/override.yaml'* && '$run_line' != *manifest-cfg* ]]"
sys_check "--dry-run shows --qos-set over the manifest's env" grep -q '^  env:     IPT_QOS_SET=field  (--qos-set)$' "$SYS_TMP/dry.log"
(cd "$SYS_TMP" && env -i PATH="$PATH" bash -c "$run_line") > "$SYS_TMP/direct.out" 2>&1
timeout 30 "$SYS_BIN/ipt-launch" "${dargs[@]}" --until show > "$SYS_TMP/real.log" 2>&1
sed -n 's/^\[show\] //p' "$SYS_TMP/real.log" > "$SYS_TMP/real.out"
cat "$SYS_TMP/real.out"
sys_check "the real child got the override, --arg, --domain, --qos-set and the manifest env" \
  grep -qxF "argv=--config $SYS_TMP/override.yaml --domain 33 --extra" "$SYS_TMP/real.out"
sys_check "the real child's environment is the dry run's" grep -qxF "env=field/33/from manifest" "$SYS_TMP/real.out"
sys_check "running the dry run's line gives the same output as the launcher's child" \
  cmp -s "$SYS_TMP/direct.out" "$SYS_TMP/real.out"
# Invalid manifests are rejected with exit 78 naming the key.
printf 'components:\n  - {name: a, executable: x, colour: red}\n' > "$SYS_TMP/bad.yaml"
"$SYS_BIN/ipt-launch" "$SYS_TMP/bad.yaml" > "$SYS_TMP/bad.log" 2>&1; rc=$?
sys_check "invalid manifest: exit 78 ($rc) naming the key" bash -c "[ $rc = 78 ] && grep -q colour '$SYS_TMP/bad.log'"
sys_finish
