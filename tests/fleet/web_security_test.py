#!/usr/bin/env python3
"""The fleet web under attack, against a real ipt-fleet process (one case per ctest test):

  slowloris     256 connections trickling a header line every 2 s plus 256 idle ones (kept open,
                re-opened as the server closes them): /healthz still answers (p50/p99 printed, every
                sample < 200 ms... p99 asserted, max < 1 s), the API too, and the server closes the
                slow ones with 408 after http.header_timeout_s and the idle ones after
                http.idle_timeout_s.
  flood         32 keep-alive clients x 300 requests, 2000 connect-and-drop connections and 400
                half-requests at once: every request answered 200, the process stays up; with
                http.max_connections 64, 300 idle connections evict each other and /healthz answers.
  bad_requests  oversized header, too many headers, 10 kB URI, huge/negative/doubled/non-numeric
                Content-Length, a 1 MB body, malformed request lines, bare LF, non-UTF-8 and NUL
                paths, unknown methods, broken chunked bodies: each answered with its 4xx and a JSON
                error, never 5xx, and the server still serves.
"""
import json
import os
import re
import selectors
import socket
import statistics
import sys
import threading
import time
import urllib.request

import fleet_harness as h


def pct(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100.0 * (len(xs) - 1))))]


def healthz_ms(port, timeout=2.0):
    """One /healthz on a new connection: latency in ms, or None when it failed or timed out."""
    t0 = time.monotonic()
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
            s.settimeout(timeout)
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            data = b""
            while b'{"status":"ok"}' not in data:
                chunk = s.recv(4096)
                if not chunk:
                    break
                data += chunk
        if not data.startswith(b"HTTP/1.1 200") or b'{"status":"ok"}' not in data:
            return None
    except OSError:
        return None
    return (time.monotonic() - t0) * 1000.0


def raw_request(port, payload, timeout=5.0, shut=False):
    """Sends raw bytes, returns (status or None, body bytes) of the first response."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.settimeout(timeout)
        try:
            s.sendall(payload)
            if shut:
                s.shutdown(socket.SHUT_WR)
        except OSError:
            pass  # the server may answer and close before the whole payload is sent
        data = b""
        try:
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                data += chunk
                head, sep, rest = data.partition(b"\r\n\r\n")
                if sep:
                    length = 0
                    for line in head.split(b"\r\n")[1:]:
                        k, _, v = line.partition(b":")
                        if k.strip().lower() == b"content-length":
                            length = int(v.strip())
                    if len(rest) >= length:
                        break
        except OSError:
            pass
    if not data.startswith(b"HTTP/1."):
        return None, data
    status = int(data.split(b" ", 2)[1])
    return status, data.partition(b"\r\n\r\n")[2]


class Attack:
    """Keeps `slow` slowloris and `idle` idle connections open (re-opening each one the server
    closes) in one thread; counts the 408s and closes it sees, with each connection's lifetime."""

    def __init__(self, port, slow, idle, trickle_s=2.0):
        self.port, self.slow_n, self.idle_n, self.trickle_s = port, slow, idle, trickle_s
        self.sel = selectors.DefaultSelector()
        self.stop_flag = threading.Event()
        self.slow_408 = []       # lifetimes (s) of slow connections the server answered 408
        self.slow_closed = 0     # slow connections closed without a 408
        self.idle_closed = []    # lifetimes (s) of idle connections the server closed
        self.open_failures = 0
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _open(self, kind):
        try:
            s = socket.create_connection(("127.0.0.1", self.port), timeout=5)
        except OSError:
            self.open_failures += 1
            return
        s.setblocking(False)
        st = {"kind": kind, "t0": time.monotonic(), "next": time.monotonic() + self.trickle_s, "n": 0, "rx": b""}
        if kind == "slow":
            try:
                s.send(b"GET /api/summary HTTP/1.1\r\nHost: x\r\n")
            except OSError:
                pass
        self.sel.register(s, selectors.EVENT_READ, st)

    def open_all(self):
        for _ in range(self.slow_n):
            self._open("slow")
        for _ in range(self.idle_n):
            self._open("idle")
        self.thread.start()

    def live(self):
        return len(self.sel.get_map())

    def _closed(self, key):
        s, st = key.fileobj, key.data
        self.sel.unregister(s)
        s.close()
        life = time.monotonic() - st["t0"]
        with self.lock:
            if st["kind"] == "slow":
                if st["rx"].startswith(b"HTTP/1.1 408"):
                    self.slow_408.append(life)
                else:
                    self.slow_closed += 1
            else:
                self.idle_closed.append(life)
        if not self.stop_flag.is_set():
            self._open(st["kind"])

    def _run(self):
        while not self.stop_flag.is_set():
            for key, _ in self.sel.select(timeout=0.1):
                try:
                    chunk = key.fileobj.recv(4096)
                except BlockingIOError:
                    continue
                except OSError:
                    chunk = b""
                if chunk:
                    key.data["rx"] += chunk
                    if b"\r\n\r\n" not in key.data["rx"]:
                        continue
                self._closed(key)
            now = time.monotonic()
            for key in list(self.sel.get_map().values()):
                st = key.data
                if st["kind"] == "slow" and now >= st["next"]:
                    st["next"] = now + self.trickle_s
                    st["n"] += 1
                    try:
                        key.fileobj.send(f"X-Slow-{st['n']}: {'a' * 8}\r\n".encode())
                    except OSError:
                        pass

    def close(self):
        self.stop_flag.set()
        self.thread.join(timeout=5)
        for key in list(self.sel.get_map().values()):
            self.sel.unregister(key.fileobj)
            key.fileobj.close()


