#!/usr/bin/env bash
# ASan + UBSan run of the unit, loop and component tiers (issue 15): a second build tree
# (build-sanitize/, -DIPT_SANITIZE=ON), then ctest on those labels. Any sanitizer report fails the
# test that triggered it (halt_on_error, UBSan without recovery). Needs what tests/run.sh installs.
#   tests/sanitize.sh [extra ctest args]
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${IPT_SANITIZE_BUILD:-$root/build-sanitize}
mkdir -p "$build"
cmake -S "$root" -B "$build" -DIPT_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j2
# new_delete_type_mismatch=0: Debian's libfastrtps 2.9 itself frees an RTPSReader member with the
# wrong size (operator delete(void*, 56) for a 64-byte object, in RTPSReader::~RTPSReader, when any
# DataReader is deleted): not our code, and not instrumented; every other check stays on.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:abort_on_error=0:new_delete_type_mismatch=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
cd "$build"
ctest -j2 -L 'unit|loop|component' --output-on-failure "$@"
