#!/usr/bin/env python3
"""Every registered test carries a tier label, so `ctest -L unit` (or -L system ...) selects
whole tiers and skips no suite: reads `ctest --show-only=json-v1` of the build tree.
    test_labels_test.py BUILD_DIR"""
import json
import subprocess
import sys

build = sys.argv[1]
out = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1"], capture_output=True, text=True, check=True)
tests = json.loads(out.stdout)["tests"]
tiers = {"unit", "loop", "component", "dds", "system", "field", "fleet", "security", "bench", "fuzz"}
missing, unknown = [], []
for t in tests:
    labels = set()
    for p in t.get("properties", []):
        if p["name"] == "LABELS":
            for v in p["value"]:
                labels.update(v.split(","))
    if not labels:
        missing.append(t["name"])
    elif not labels & tiers:
        unknown.append(f'{t["name"]} ({",".join(sorted(labels))})')
for name in missing:
    print(f"FAIL no label: {name}")
for name in unknown:
    print(f"FAIL no tier among {sorted(tiers)}: {name}")
print(f"{len(tests)} tests, {len(missing)} without a label, {len(unknown)} without a tier")
sys.exit(1 if missing or unknown or not tests else 0)
