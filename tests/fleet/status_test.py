#!/usr/bin/env python3
"""`ipt-fleet status` prints the fleet table from a running monitor (HTTP) and from the history
file (--db), and fails clearly when no monitor answers; an idle ipt-mission (status mission_id 0)
is a live vehicle without a mission, never a stored mission."""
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
    # A real ipt-mission with no command yet publishes an IDLE MissionStatus with mission_id 0:
    # the vehicle is online, but that is no mission (issue 16: a phantom mission 0 was stored).
    idle = h.start("mission-idle", [os.path.join(a.bin, "ipt-mission"), "--profiles", a.profiles,
                                    "--domain", str(a.domain), "--set", "vehicle_id=vehicle-idle"], a.workdir)
    v = h.wait_for(lambda: [x for x in h.get(port, "/api/vehicles")[1]["vehicles"]
                            if x["vehicle_id"] == "vehicle-idle" and x["online"]], 30, "the idle ipt-mission's vehicle")
    h.check(v[0]["mission"] is None and v[0]["phase"] == "IDLE", "an idle mission controller: vehicle online, no mission")
    time.sleep(1.0)  # > commit_period_s: the status would be in the history by now
    missions = h.get(port, "/api/missions?limit=1000")[1]["missions"]
    h.check(all(m["mission_id"] != "0" for m in missions) and missions, "no mission 0 in /api/missions")
    h.check(h.db_query(db, "SELECT count(*) FROM missions WHERE mission_id=0")[0][0] == 0, "no mission 0 row in the history")
    h.stop(idle)
    h.stop(mon)
    rc, out, err = status(a, "--url", f"http://127.0.0.1:{port}")
    h.check(rc != 0 and "cannot reach the monitor" in err, f"no monitor: exit {rc} with a clear message")
    print("PASS")


if __name__ == "__main__":
    main()
