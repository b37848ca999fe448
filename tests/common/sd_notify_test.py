#!/usr/bin/env python3
"""One executable speaks sd_notify as a Type=notify unit with WatchdogSec expects.

A unix datagram socket made here plays systemd's notify socket. The executable runs with
NOTIFY_SOCKET pointing at it and WATCHDOG_USEC set; the test asserts READY=1 (once, before any
WATCHDOG=1), at least --min-watchdog WATCHDOG=1 pings spaced by 0.4 to 0.8 of the period (derived
from WATCHDOG_USEC: not a fixed rate, and early enough for systemd), then after SIGTERM STOPPING=1
last and exit 0. Every wait has a deadline; the process is killed and the socket removed on any
failure. "@WORK@" in ARGS is replaced by the test's temporary directory (also its cwd).

  sd_notify_test.py [--timeout-s S] [--min-watchdog N] [--watchdog-usec U] EXECUTABLE -- ARGS...
"""
import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("executable")
    ap.add_argument("--timeout-s", type=float, default=20.0, help="deadline for READY=1")
    ap.add_argument("--min-watchdog", type=int, default=4)
    ap.add_argument("--watchdog-usec", type=int, default=2_000_000)
    ap.add_argument("args", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    name = os.path.basename(a.executable)

    work = tempfile.mkdtemp(prefix="ipt-sd-notify-")
    sock_path = os.path.join(work, "notify.sock")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(sock_path)
    sock.settimeout(0.2)
    env = dict(os.environ, NOTIFY_SOCKET=sock_path, WATCHDOG_USEC=str(a.watchdog_usec))
    env.pop("WATCHDOG_PID", None)  # a stale one would make sd_watchdog_enabled() say no
    args = [x.replace("@WORK@", work) for x in args]
    messages = []  # (time since start, message)
    t0 = time.monotonic()
    proc = subprocess.Popen([a.executable] + args, env=env, cwd=work)

    def receive_until(pred, deadline_s):
        end = time.monotonic() + deadline_s
        while time.monotonic() < end:
            if pred():
                return True
            try:
                data = sock.recv(4096).decode(errors="replace")
                messages.append((time.monotonic() - t0, data.replace("\n", " ")))
            except socket.timeout:
                # The queue is drained before recv times out: a dead process has nothing more.
                if proc.poll() is not None:
                    return pred()
        return pred()

    def count(word):
        return sum(1 for _, m in messages if word in m.split())

    ok = True
    rc = None
    try:
        if not receive_until(lambda: count("READY=1") >= 1, a.timeout_s):
            print(f"{name}: no READY=1 within {a.timeout_s} s (exit {proc.poll()})")
            ok = False
        # Pings at half the period: min_watchdog of them take about min_watchdog * period / 2.
        period_s = a.watchdog_usec / 1e6
        if ok and not receive_until(lambda: count("WATCHDOG=1") >= a.min_watchdog,
                                    a.min_watchdog * period_s + 5.0):
            print(f"{name}: fewer than {a.min_watchdog} WATCHDOG=1 (exit {proc.poll()})")
            ok = False
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                rc = proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                print(f"{name}: still running 15 s after SIGTERM")
                ok = False
        else:
            rc = proc.returncode
            print(f"{name}: exited before SIGTERM with {rc}")
            ok = False
        receive_until(lambda: count("STOPPING=1") >= 1, 2.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        sock.close()
        shutil.rmtree(work, ignore_errors=True)

    ready, dog, stop = count("READY=1"), count("WATCHDOG=1"), count("STOPPING=1")
    first = {w: next((t for t, m in messages if w in m.split()), None) for w in ("READY=1", "WATCHDOG=1", "STOPPING=1")}
    print(f"{name}: READY={ready} WATCHDOG={dog} STOPPING={stop} exit={rc} first={first}")
    for t, m in messages:
        if "WATCHDOG=1" not in m.split():
            print(f"  {t:6.2f} s  {m}")
    ok = ok and rc == 0 and ready == 1 and dog >= a.min_watchdog and stop == 1
    # READY first, STOPPING last: the order a Type=notify unit relies on.
    ok = ok and first["WATCHDOG=1"] is not None and first["READY=1"] <= first["WATCHDOG=1"]
    ok = ok and "STOPPING=1" in messages[-1][1].split()
    pings = [t for t, m in messages if "WATCHDOG=1" in m.split()]
    gaps = [b - a_ for a_, b in zip(pings, pings[1:])]
    period_s = a.watchdog_usec / 1e6
    bad = [g for g in gaps if not 0.4 * period_s <= g <= 0.8 * period_s]
    print(f"{name}: watchdog gaps {[round(g, 3) for g in gaps]} s for a {period_s} s period")
    if bad:
        print(f"{name}: gaps {bad} outside [{0.4 * period_s}, {0.8 * period_s}] s")
        ok = False
    print(f"{name}: {'PASS' if ok else 'FAIL'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