def sample_healthz(port, duration_s, period_s=0.05):
    lat, failures = [], 0
    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        ms = healthz_ms(port)
        if ms is None:
            failures += 1
        else:
            lat.append(ms)
        time.sleep(period_s)
    return lat, failures


def report(name, lat, failures):
    print(f"{name}: {len(lat)} samples, {failures} failed, p50 {pct(lat, 50):.2f} ms, p99 {pct(lat, 99):.2f} ms, "
          f"max {max(lat):.2f} ms")


def case_slowloris(a):
    db = os.path.join(a.workdir, "history.sqlite")
    # The shipped defaults: header_timeout_s 10, idle_timeout_s 5, 4 workers, 768 connections.
    mon, port = h.start_monitor(a, "monitor", db)
    base, f0 = sample_healthz(port, 2.0)
    report("/healthz before the attack", base, f0)
    attack = Attack(port, slow=256, idle=256)
    attack.open_all()
    h.check(attack.live() == 512 and attack.open_failures == 0,
            f"512 attacking connections open (256 slowloris + 256 idle; {attack.open_failures} failed)")
    api_codes = []

    def api_probe():
        end = time.monotonic() + 14.0
        while time.monotonic() < end:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/summary", timeout=2) as r:
                    api_codes.append(r.status)
            except OSError as e:
                api_codes.append(repr(e))
            time.sleep(0.25)

    probe = threading.Thread(target=api_probe, daemon=True)
    probe.start()
    lat, failures = sample_healthz(port, 14.0)
    probe.join(timeout=10)
    live = attack.live()
    attack.close()
    report("/healthz under 256 slowloris + 256 idle connections", lat, failures)
    print(f"attack: {len(attack.slow_408)} slow connections answered 408 (lifetime median "
          f"{statistics.median(attack.slow_408) if attack.slow_408 else -1:.2f} s), {attack.slow_closed} closed "
          f"without 408, {len(attack.idle_closed)} idle closed (median "
          f"{statistics.median(attack.idle_closed) if attack.idle_closed else -1:.2f} s), {live} open at the end")
    h.check(failures == 0, f"/healthz never failed or timed out (2 s) under attack ({failures} failures)")
    h.check(len(lat) >= 150, f"{len(lat)} /healthz samples over 14 s")
    h.check(pct(lat, 99) < 200.0, f"/healthz p99 {pct(lat, 99):.1f} ms < 200 ms under attack")
    h.check(max(lat) < 1000.0, f"/healthz max {max(lat):.1f} ms < 1 s under attack")
    h.check(api_codes and all(c == 200 for c in api_codes),
            f"/api/summary answered 200 throughout ({len(api_codes)} probes, bad: "
            f"{[c for c in api_codes if c != 200][:3]})")
    h.check(len(attack.slow_408) >= 200, f"{len(attack.slow_408)} of 256 slowloris connections got 408")
    h.check(attack.slow_408 and 9.5 <= statistics.median(attack.slow_408) <= 11.5,
            "slow connections were cut at http.header_timeout_s (10 s) although they kept sending")
    h.check(len(attack.idle_closed) >= 200 and 4.5 <= statistics.median(attack.idle_closed) <= 6.5,
            f"idle connections closed after http.idle_timeout_s (5 s): {len(attack.idle_closed)}")
    h.check(mon.poll() is None, "the monitor is still running")
    after, f1 = sample_healthz(port, 1.0)
    h.check(f1 == 0 and after, "/healthz answers after the attack")
    metrics = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read().decode()
    h.check('ipt_fleet_http_requests_total{code="408"}' in metrics or 'code="408"' in metrics,
            "the 408s are counted in /metrics")
    h.check(h.stop(mon) == 0, "the monitor stops cleanly (exit 0) after the attack")


