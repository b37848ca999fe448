# Shared by deploy/sim-mission.sh and tests/run.sh: install missing packages, configure, build.
# Usage: source deploy/lib/common.sh; ipt_ensure_packages FILE...; ipt_build
IPT_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
IPT_BUILD_DIR=${IPT_BUILD_DIR:-$IPT_ROOT/build}
IPT_JOBS=${IPT_JOBS:-2}

ipt_log() { printf '[%s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

# Installs every package listed in the given files that is not installed yet.
ipt_ensure_packages() {
  local missing=() pkg
  for pkg in $(grep -hv '^\s*#' "$@" | awk 'NF{print $1}' | sort -u); do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  ipt_log "installing: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq || { ipt_log "apt-get update failed"; return 1; }
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" || {
    ipt_log "apt-get install failed for: ${missing[*]}"; return 1; }
}

ipt_build() {
  ipt_log "configuring in $IPT_BUILD_DIR"
  cmake -S "$IPT_ROOT" -B "$IPT_BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" > "$IPT_BUILD_DIR.cmake.log" 2>&1 || {
    cat "$IPT_BUILD_DIR.cmake.log"; ipt_log "cmake configure failed"; return 1; }
  ipt_log "building with -j$IPT_JOBS"
  cmake --build "$IPT_BUILD_DIR" -j"$IPT_JOBS" || { ipt_log "build failed"; return 1; }
}
