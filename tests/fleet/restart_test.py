#!/usr/bin/env python3
"""Restart the monitor mid-run (once killed hard, once stopped cleanly) while simulated missions
run, then check against the simulator's own account (its truth file) that no mission, node or
soil record is lost or duplicated in the SQLite history, and that a restarted monitor shows the
current state of every vehicle at once (late joiner)."""
import os
import signal
import time

import fleet_harness as h


def finished(port):
    _, m = h.get(port, "/api/missions?limit=1000")
    return [x for x in m["missions"] if x["terminal"]]


def main():
    a = h.args(__doc__)
    db = os.path.join(a.workdir, "history.sqlite")
    vehicles, nodes, missions = 3, 12, 6
    sim, truth_path = h.start_sim(a, vehicles=vehicles, nodes=nodes, missions=missions, linger=6)
    mon, port = h.start_monitor(a, "monitor-1", db)
    h.wait_for(lambda: len(finished(port)) >= 2, 90, "two finished missions")

    # 1: killed hard (no clean commit): only what was committed survives; acks were withheld for
    # the rest, so the simulator re-sends those chunks.
    h.stop(mon, sig=signal.SIGKILL)
    time.sleep(2.0)
    mon, port = h.start_monitor(a, "monitor-2", db)
    t0 = time.monotonic()
    # A late joiner's view is complete once every vehicle is online AND its latest estimate came
    # back: each topic has its own reader, matched and replayed (transient local) on its own, so
    # the vehicles are online (MissionStatus, GantryState heartbeats) typically 20-70 ms before
    # the AlignmentEstimate replay lands (measured over 8 restarts: 7 had 0 of 3 estimates at that
    # moment). A vehicle between missions publishes no new estimate, so only the replay brings it.
    def view():
        v = h.get(port, "/api/vehicles")[1]["vehicles"]
        return v if len(v) == vehicles and all(x["online"] and x.get("estimate") for x in v) else None
    vs = h.wait_for(view, 10, "every vehicle online with its latest estimate after the restart")
    print(f"restarted monitor shows {len(vs)} vehicles online, with estimates, after {time.monotonic() - t0:.2f} s")
    h.check(time.monotonic() - t0 < 10, "late joiner sees every vehicle and its estimate within 10 s")
    ests = [v["estimate"] for v in vs]
    bad = [e for e in ests if not (0 < e["mode_mass"] <= 1 and 0 <= e["mode_x_m"] <= 0.8 and 0 <= e["mode_y_m"] <= 0.8)]
    h.check(not bad, f"the latest estimates of all {len(ests)} vehicles carry the posterior mode ({bad})")
    _, ns = h.get(port, "/api/nodes")
    h.check(ns["total"] == nodes, f"all {nodes} nodes known after restart ({ns['total']})")
    h.wait_for(lambda: len(finished(port)) >= 5, 90, "more finished missions")

    # 2: clean stop, and a long outage (25 s): vehicles finish more than one mission while the
    # monitor is down. The state topic keeps only each vehicle's newest status; the earlier ones
    # come back from ipt/MissionRecord (the last 32 finished missions per vehicle).
    h.check(h.stop(mon) == 0, "monitor exits 0 on SIGTERM")
    down_ns = time.time_ns()
    time.sleep(25.0)
    up_ns = time.time_ns()
    mon, port = h.start_monitor(a, "monitor-3", db)

    # Let the simulator finish its quota (it lingers until its chunks are acknowledged).
    h.wait_for(lambda: sim.poll() is not None, 150, "the simulator to finish its missions")
    h.check(sim.returncode == 0, "simulator exit 0")
    time.sleep(1.0)
    h.check(h.stop(mon) == 0, "monitor exits 0")

    import json
    truth = json.load(open(truth_path))
    sim_missions = {(m["vehicle_id"], m["mission_id"]): m["outcome"] for m in truth["missions"]}
    h.check(len(sim_missions) == vehicles * missions, f"simulator finished {len(sim_missions)} missions")
    rows = h.db_query(db, "SELECT vehicle_id, mission_id, outcome FROM missions")
    stored = {}
    for v, mid, outcome in rows:
        stored.setdefault((v, str(mid)), []).append(outcome)
    dup = [k for k, o in stored.items() if len(o) > 1]
    h.check(not dup, f"no mission stored twice ({len(rows)} rows)")
    lost = [k for k in sim_missions if k not in stored]
    h.check(not lost, f"no finished mission lost (missing: {lost})")
    wrong = [k for k, o in sim_missions.items() if k in stored and stored[k][0] != o]
    h.check(not wrong, f"every stored outcome matches the simulator ({wrong})")
    extra = [k for k in stored if k not in sim_missions]
    h.check(not extra, f"no mission the simulator did not run ({extra})")

    # Missions that ended during the outage and were not their vehicle's newest when the monitor
    # came back (the next one had started): the state topic no longer held them.
    rows = h.db_query(db, "SELECT vehicle_id, started_ns, ended_ns FROM missions ORDER BY vehicle_id, started_ns")
    hidden = [(v, e) for (v, s0, e), nxt in zip(rows, rows[1:] + [(None, None, None)])
              if down_ns < e < up_ns and nxt[0] == v and nxt[1] < up_ns]
    print(f"missions that ended during the 25 s outage behind a newer one: {len(hidden)}")
    h.check(len(hidden) >= 1, f"missions that finished while the monitor was down, behind newer ones, are stored ({len(hidden)})")

    soil = h.db_query(db, "SELECT count(*), count(DISTINCT node_id || '/' || record_id) FROM soil")[0]
    h.check(soil[0] == soil[1], f"soil records unique ({soil[0]} rows)")
    h.check(soil[0] == truth["records_sent"],
            f"every soil record the nodes uploaded is stored: {soil[0]} of {truth['records_sent']}")
    h.check(truth["unacked_chunks"] == 0, "every chunk was acknowledged end to end")
    # Per node the stored record ids are exactly 1..max (no hole).
    holes = h.db_query(db, "SELECT node_id, count(*), max(record_id) FROM soil GROUP BY node_id "
                           "HAVING count(*) != max(record_id)")
    h.check(not holes, f"no hole in any node's record ids ({holes})")
    node_rows = h.db_query(db, "SELECT count(*) FROM nodes")[0][0]
    h.check(node_rows == nodes, f"{node_rows} node rows")
    battery = h.db_query(db, "SELECT count(*) FROM node_battery")[0][0]
    h.check(battery >= nodes, f"battery history stored ({battery} points)")
    print("PASS")


if __name__ == "__main__":
    main()
