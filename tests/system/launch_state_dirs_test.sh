#!/usr/bin/env bash
# ipt-launch prepares the state folders its components write into, and runs them as the service
# user, like the systemd units (StateDirectory=ipt, User=ipt) — issue 16: on the launcher path
# /var/lib/ipt did not exist and ipt-node-archive died 10 times with exit 70. Root only (CI is
# root): a missing folder named by a config's store.path (or a --set override) is created 0750
# and owned by the children's user; the children run as that user (uid, groups, HOME) and still
# die with the launcher (PDEATHSIG after setuid); a folder that user cannot write, an unknown user,
# and, for a launcher that is not root, a folder it cannot create or another user, refuse to start
# (78) with the command that fixes it, before any child ran.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
if [ "$(id -u)" != 0 ]; then echo "SKIP: needs root (setuid to nobody)"; exit 77; fi
id nobody > /dev/null 2>&1 || { echo "SKIP: no user nobody"; exit 77; }
sys_init launch_state_dirs "$3"
T=$SYS_TMP
chmod 0755 "$T"   # mktemp -d is 0700: nobody must reach the folders below
NOGROUP=$(id -gn nobody)
P=$T/pids; mkdir -m 0777 "$P"  # where the child (as nobody) leaves its pid
cat > "$T/w.sh" <<'SH'
#!/bin/sh
# Writes where its config's store.path (or the last --set store.path=) points, like a component.
cfg=$2
path=$(sed -n 's/^  path: *//p' "$cfg")
for a in "$@"; do case $a in store.path=*) path=${a#store.path=};; esac; done
echo "user=$(id -un) groups=$(id -Gn) home=$HOME"
echo "$$" > "${IPT_RUN_DIR}/w.pid"
echo data > "$path" && echo "wrote $path"
[ -n "${W_SLEEP:-}" ] && exec sleep "$W_SLEEP"
exit 0
SH
chmod 0755 "$T/w.sh"
printf 'store:\n  path: %s\n' "$T/state/sub/w.sqlite" > "$T/w.yaml"
chmod 0644 "$T/w.yaml"
cat > "$T/m.yaml" <<YAML
components:
  - name: w
    executable: $T/w.sh
    config: $T/w.yaml
    user: nobody
    env: {IPT_RUN_DIR: $P}
YAML

# Dry run: says what it would create, creates nothing.
timeout 30 "$SYS_BIN/ipt-launch" "$T/m.yaml" --dry-run > "$T/dry.log" 2>&1; rc=$?
cat "$T/dry.log"
sys_check "dry run: exit 0 ($rc)" [ $rc = 0 ]
sys_check "dry run: names the user and the state file" bash -c "grep -q '^  user:    nobody (uid 65534' '$T/dry.log' && grep -qF 'state:   store.path = $T/state/sub/w.sqlite' '$T/dry.log'"
sys_check "dry run: says the folder will be created for nobody" grep -qF "folder $T/state/sub is missing: will be created (mode 0750, owner nobody:$NOGROUP)" "$T/dry.log"
sys_check "dry run: created nothing" [ ! -e "$T/state" ]

# The real run creates the folders for nobody, and the child runs as nobody and writes there.
timeout 30 "$SYS_BIN/ipt-launch" "$T/m.yaml" --until w > "$T/run.log" 2>&1; rc=$?
cat "$T/run.log"
sys_check "run: exit 0 ($rc)" [ $rc = 0 ]
sys_check "run: the child ran as nobody with its home" grep -q "^\[w\] user=nobody groups=.*home=$(getent passwd nobody | cut -d: -f6)\$" "$T/run.log"
sys_check "run: state folder and its parent created 0750 nobody:$NOGROUP" \
  bash -c "[ \"\$(stat -c '%a %U:%G' '$T/state/sub')\" = '750 nobody:$NOGROUP' ] && [ \"\$(stat -c '%a %U' '$T/state')\" = '750 nobody' ]"
sys_check "run: the child ran (left its pid)" [ -s "$P/w.pid" ]
sys_check "run: the child (as nobody) wrote its state file" bash -c "[ \"\$(stat -c %U '$T/state/sub/w.sqlite')\" = nobody ]"

# --set store.path=... in --arg is followed too.
timeout 30 "$SYS_BIN/ipt-launch" "$T/m.yaml" --until w --arg w=--set --arg "w=store.path=$T/other/x.sqlite" > "$T/set.log" 2>&1; rc=$?
sys_check "--set override: folder created and written ($rc)" bash -c "[ $rc = 0 ] && [ \"\$(stat -c %U '$T/other/x.sqlite')\" = nobody ]"

# A folder nobody cannot write: refused before the child runs, with the fix.
mkdir -m 0755 "$T/rootonly"
rm -f "$P/w.pid"
timeout 30 "$SYS_BIN/ipt-launch" "$T/m.yaml" --until w --arg w=--set --arg "w=store.path=$T/rootonly/w.sqlite" > "$T/ro.log" 2>&1; rc=$?
cat "$T/ro.log"
sys_check "unwritable folder: exit 78 ($rc)" [ $rc = 78 ]
sys_check "unwritable folder: names component, key, folder and the chown fix" \
  grep -qF "w: store.path = $T/rootonly/w.sqlite (--set): user nobody cannot write in folder $T/rootonly (Permission denied, owner root:root, mode 0755); run: chown nobody:$NOGROUP $T/rootonly" "$T/ro.log"
sys_check "unwritable folder: the child never ran" [ ! -e "$P/w.pid" ]
# A state file left by a run as root is caught too (SQLite could not open it for writing).
chown nobody "$T/rootonly"; echo x > "$T/rootonly/w.sqlite"; chmod 0644 "$T/rootonly/w.sqlite"
timeout 30 "$SYS_BIN/ipt-launch" "$T/m.yaml" --until w --arg w=--set --arg "w=store.path=$T/rootonly/w.sqlite" > "$T/rf.log" 2>&1; rc=$?
sys_check "root-owned state file: exit 78 with the chown fix ($rc)" \
  bash -c "[ $rc = 78 ] && grep -qF 'cannot write $T/rootonly/w.sqlite (Permission denied, owner root:root, mode 0644); run: chown nobody:$NOGROUP $T/rootonly/w.sqlite' '$T/rf.log'"

# An unknown user refuses to start and says how to create it.
timeout 30 "$SYS_BIN/ipt-launch" "$T/m.yaml" --user ipt-no-such-user > "$T/nouser.log" 2>&1; rc=$?
sys_check "unknown --user: exit 78 with the useradd command ($rc)" \
  bash -c "[ $rc = 78 ] && grep -q 'ipt-no-such-user: no such user; create it with: useradd --system --user-group' '$T/nouser.log'"

# Children run as nobody still die with a launcher killed by SIGKILL (PR_SET_PDEATHSIG is set
# after setuid, which clears it).
rm -f "$P/w.pid"
W_SLEEP=60 "$SYS_BIN/ipt-launch" "$T/m.yaml" --until w > "$T/kill.log" 2>&1 &
lp=$!; SYS_PIDS+=($lp)   # the launcher itself (no timeout wrapper: SIGKILL must reach it)
for _ in $(seq 1 100); do [ -s "$P/w.pid" ] && break; sleep 0.1; done
cpid=$(cat "$P/w.pid" 2>/dev/null)
sys_check "kill: the child (as nobody) is running" bash -c "[ -n '$cpid' ] && [ \"\$(ps -o user= -p ${cpid:-1})\" = nobody ]"
kill -KILL $lp; wait $lp 2>/dev/null
for _ in $(seq 1 50); do kill -0 "${cpid:-999999}" 2>/dev/null || break; sleep 0.1; done
sys_check "kill: the child died with the launcher" bash -c "! kill -0 ${cpid:-999999} 2>/dev/null"

# A launcher that is not root: it cannot create a folder in a root-owned one, nor switch users.
printf 'components:\n  - {name: w, executable: %s, config: %s}\n' "$T/w.sh" "$T/w.yaml" > "$T/plain.yaml"
as_nobody=(setpriv --reuid nobody --regid "$NOGROUP" --clear-groups)
timeout 30 "${as_nobody[@]}" "$SYS_BIN/ipt-launch" "$T/plain.yaml" --arg w=--set --arg "w=store.path=$T/rootonly2/w.sqlite" > "$T/nr.log" 2>&1; rc=$?
chown root "$T/rootonly"
cat "$T/nr.log"
sys_check "not root, folder it cannot create: exit 78 ($rc) with the install command" \
  bash -c "[ $rc = 78 ] && grep -qF 'folder $T/rootonly2 does not exist and ipt-launch (user nobody) cannot create it in $T (Permission denied, owner root:root, mode 0755); create it with: sudo install -d -m 0750 -o nobody -g $NOGROUP $T/rootonly2' '$T/nr.log'"
timeout 30 "${as_nobody[@]}" "$SYS_BIN/ipt-launch" "$T/plain.yaml" --user root > "$T/nr2.log" 2>&1; rc=$?
sys_check "not root, --user root: exit 78 ($rc), only root can" bash -c "[ $rc = 78 ] && grep -q 'only root can start the components as another user' '$T/nr2.log'"
sys_finish
