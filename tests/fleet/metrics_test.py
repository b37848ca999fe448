#!/usr/bin/env python3
"""A running monitor's /metrics passes `promtool check metrics` (Prometheus' own linter: HELP and
TYPE for every family, counter names, histogram shape), and its counters only grow: scraped twice
with simulated vehicles and nodes publishing in between, no counter, lag bucket, _sum or _count
is lower in the second scrape, and the lag _count of a topic has grown. Exit 77 (skip) when
promtool (Debian package prometheus) is absent."""
import os
import re
import shutil
import subprocess
import sys
import urllib.request

import fleet_harness as h

SAMPLE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{[^}]*\})? (\S+)$')


def scrape(port, check_type=False):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5) as r:
        if check_type:
            h.check(r.headers.get("Content-Type", "").startswith("text/plain; version=0.0.4"),
                    f"/metrics content type {r.headers.get('Content-Type')!r}")
        return r.read().decode()


def promtool(text, name, workdir):
    path = os.path.join(workdir, name)
    with open(path, "w") as f:
        f.write(text)
    r = subprocess.run(["promtool", "check", "metrics"], input=text.encode(), capture_output=True, timeout=30)
    out = (r.stdout + r.stderr).decode().strip()
    h.check(r.returncode == 0 and not out, f"promtool check metrics on {name}: exit {r.returncode} {out!r}")


def parse(text):
    """{name+labels: value} of every sample that must never fall, and the TYPE of each family."""
    types = dict(re.findall(r'^# TYPE (\S+) (\S+)$', text, re.M))
    mono = {}
    for line in text.splitlines():
        m = SAMPLE.match(line)
        if not m:
            continue
        name, labels, value = m.group(1), m.group(2) or "", float(m.group(3))
        base = re.sub(r'_(bucket|sum|count)$', '', name)
        if types.get(name) == "counter" or types.get(base) in ("histogram", "summary") and base != name:
            mono[name + labels] = value
    return types, mono


def lag_counts(mono):
    return {k: v for k, v in mono.items() if k.startswith("ipt_fleet_ingest_lag_seconds_count")}


def main():
    a = h.args(__doc__)
    if not shutil.which("promtool"):
        print("SKIP: promtool not installed (Debian package prometheus)")
        sys.exit(77)
    db = os.path.join(a.workdir, "history.sqlite")
    h.start_sim(a, vehicles=2, nodes=6, travel_min=2, travel_max=3)
    _, port = h.start_monitor(a, "monitor", db)
    h.wait_for(lambda: len(h.get(port, "/api/vehicles")[1]["vehicles"]) == 2, 30, "two vehicles")

    first = scrape(port, check_type=True)
    promtool(first, "scrape-1.txt", a.workdir)
    types, mono1 = parse(first)
    h.check(types.get("ipt_fleet_ingest_lag_seconds") == "histogram", "the ingest lag is a histogram")
    h.check(all(types.get(g) == "gauge" for g in ("ipt_fleet_vehicles", "process_resident_memory_bytes")),
            "the gauges are typed")
    counts1 = lag_counts(mono1)
    h.check(counts1, f"lag histograms for {len(counts1)} topics in the first scrape")
    for key, n in counts1.items():
        inf = key.replace("_count{", "_bucket{").replace("}", ',le="+Inf"}')
        h.check(mono1.get(inf) == n, f"{inf} == {key} ({n:g})")

    # Ingest in between: wait until every topic's lag count has grown by at least 20 samples.
    def grown():
        _, m = parse(scrape(port))
        c = lag_counts(m)
        return all(c.get(k, 0) >= v + 20 for k, v in counts1.items())
    h.wait_for(grown, 60, "20 more samples of every topic")

    second = scrape(port)
    promtool(second, "scrape-2.txt", a.workdir)
    _, mono2 = parse(second)
    fell = [f"{k}: {v:g} -> {mono2.get(k)}" for k, v in mono1.items() if k not in mono2 or mono2[k] < v]
    h.check(not fell, f"none of {len(mono1)} counters/buckets/_sum/_count fell or vanished {fell[:5]}")
    counts2 = lag_counts(mono2)
    h.check(all(counts2[k] > v for k, v in counts1.items()),
            "every topic's lag _count grew: " + ", ".join(f"{k[k.index('{'):]} {v:g}->{counts2[k]:g}"
                                                           for k, v in counts1.items()))
    sums_grew = [k for k in mono1 if k.startswith("ipt_fleet_ingest_lag_seconds_sum") and mono2[k] > mono1[k]]
    h.check(sums_grew, f"lag _sum grew for {len(sums_grew)} topics")
    print("PASS")


if __name__ == "__main__":
    main()
