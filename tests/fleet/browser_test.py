#!/usr/bin/env python3
"""Loads the fleet dashboard in headless Debian Chromium while simulated missions run: the fleet
table shows every vehicle and node, a finished mission appears with its particle picture, the
page updates on its own, and screenshots are saved (fleet_dashboard.png, fleet_mission.png in the
work directory)."""
import os
import re
import shutil
import subprocess
import tempfile
import time

import fleet_harness as h

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run",
                  "--disable-dev-shm-usage", "--hide-scrollbars", "--window-size=1400,1000"]


def chromium(url, *, dump=False, screenshot=None, budget_ms=4000):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        raise AssertionError("chromium not installed (Debian package 'chromium', see tests/packages.txt)")
    profile = tempfile.mkdtemp(prefix="ipt-fleet-chromium-")
    try:
        cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}"]
        cmd += ["--dump-dom"] if dump else [f"--screenshot={screenshot}"]
        r = subprocess.run(cmd + [url], capture_output=True, timeout=120, start_new_session=True)
        if r.returncode != 0:
            raise AssertionError(f"chromium exit {r.returncode}: {r.stderr.decode()[-500:]}")
        return r.stdout.decode()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def attr(dom, name):
    m = re.search(rf'<body[^>]*\b{name}="(\d+)"', dom)
    return int(m.group(1)) if m else -1


def rows(dom, attr_name):
    return set(re.findall(rf'{attr_name}="([^"]+)"', dom))


def vehicle_rows(dom):
    out = {}
    for m in re.finditer(r'<tr data-vehicle-id="([^"]+)"(.*?)</tr>', dom, re.S):
        out[m.group(1)] = re.sub(r"\s+", " ", m.group(2))
    return out


def main():
    a = h.args(__doc__)
    vehicles, nodes = 3, 12
    db = os.path.join(a.workdir, "history.sqlite")
    h.start_sim(a, vehicles=vehicles, nodes=nodes, travel_min=3, travel_max=5)
    mon, port = h.start_monitor(a, "monitor", db)
    base = f"http://127.0.0.1:{port}/"

    def done_mission():
        _, m = h.get(port, "/api/missions?outcome=done&limit=5")
        for x in m["missions"]:
            _, d = h.get(port, f"/api/missions/{x['vehicle_id']}/{x['mission_id']}")
            if d.get("cloud") and len(d["cloud"]["particles"]) > 0 and len(d["path"]) > 1:
                return x
        return None

    m = h.wait_for(done_mission, 120, "a finished mission with a particle cloud")
    mission_key = f"{m['vehicle_id']}/{m['mission_id']}"
    print("finished mission", mission_key)

    dom1 = chromium(base, dump=True)
    want_v = {f"vehicle-{i}" for i in range(vehicles)}
    want_n = {f"node-{i}" for i in range(nodes)}
    h.check(want_v <= rows(dom1, "data-vehicle-id"), f"fleet table lists every vehicle {sorted(want_v)}")
    h.check(want_n <= rows(dom1, "data-node-id"), f"nodes table lists every node ({nodes})")
    h.check("charge due" in dom1 and "state of charge" in dom1, "nodes show battery and charge due")
    h.check(re.search(rf'data-mission="{re.escape(mission_key)}" data-phase="DONE"', dom1) is not None,
            f"missions table shows the finished mission {mission_key}")
    v1 = attr(dom1, "data-version")
    h.check(attr(dom1, "data-polls") >= 1 and v1 > 0, f"page polled the API (version {v1})")

    time.sleep(4.0)
    dom2 = chromium(base, dump=True)
    v2 = attr(dom2, "data-version")
    h.check(v2 > v1, f"data version advanced {v1} -> {v2}")
    r1, r2 = vehicle_rows(dom1), vehicle_rows(dom2)
    h.check(r1 != r2, "vehicle rows changed between loads (live fleet)")
    # Live updates within one page load: a longer budget lets the page poll several times.
    dom3 = chromium(base, dump=True, budget_ms=8000)
    h.check(attr(dom3, "data-polls") >= 3, f"the page keeps polling ({attr(dom3, 'data-polls')} polls)")
    first, last = attr(dom3, "data-first-version"), attr(dom3, "data-version")
    h.check(last > first > 0, f"the page updated itself while open (version {first} -> {last})")

    mission_url = f"{base}#/mission/{mission_key}"
    dom_m = chromium(mission_url, dump=True)
    particles = len(re.findall(r'class="particle"', dom_m))
    h.check(particles >= 50, f"mission page draws the particle cloud ({particles} particles)")
    h.check('class="path"' in dom_m, "mission page draws the gantry path")
    h.check('id="mission" data-phase="DONE"' in dom_m, "mission page shows the outcome DONE")
    h.check('class="gantry"' in dom_m and 'class="best"' in dom_m, "gantry and estimate markers drawn")

    dom_i = chromium(mission_url + "/1", dump=True)
    h.check("(showing 1," in dom_i, "mission page opens a stored early iteration (#/mission/.../1)")
    for name, url in (("fleet_dashboard.png", base), ("fleet_mission.png", mission_url),
                      ("fleet_mission_iteration1.png", mission_url + "/1")):
        path = os.path.join(a.workdir, name)
        chromium(url, screenshot=path)
        with open(path, "rb") as f:
            head = f.read(8)
        h.check(head == b"\x89PNG\r\n\x1a\n" and os.path.getsize(path) > 20000, f"screenshot {path}")

    # An unknown mission id in the URL: the page says so instead of breaking.
    dom_bad = chromium(f"{base}#/mission/vehicle-0/12345", dump=True)
    h.check("unknown mission" in dom_bad, "unknown mission is reported on the page")
    h.check(h.stop(mon) == 0, "monitor exits 0")
    print("PASS")


if __name__ == "__main__":
    main()
