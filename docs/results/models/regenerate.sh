#!/usr/bin/env bash
# Regenerates the committed model results from the default plant, bit-identically:
#   components/physics/data/empirical_default.yaml   eq. 15 fit to sweeps with seed 1
#   docs/results/models/report.md + *.svg            both models against fresh sweeps with seed 2
# Usage: docs/results/models/regenerate.sh [BUILD_DIR]     (default: build; needs bin/ipt-model)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
tool="$build/bin/ipt-model"
[[ -x "$tool" ]] || { echo "regenerate.sh: $tool not found; build the ipt-model target first" >&2; exit 66; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$root"
# Section 3.1 of the paper: 16..30 cm in 2 cm steps, 1 mm resolution over 0..30 cm, repeats averaged.
"$tool" sweep --out "$work/sweeps_fit.csv" --repeats 5 --seed 1
"$tool" sweep --out "$work/sweeps_eval.csv" --repeats 5 --seed 2
# The far tail (0.30-0.60 m, 5 mm, seed 3) on its own stream, appended to the fit sweeps: the fit
# still uses 0..30 cm only; the tail gives the far-field floor the model tapers to past 30 cm.
"$tool" sweep --out "$work/sweeps_far.csv" --repeats 5 --seed 3 --lateral-max 0.6 --lateral-step 0.005
awk -F, '/^#/ || /^distal_m/ {next} $2 > 0.3 + 1e-9' "$work/sweeps_far.csv" >> "$work/sweeps_fit.csv"
"$tool" fit --sweeps "$work/sweeps_fit.csv" --label "default plant, seed 1, 5 repeats; far tail seed 3" \
  --out components/physics/data/empirical_default.yaml
"$tool" report --sweeps "$work/sweeps_eval.csv" --label "default plant, seed 2, 5 repeats" \
  --empirical components/physics/data/empirical_default.yaml --out-dir docs/results/models
"$tool" bench --empirical components/physics/data/empirical_default.yaml --seed 1 | tee docs/results/models/bench.txt
