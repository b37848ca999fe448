#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (Debian: clang, libclang-rt-14-dev) and runs each for
# RUNS inputs (default 1,000,000). Fails if a target crashes or a property check aborts.
#   tests/field/fuzz/run_fuzz.sh [RUNS] [OUT_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
runs=${1:-1000000}
out=${2:-${TMPDIR:-/tmp}/ipt-field-fuzz}
mkdir -p "$out"
if ! command -v clang++ >/dev/null || ! [ -e "$(clang++ -print-file-name=libclang_rt.fuzzer-x86_64.a 2>/dev/null)" ] &&
   ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "installing clang and libclang-rt-14-dev"
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo=sudo
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev
fi
radio="$root/components/sensor/radio"
flags=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I"$radio/include")
srcs=("$radio/src/frame.cpp" "$radio/src/chirpstack.cpp" "$radio/src/modem_line.cpp")
status=0
for target in frame uplink; do
  bin="$out/${target}_fuzz"
  stale=0
  for f in "$here/${target}_fuzz.cpp" "${srcs[@]}" "$radio"/include/ipt/radio/*.hpp; do
    [ "$f" -nt "$bin" ] && stale=1
  done
  if [ ! -x "$bin" ] || [ $stale -eq 1 ]; then
    echo "building $bin"
    clang++ "${flags[@]}" "$here/${target}_fuzz.cpp" "${srcs[@]}" -o "$bin"
  fi
  corpus="$out/corpus_$target"
  mkdir -p "$corpus"
  cp -n "$here/corpus/$target/"* "$corpus/" 2>/dev/null || true
  echo "fuzzing $target for $runs inputs"
  if "$bin" -runs="$runs" -max_len=1024 -seed=1 -print_final_stats=1 -artifact_prefix="$out/${target}_" \
       "$corpus" > "$out/$target.log" 2>&1; then
    grep -E "stat::number_of_executed_units|Done" "$out/$target.log" | sed "s/^/  $target: /"
  else
    echo "FUZZ FAILURE in $target:"; tail -40 "$out/$target.log"; status=1
  fi
done
exit $status
