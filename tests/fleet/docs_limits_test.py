#!/usr/bin/env python3
"""docs/fleet.md states the resource limits deploy/qos/profiles.xml really sets: for every set
(default, field:, secure:) each role has the max_instances the doc names, and max_samples =
max_instances * depth as the doc says (KEEP_ALL: the per-instance limit). A profile or doc figure that changes breaks this test."""
import re
import sys
import xml.etree.ElementTree as ET

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def main():
    root_dir = sys.argv[1]
    doc = open(f"{root_dir}/docs/fleet.md").read()
    para = doc[doc.index("**Fast DDS instance limits.**"):]
    para = " ".join(para[:para.index("\n\n")].split())
    m = re.search(r"`max_instances` (\d+) for ([a-z_, ]+?) and (\w+), (\d+) for (\w+) and (\d+) for (\w+),", para)
    if not m:
        sys.exit(f"FAIL: docs/fleet.md's instance-limits paragraph names no per-role max_instances: {para!r}")
    said = {}
    for n, roles in ((m.group(1), m.group(2).split(", ") + [m.group(3)]), (m.group(4), [m.group(5)]), (m.group(6), [m.group(7)])):
        for r in roles:
            said[r] = int(n)
    print("docs/fleet.md says:", said)
    if "set no resource" in doc:
        sys.exit("FAIL: docs/fleet.md still says the profiles set no resource limits")
    tree = ET.parse(f"{root_dir}/deploy/qos/profiles.xml")
    seen = 0
    failures = []
    for kind in ("data_writer", "data_reader"):
        for prof in tree.iter(NS + kind):
            name = prof.get("profile_name")
            role = name.split(":")[-1].rsplit("_", 1)[0]
            rl = prof.find(f"{NS}topic/{NS}resourceLimitsQos")
            if rl is None:
                failures.append(f"{name}: no resourceLimitsQos")
                continue
            inst = int(rl.find(NS + "max_instances").text)
            samples = int(rl.find(NS + "max_samples").text)
            per = int(rl.find(NS + "max_samples_per_instance").text)
            d = prof.find(f"{NS}topic/{NS}historyQos/{NS}depth")
            depth = int(d.text) if d is not None else per  # KEEP_ALL: per-instance limit
            seen += 1
            if per != depth:
                failures.append(f"{name}: max_samples_per_instance {per} != depth {depth}")
            if said.get(role) != inst:
                failures.append(f"{name}: max_instances {inst}, the doc says {said.get(role)}")
            if samples != inst * depth:
                failures.append(f"{name}: max_samples {samples} != max_instances {inst} * depth {depth}")
    print(f"{seen} role profiles checked")
    if seen < 30 or failures:
        sys.exit("FAIL: " + "; ".join(failures or [f"only {seen} role profiles found"]))
    print("PASS")


if __name__ == "__main__":
    main()