def case_flood(a):
    db = os.path.join(a.workdir, "history.sqlite")
    mon, port = h.start_monitor(a, "monitor", db)
    import http.client
    results, errors, finished = [], [], []
    lock = threading.Lock()
    paths = ["/api/summary", "/healthz", "/api/vehicles", "/metrics", "/api/nodes", "/api/missions"]

    def client(i):
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        for k in range(300):
            path = paths[(i + k) % len(paths)]
            try:
                conn.request("GET", path)
                r = conn.getresponse()
                r.read()
                with lock:
                    results.append(r.status)
                if r.getheader("Connection", "").lower() == "close":
                    conn.close()
                    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
            except (OSError, http.client.HTTPException) as e:
                with lock:
                    errors.append(f"{path}: {e!r}")
                conn.close()
                conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        conn.close()
        with lock:
            finished.append(time.monotonic())

    def churn():
        for k in range(2000):
            try:
                s = socket.create_connection(("127.0.0.1", port), timeout=5)
                if k % 5 == 0:
                    s.send(b"GET /api/vehicles HTTP/1.1\r\nHo")  # half a request, then gone
                s.close()
            except OSError as e:
                with lock:
                    errors.append(f"churn connect: {e!r}")

    held = []

    def half_requests():
        for _ in range(400):
            try:
                s = socket.create_connection(("127.0.0.1", port), timeout=5)
                s.send(b"GET /api/summary HTTP/1.1\r\n")
                held.append(s)
            except OSError as e:
                with lock:
                    errors.append(f"half request: {e!r}")

    threads = [threading.Thread(target=client, args=(i,)) for i in range(32)]
    threads += [threading.Thread(target=churn), threading.Thread(target=half_requests)]
    t0 = time.monotonic()
    for t in threads:
        t.start()
    lat, failures = sample_healthz(port, 3.0, period_s=0.02)
    for t in threads:
        t.join(timeout=120)
    dt = max(finished, default=time.monotonic()) - t0
    report("/healthz during the flood", lat, failures)
    print(f"flood: {len(results)} requests answered in {dt:.2f} s by 32 clients ({len(results) / dt:.0f}/s), "
          f"{len(errors)} errors")
    h.check(not errors, f"no client error in the flood ({errors[:3]})")
    h.check(len(results) == 9600 and all(c == 200 for c in results),
            f"all 9600 flood requests answered 200 ({sum(c == 200 for c in results)})")
    h.check(failures == 0, "/healthz answered throughout the flood")
    h.check(mon.poll() is None, "the monitor is still running after the flood")
    for s in held:
        s.close()
    metrics = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read().decode()
    served = sum(float(l.rsplit(" ", 1)[1]) for l in metrics.splitlines()
                 if l.startswith('ipt_fleet_http_requests_total{code="200"}'))
    h.check(served >= 9600, f"/metrics counts the {served:.0f} answered requests")
    h.check(h.stop(mon) == 0, "the monitor stops cleanly after the flood")

    # A connection cap: the 65th connection closes the oldest idle one, so /healthz still answers.
    mon, port = h.start_monitor(a, "capped", os.path.join(a.workdir, "capped.sqlite"),
                                "  max_connections: 64\n  idle_timeout_s: 60\n")
    idle = []
    for _ in range(300):
        idle.append(socket.create_connection(("127.0.0.1", port), timeout=5))
    time.sleep(0.5)
    lat, failures = sample_healthz(port, 2.0)
    report("/healthz with 300 idle connections and http.max_connections 64", lat, failures)
    closed = 0
    for s in idle:
        s.setblocking(False)
        try:
            closed += s.recv(1) == b""
        except BlockingIOError:
            pass
        except OSError:
            closed += 1
        s.close()
    print(f"cap: {closed} of 300 idle connections were closed by the server")
    h.check(failures == 0 and pct(lat, 99) < 200.0, f"/healthz answers within 200 ms at the cap (p99 {pct(lat, 99):.1f} ms)")
    h.check(closed >= 300 - 64, f"the oldest idle connections were evicted ({closed} >= 236)")
    h.check(h.stop(mon) == 0, "the capped monitor stops cleanly")


