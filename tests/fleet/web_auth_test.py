#!/usr/bin/env python3
"""Access to the fleet web, against real ipt-fleet processes: with http.token_file every /api/ path
and /metrics answer 401 without the token, with a wrong one (same length too) or another scheme,
and 200 with `Authorization: Bearer <token>`; /healthz and the dashboard's static files stay open;
over TLS (certificate made here with the openssl CLI) the same holds, the certificate verifies
against itself as the CA, plain HTTP to the TLS port gets no answer and 128 stalled handshakes
do not slow /healthz; `ipt-fleet status` sends
the token from the config; headless Chromium shows the fleet through the token in the URL
fragment. Bad settings refuse to start with 78 naming the keys: a certificate without its key or
the other way round, a non-loopback bind without a token (allowed with http.allow_insecure_remote),
a missing or too short token file, a file that is no certificate."""
import os
import re
import secrets
import shutil
import socket
import ssl
import subprocess
import time
import urllib.error
import urllib.request

import fleet_harness as h


def fetch(url, token=None, auth=None, ctx=None, method="GET"):
    """(status, headers, body text) of one request; auth overrides the whole Authorization header."""
    req = urllib.request.Request(url, method=method)
    if token is not None:
        req.add_header("Authorization", f"Bearer {token}")
    if auth is not None:
        req.add_header("Authorization", auth)
    try:
        with urllib.request.urlopen(req, timeout=10, context=ctx) as r:
            return r.status, dict(r.headers), r.read().decode(errors="replace")
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read().decode(errors="replace")


def expect_refusal(a, name, yaml, words):
    """ipt-fleet with this http: section exits 78 and names every word in its message."""
    cfg = os.path.join(a.workdir, name + ".yaml")
    with open(cfg, "w") as f:
        f.write(f"history:\n  path: {os.path.join(a.workdir, name + '.sqlite')}\nhttp:\n  port: 0\n{yaml}")
    r = subprocess.run([os.path.join(a.bin, "ipt-fleet"), "--config", cfg, "--profiles", a.profiles,
                        "--domain", str(a.domain)], capture_output=True, timeout=60)
    out = (r.stdout + r.stderr).decode(errors="replace")
    msg = next((l for l in out.splitlines() if "invalid config" in l), out.strip()[-300:])
    h.check(r.returncode == 78 and all(w in out for w in words), f"{name}: exit {r.returncode} (want 78): {msg.strip()}")


def check_access(base, token, ctx=None):
    for path in ("/api/summary", "/api/vehicles", "/api/nodes", "/api/missions", "/metrics"):
        st, hdr, body = fetch(base + path, ctx=ctx)
        h.check(st == 401 and "Bearer" in hdr.get("WWW-Authenticate", "") and "error" in body,
                f"{path} without a token: {st}")
        st, _, _ = fetch(base + path, token=token[:-1] + ("0" if token[-1] != "0" else "1"), ctx=ctx)
        h.check(st == 401, f"{path} with a wrong token of the same length: {st}")
    for auth in ("Bearer", "Bearer ", f"Basic {token}", f"bearer{token}", f"Bearer {token[:8]}",
                 f"Bearer {token}{token}", f"Bearer {token}x", f"Bearer x{token}", f"{token}"):
        st, _, _ = fetch(base + "/api/summary", auth=auth, ctx=ctx)
        h.check(st == 401, f"Authorization {auth[:20]!r}...: {st}")
    st, _, body = fetch(base + "/api/summary", token=token, ctx=ctx)
    h.check(st == 200 and '"vehicles"' in body, f"/api/summary with the token: {st}")
    st, _, body = fetch(base + "/metrics", token=token, ctx=ctx)
    h.check(st == 200 and "ipt_fleet_http_requests_total" in body, f"/metrics with the token: {st}")
    st, _, body = fetch(base + "/api/summary", auth=f"bearer {token}", ctx=ctx)
    h.check(st == 200, f"the scheme name is case-insensitive (RFC 7235): {st}")
    st, _, body = fetch(base + "/api/summary", auth=f"Bearer   {token}", ctx=ctx)
    h.check(st == 200, f"1*SP before the token (RFC 7235): {st}")
    st, _, _ = fetch(base + "/api/summary", method="POST", ctx=ctx)
    h.check(st == 401, f"POST without a token: {st} (401 before 405)")
    st, _, body = fetch(base + "/healthz", ctx=ctx)
    h.check(st == 200 and "ok" in body, f"/healthz without a token: {st}")
    for path in ("/", "/app.js", "/style.css"):
        st, _, body = fetch(base + path, ctx=ctx)
        h.check(st == 200 and body, f"static {path} without a token: {st} (no data in it)")


