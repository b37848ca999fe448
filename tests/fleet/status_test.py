#!/usr/bin/env python3
"""`ipt-fleet status` prints the fleet table from a running monitor (HTTP) and from the history
file (--db), and fails clearly when no monitor answers."""
import os
import subprocess
import time

import fleet_harness as h


def status(a, *extra):
    r = subprocess.run([os.path.join(a.bin, "ipt-fleet"), "status", *extra], capture_output=True, timeout=30)
    return r.returncode, r.stdout.decode(), r.stderr.decode()


def main():
    a = h.args(__doc__)
    db = os.path.join(a.workdir, "history.sqlite")
    h.start_sim(a, vehicles=2, nodes=5, travel_min=2, travel_max=3)
    mon, port = h.start_monitor(a, "monitor", db)
    h.wait_for(lambda: len(h.get(port, "/api/vehicles")[1]["vehicles"]) == 2, 30, "two vehicles")
    h.wait_for(lambda: h.get(port, "/api/missions?outcome=done&limit=1")[1]["missions"], 90, "a finished mission")
    rc, out, err = status(a, "--url", f"http://127.0.0.1:{port}", "--nodes")
    print(out)
    h.check(rc == 0, f"status exit 0 ({err.strip()})")
    for word in ("VEHICLE", "PHASE", "vehicle-0", "vehicle-1", "online", "node-4", "CHARGE DUE", "2 vehicles"):
        h.check(word in out, f"status table shows {word!r}")
    time.sleep(0.5)
    rc, out, err = status(a, "--db", db, "--nodes")
    print(out)
    h.check(rc == 0, f"status --db exit 0 ({err.strip()})")
    h.check("vehicle-0" in out and "5 nodes" in out, "status --db shows vehicles and nodes from the history")
    h.stop(mon)
    rc, out, err = status(a, "--url", f"http://127.0.0.1:{port}")
    h.check(rc != 0 and "cannot reach the monitor" in err, f"no monitor: exit {rc} with a clear message")
    print("PASS")


if __name__ == "__main__":
    main()