BAD = [
    # (name, payload, expected status)
    ("header line over 16 kB", b"GET /api/summary HTTP/1.1\r\nX-Big: " + b"a" * 20000 + b"\r\n\r\n", 431),
    ("600 headers (> 16 kB)", b"GET /api/summary HTTP/1.1\r\n" + b"".join(b"X-H%d: %s\r\n" % (i, b"v" * 24) for i in range(600)) + b"\r\n", 431),
    ("head never ending, 40 kB", b"GET /api/summary HTTP/1.1\r\n" + b"X: y\r\n" * 7000, 431),
    ("10 kB URI", b"GET /api/nodes?x=" + b"a" * 10000 + b" HTTP/1.1\r\nHost: x\r\n\r\n", 414),
    ("Content-Length 99999999999", b"POST /api/summary HTTP/1.1\r\nContent-Length: 99999999999\r\n\r\nabc", 413),
    ("1 MB body", b"POST /api/summary HTTP/1.1\r\nContent-Length: 1048576\r\n\r\n" + b"z" * 1048576, 413),
    ("Content-Length not a number", b"POST /api/summary HTTP/1.1\r\nContent-Length: abc\r\n\r\n", 400),
    ("negative Content-Length", b"POST /api/summary HTTP/1.1\r\nContent-Length: -1\r\n\r\n", 400),
    ("two Content-Lengths", b"POST /api/summary HTTP/1.1\r\nContent-Length: 3\r\nContent-Length: 40\r\n\r\nabc", 400),
    ("Content-Length with Transfer-Encoding", b"POST /api/summary HTTP/1.1\r\nContent-Length: 3\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", 400),
    ("broken chunked body", b"POST /api/summary HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\nabc\r\n", 400),
    ("garbage request line", b"GARBAGE\r\n\r\n", 400),
    ("method only", b"GET\r\n\r\n", 400),
    ("HTTP/0.9 line", b"GET /healthz\r\n\r\n", 400),
    ("unknown method", b"BREW /pot HTTP/1.1\r\n\r\n", 400),
    ("bad version", b"GET /healthz HTTP/9.9\r\n\r\n", 400),
    ("bare LF line ends", b"GET /healthz HTTP/1.1\n\n", 400),
    ("binary junk", bytes(range(256)) * 4 + b"\r\n\r\n", 400),
    ("non-UTF-8 path", b"GET /api/vehicles/\xff\xfe\xfd HTTP/1.1\r\nHost: x\r\n\r\n", 400),
    ("non-UTF-8 percent path", b"GET /api/nodes/%ff%fe%c0 HTTP/1.1\r\nHost: x\r\n\r\n", 400),
    ("NUL in path", b"GET /api/nodes/a%00b HTTP/1.1\r\nHost: x\r\n\r\n", 400),
    ("non-UTF-8 query", b"GET /api/missions?vehicle=\xc3\x28 HTTP/1.1\r\nHost: x\r\n\r\n", 400),
    ("bad Range", b"GET /api/summary HTTP/1.1\r\nRange: bytes=z-q\r\n\r\n", 416),
]


def case_bad_requests(a):
    db = os.path.join(a.workdir, "history.sqlite")
    mon, port = h.start_monitor(a, "monitor", db)
    for name, payload, want in BAD:
        status, body = raw_request(port, payload)
        try:
            err = json.loads(body).get("error", "")
        except ValueError:
            err = ""
        h.check(status == want and err, f"{name}: {status} (want {want}) with a JSON error: {err[:70]!r}")
        h.check(mon.poll() is None and healthz_ms(port) is not None, f"  ... and the server still serves")
    # An incomplete request is cut after http.header_timeout_s with 408 (short here: 1 s).
    mon2, port2 = h.start_monitor(a, "short", os.path.join(a.workdir, "short.sqlite"), "  header_timeout_s: 1\n")
    t0 = time.monotonic()
    status, body = raw_request(port2, b"GET /api/summary HTTP/1.1\r\nHost: x\r\n")
    dt = time.monotonic() - t0
    h.check(status == 408 and 0.9 <= dt <= 2.5, f"an unfinished head: 408 after {dt:.2f} s (header_timeout_s 1)")
    status, _ = raw_request(port2, b"POST /api/summary HTTP/1.1\r\nContent-Length: 100\r\n\r\nonly part")
    h.check(status == 408, f"an unfinished body: {status} (want 408)")
    # Pipelined requests on one connection are answered in order.
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(b"GET /healthz HTTP/1.1\r\n\r\nGET /api/nope HTTP/1.1\r\n\r\nGET /healthz HTTP/1.1\r\nConnection: close\r\n\r\n")
        data = b""
        while True:
            c = s.recv(65536)
            if not c:
                break
            data += c
    codes = [int(x) for x in re.findall(rb"HTTP/1\.1 (\d{3}) ", data)]
    h.check(codes == [200, 404, 200], f"three pipelined requests answered in order: {codes}")
    metrics = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read().decode()
    h.check('code="500"' not in metrics, "no 5xx in /metrics after all the bad requests")
    h.check(h.stop(mon) == 0 and h.stop(mon2) == 0, "both monitors stop cleanly (exit 0)")


def main():
    case = sys.argv.pop(1)
    a = h.args(__doc__)
    {"slowloris": case_slowloris, "flood": case_flood, "bad_requests": case_bad_requests}[case](a)
    print("PASS")


if __name__ == "__main__":
    main()