def main():
    a = h.args(__doc__)
    openssl = shutil.which("openssl")
    if openssl is None:
        print("SKIP: openssl CLI not installed (Debian package 'openssl', see tests/packages.txt)")
        raise SystemExit(77)
    token = secrets.token_hex(32)
    token_file = os.path.join(a.workdir, "token")
    with open(token_file, "w") as f:
        f.write(token + "\n")
    os.chmod(token_file, 0o600)
    cert, key = os.path.join(a.workdir, "cert.pem"), os.path.join(a.workdir, "key.pem")
    subprocess.run([openssl, "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
                    "-keyout", key, "-out", cert, "-days", "2", "-subj", "/CN=ipt-fleet test",
                    "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"], check=True, capture_output=True,
                   timeout=60)
    other_key = os.path.join(a.workdir, "other-key.pem")
    subprocess.run([openssl, "genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-out",
                    other_key], check=True, capture_output=True, timeout=60)

    # Refusals first (each a short process).
    expect_refusal(a, "cert_without_key", f"  tls_cert_file: {cert}\n", ["http.tls_cert_file", "http.tls_key_file"])
    expect_refusal(a, "key_without_cert", f"  tls_key_file: {key}\n", ["http.tls_cert_file", "http.tls_key_file"])
    expect_refusal(a, "remote_without_token", "  bind_address: 0.0.0.0\n",
                   ["http.bind_address", "0.0.0.0", "http.token_file", "http.allow_insecure_remote"])
    expect_refusal(a, "missing_token_file", f"  token_file: {a.workdir}/no-such-token\n", ["http.token_file", "no-such-token"])
    short = os.path.join(a.workdir, "short-token")
    with open(short, "w") as f:
        f.write("abc\n")
    expect_refusal(a, "short_token", f"  token_file: {short}\n", ["http.token_file", "16"])
    expect_refusal(a, "not_a_certificate", f"  tls_cert_file: {token_file}\n  tls_key_file: {key}\n",
                   ["http.tls_cert_file", token_file])
    expect_refusal(a, "key_of_another_certificate", f"  tls_cert_file: {cert}\n  tls_key_file: {other_key}\n",
                   ["http.tls_key_file", "does not match"])

    # Remote bind with the explicit opt-out starts (and warns).
    mon, port = h.start_monitor(a, "insecure", os.path.join(a.workdir, "insecure.sqlite"),
                                "  bind_address: 0.0.0.0\n  allow_insecure_remote: true\n")
    st, _, _ = fetch(f"http://127.0.0.1:{port}/api/summary")
    log = open(os.path.join(a.workdir, "insecure.log"), errors="replace").read()
    h.check(st == 200 and "clear text" in log, f"0.0.0.0 with allow_insecure_remote: serves ({st}) and warns")
    h.stop(mon)

    # Token over plain HTTP on loopback, with a simulated fleet for the dashboard.
    h.start_sim(a, vehicles=1, nodes=3, travel_min=2, travel_max=3)
    mon, port = h.start_monitor(a, "token", os.path.join(a.workdir, "token.sqlite"), f"  token_file: {token_file}\n")
    base = f"http://127.0.0.1:{port}"
    check_access(base, token)
    h.wait_for(lambda: "vehicle-0" in fetch(base + "/api/vehicles", token=token)[2], 60, "vehicle-0 in the API")
    cfg = os.path.join(a.workdir, "token.yaml")
    r = subprocess.run([os.path.join(a.bin, "ipt-fleet"), "--config", cfg, "status", "--url", base],
                       capture_output=True, timeout=30)
    h.check(r.returncode == 0 and b"vehicle-0" in r.stdout,
            f"ipt-fleet status with the token from the config: exit {r.returncode} {r.stderr.decode()[-200:]}")
    cfg_none = os.path.join(a.workdir, "none.yaml")
    with open(cfg_none, "w") as f:
        f.write("http:\n  port: 0\n")
    r = subprocess.run([os.path.join(a.bin, "ipt-fleet"), "--config", cfg_none, "status", "--url", base],
                       capture_output=True, timeout=30)
    h.check(r.returncode != 0 and b"401" in r.stderr, f"ipt-fleet status without the token: exit {r.returncode}, 401")

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium:
        import browser_test as b
        dom = b.chromium(f"{base}/#token={token}", dump=True, budget_ms=6000)
        h.check('data-vehicle-id="vehicle-0"' in dom and token not in dom,
                "Chromium with #token=<token> shows the fleet table (and the token is not in the page)")
        dom = b.chromium(f"{base}/", dump=True, budget_ms=3000)
        h.check('data-vehicle-id="vehicle-0"' not in dom and "token-form" in dom and "Bearer" in dom,
                "Chromium without the token shows no data, the 401 message and a field for the token")
    else:
        print("note: chromium not installed, dashboard-with-token check not run (it runs in CI)")
    h.stop(mon)

    # TLS with the token.
    mon, port = h.start_monitor(a, "tls", os.path.join(a.workdir, "tls.sqlite"),
                                f"  token_file: {token_file}\n  tls_cert_file: {cert}\n  tls_key_file: {key}\n")
    ctx = ssl.create_default_context(cafile=cert)
    base = f"https://127.0.0.1:{port}"
    check_access(base, token, ctx)
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        with ctx.wrap_socket(s, server_hostname="127.0.0.1") as t:
            h.check(t.version() in ("TLSv1.2", "TLSv1.3"), f"TLS version {t.version()}, cipher {t.cipher()[0]}")
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.settimeout(5)
        s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        try:
            data = s.recv(4096)
        except OSError:
            data = b""
    h.check(not data.startswith(b"HTTP/"), f"plain HTTP to the TLS port gets no HTTP answer ({data[:20]!r})")
    try:
        urllib.request.urlopen(base + "/healthz", timeout=5, context=ssl.create_default_context())
        verified = True
    except (ssl.SSLError, urllib.error.URLError):
        verified = False
    h.check(not verified, "a client without the certificate as CA refuses the server (it is not in the system store)")
    st, _, _ = fetch(base + "/healthz", ctx=ctx)
    h.check(mon.poll() is None and st == 200, "the TLS monitor still serves after the plain-HTTP probe")
    # Stalled handshakes hold no worker either: 128 connections sending nothing or half a ClientHello.
    stalled = []
    for i in range(128):
        s = socket.create_connection(("127.0.0.1", port), timeout=5)
        if i % 2:
            s.send(b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03")  # a ClientHello's first bytes
        stalled.append(s)
    lat, codes = [], []
    for _ in range(30):
        t0 = time.monotonic()
        codes.append(fetch(base + "/healthz", ctx=ctx)[0])
        lat.append((time.monotonic() - t0) * 1000.0)
    for s in stalled:
        s.close()
    lat.sort()
    h.check(all(c == 200 for c in codes) and lat[len(lat) // 2] < 200.0 and lat[-1] < 1000.0,
            f"/healthz over TLS (new handshake each) with 128 stalled handshakes: p50 {lat[len(lat) // 2]:.1f} ms, "
            f"max {lat[-1]:.1f} ms")
    h.check(h.stop(mon) == 0, "the TLS monitor stops cleanly (exit 0)")
    print("PASS")


if __name__ == "__main__":
    main()
