#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test. Fails on any failure.
#   tests/run.sh [extra ctest args, e.g. -L unit or -R physics]
set -euo pipefail
source "$(dirname "$0")/../deploy/lib/common.sh"
ipt_ensure_packages "$IPT_ROOT/deploy/packages.txt" "$IPT_ROOT/tests/packages.txt"
ipt_build -DIPT_BUILD_TESTS=ON
cd "$IPT_BUILD_DIR"
ipt_log "running tests"
ctest --output-on-failure --timeout 300 -j"${IPT_TEST_JOBS:-2}" "$@"
