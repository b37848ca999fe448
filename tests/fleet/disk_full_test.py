#!/usr/bin/env python3
"""The fleet monitor on a full disk (issue 12; root: a 4 MB tmpfs): while its history commits fail,
/healthz answers 503 naming the error (it said "ok" before), /metrics shows
ipt_fleet_store_failing 1, the process stays up and keeps serving; once space returns the commits
succeed again, /healthz says ok and new missions reach the history."""
import os
import subprocess
import sys
import time

import fleet_harness as h


def main():
    a = h.args(__doc__)
    if os.geteuid() != 0:
        print("SKIP: needs root (mount -t tmpfs)")
        sys.exit(77)
    disk = os.path.join(a.workdir, "disk")
    os.makedirs(disk, exist_ok=True)
    subprocess.run(["umount", disk], capture_output=True)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", disk]).returncode != 0:
        print("SKIP: cannot mount a tmpfs")
        sys.exit(77)
    try:
        run(a, disk)
    finally:
        h._stop_all()
        subprocess.run(["umount", disk])


def run(a, disk):
    db = os.path.join(disk, "history.sqlite")
    mon, port = h.start_monitor(a, "monitor", db)
    h.check(h.get(port, "/healthz") == (200, {"status": "ok"}), "/healthz ok at start")
    filler = os.path.join(disk, "filler")
    with open(filler, "wb") as f:
        try:
            while True:
                f.write(b"\0" * 65536)
                f.flush()
        except OSError:
            pass
    h.start_sim(a, vehicles=2, nodes=4, travel_min=1, travel_max=2)
    st, body = h.wait_for(lambda: (lambda r: r if r[0] == 503 else None)(h.get(port, "/healthz")), 30,
                          "/healthz 503 while commits fail")
    print(body)
    h.check(st == 503 and body["status"] == "store failing" and "full" in body["store_error"],
            "/healthz 503 names the store error")
    import urllib.request
    text = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read().decode()
    h.check("ipt_fleet_store_failing 1" in text, "/metrics: ipt_fleet_store_failing 1")
    time.sleep(3)
    h.check(mon.poll() is None, "the monitor stays up on a full disk")
    h.check(h.get(port, "/api/summary")[0] == 200, "and keeps serving the API")
    os.remove(filler)
    h.wait_for(lambda: h.get(port, "/healthz") == (200, {"status": "ok"}), 30, "/healthz ok once space returns")
    h.check(True, "/healthz ok again once space returns")
    h.wait_for(lambda: h.db_query(db, "SELECT count(*) FROM missions")[0][0] > 0, 60, "missions in the history again")
    h.check(True, "missions reach the history again")
    text = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read().decode()
    h.check("ipt_fleet_store_failing 0" in text, "/metrics: ipt_fleet_store_failing 0")
    print("PASS")


if __name__ == "__main__":
    main()
