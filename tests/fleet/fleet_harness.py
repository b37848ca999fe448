"""Process harness for the fleet system tests: starts ipt-fleet and ipt-fleet-sim, waits with
timeouts, and stops every process it started (also on failure or when ctest kills the test)."""
import argparse
import atexit
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import urllib.error
import urllib.request

_procs = []
_workdir = None


def _print_log_tails(lines=25):
    """The last lines of every process log, so a failure in CI shows what the processes saw."""
    if not _workdir or not os.path.isdir(_workdir):
        return
    for name in sorted(os.listdir(_workdir)):
        if not name.endswith(".log"):
            continue
        with open(os.path.join(_workdir, name), errors="replace") as f:
            tail = f.readlines()[-lines:]
        print(f"----- last {len(tail)} lines of {name} -----")
        sys.stdout.write("".join(tail))
    sys.stdout.flush()


def _stop_all(*_):
    for p in list(_procs):
        stop(p, timeout=5)
    if _:  # SIGTERM (ctest's timeout): say what the processes saw, then fail
        print("stopped by SIGTERM (ctest timeout?)")
        _print_log_tails()
        sys.exit(1)


def _excepthook(kind, value, tb):
    sys.__excepthook__(kind, value, tb)
    _stop_all()
    _print_log_tails()


atexit.register(_stop_all)
sys.excepthook = _excepthook
signal.signal(signal.SIGTERM, _stop_all)


def args(description):
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--profiles", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--workdir", required=True)
    a = ap.parse_args()
    global _workdir
    _workdir = a.workdir
    shutil.rmtree(a.workdir, ignore_errors=True)
    os.makedirs(a.workdir)
    return a


def start(name, cmd, workdir):
    log = open(os.path.join(workdir, name + ".log"), "ab")
    p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    p.name = name
    _procs.append(p)
    return p


def stop(p, sig=signal.SIGTERM, timeout=10):
    if p.poll() is None:
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            pass
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=5)
    if p in _procs:
        _procs.remove(p)
    return p.returncode


def wait_for(pred, timeout, what):
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        try:
            last = pred()
            if last:
                return last
        except (OSError, ValueError, KeyError, urllib.error.URLError) as e:
            last = e
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout} s waiting for {what} (last: {last!r})")


def get(port, path, timeout=5):
    """Returns (status, parsed JSON)."""
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=timeout) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def start_monitor(a, name, db, extra_yaml=""):
    port_file = os.path.join(a.workdir, name + ".port")
    if os.path.exists(port_file):
        os.remove(port_file)
    cfg = os.path.join(a.workdir, name + ".yaml")
    with open(cfg, "w") as f:
        f.write(f"history:\n  path: {db}\n  commit_period_s: 0.2\nhttp:\n  port: 0\n  port_file: {port_file}\n"
                f"  poll_period_s: 0.3\n{extra_yaml}")
    p = start(name, [os.path.join(a.bin, "ipt-fleet"), "--config", cfg, "--profiles", a.profiles,
                     "--domain", str(a.domain)], a.workdir)
    port = wait_for(lambda: os.path.exists(port_file) and int(open(port_file).read().strip() or 0),
                    30, f"{name} to listen")
    return p, port


SIM_YAML = """fleet:
  vehicles: {vehicles}
  nodes: {nodes}
  seed: {seed}
  missions_per_vehicle: {missions}
  linger_s: {linger}
vehicle:
  travel_min_s: {travel_min}
  travel_max_s: {travel_max}
  gantry_speed_m_s: 0.25
  settle_s: 0.2
  reading_s: 0.2
  target_energy_j: 15
  charge_timeout_s: 10
  charge_power_w: 8
  failure_probability: 0.25
  particles: 800
  cloud_particles: 300
node:
  status_period_s: 1.0
  reading_period_s: 2.0
  initial_records: 20
  chunk_period_s: 0.2
  ack_timeout_s: 3.0
"""


def start_sim(a, name="sim", vehicles=3, nodes=12, seed=11, missions=0, linger=0, travel_min=4, travel_max=6):
    cfg = os.path.join(a.workdir, name + ".yaml")
    with open(cfg, "w") as f:
        f.write(SIM_YAML.format(vehicles=vehicles, nodes=nodes, seed=seed, missions=missions, linger=linger,
                                travel_min=travel_min, travel_max=travel_max))
    truth = os.path.join(a.workdir, name + "-truth.json")
    p = start(name, [os.path.join(a.bin, "ipt-fleet-sim"), "--config", cfg, "--profiles", a.profiles,
                     "--domain", str(a.domain), "--truth", truth], a.workdir)
    return p, truth


def db_query(db, sql):
    c = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=10)
    try:
        return c.execute(sql).fetchall()
    finally:
        c.close()


def check(cond, msg):
    if not cond:
        raise AssertionError(msg)
    print("ok  ", msg)
