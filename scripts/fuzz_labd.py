#!/usr/bin/env python3
"""Hostile-request fuzzing of labd (issue 18's reliability bar), loopback only.

Starts labd on a free port with a fresh database, starts a few live runs, then
sends --requests malformed or hostile requests and WebSocket upgrades from
several threads (random bytes; malformed HTTP; invalid UTF-8 in targets,
headers, Origin, Host and bodies; bad and duplicate-key JSON; cross-site
requests; DNS-rebinding Hosts; oversized headers and bodies; upgrades to
unknown runs, from foreign origins; truncated requests) until done or
--seconds have passed. Every so often it checks that labd is alive and samples
its RSS. Prints a summary; exit 0 when labd never died, never answered 5xx
(other than 503 busy) and its RSS stayed under --max-rss MiB.

    scripts/fuzz_labd.py --labd build/bin/labd [--requests 100000] [--seconds 900] [--seed 18]

Not part of CTest's default run (it takes minutes); tests/server runs a short
smoke version (--requests 3000).
"""
import argparse
import json
import os
import random
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time

WS = ("Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n")
BAD_UTF8 = [b"\xff", b"\xfe\xff", b"\xc3\x28", b"\xa0\xa1", b"\xe2\x28\xa1", b"\xf0\x28\x8c\xbc", b"\xed\xa0\x80", b"\xc0\xaf"]
SCENARIO = "ch2-regulation"


def rss_mib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return -1
    return -1


def exchange(port, data, timeout=5.0, read=True):
    """Sends bytes, returns the answer's first bytes ('' when closed without an answer)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        s.sendall(data)
        try:
            s.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        if not read:
            return b""
        out = b""
        while len(out) < 65536:
            chunk = s.recv(65536)
            if not chunk:
                break
            out += chunk
        return out
    finally:
        s.close()


def http_json(port, method, target, body=None):
    data = f"{method} {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n".encode()
    if body is not None:
        b = json.dumps(body).encode()
        data += b"Content-Type: application/json\r\nContent-Length: " + str(len(b)).encode() + b"\r\n\r\n" + b
    else:
        data += b"\r\n"
    out = exchange(port, data, timeout=30)
    head, _, rest = out.partition(b"\r\n\r\n")
    status = int(head.split(b" ")[1]) if head.startswith(b"HTTP/1.1 ") else 0
    if b"Transfer-Encoding: chunked" in head:
        return status, None
    try:
        return status, json.loads(rest or b"null")
    except ValueError:
        return status, None


class Generator:
    def __init__(self, rng, port, run_ids):
        self.r = rng
        self.port = port
        self.ids = run_ids

    def bad(self):
        return self.r.choice(BAD_UTF8)

    def rbytes(self, n):
        return bytes(self.r.getrandbits(8) for _ in range(n))

    def host(self):
        c = self.r.randrange(8)
        if c == 0:
            return b"Host: evil.example:" + str(self.port).encode() + b"\r\n"
        if c == 1:
            return b"Host: " + self.bad() + b"\r\n"
        if c == 2:
            return b""
        if c == 3:
            return b"Host: [::1\r\n"
        return b"Host: 127.0.0.1:" + str(self.port).encode() + b"\r\n"

    def origin(self):
        return self.r.choice([b"", b"Origin: http://evil.example\r\n", b"Origin: http://evil" + self.bad() + b".example\r\n",
                              b"Origin: null\r\n", b"Origin: http://127.0.0.1:" + str(self.port).encode() + b"\r\n",
                              b"Sec-Fetch-Site: cross-site\r\n"])

    def target(self):
        i = str(self.r.choice(self.ids)).encode() if self.ids else b"1"
        t = self.r.choice([b"/api/runs", b"/api/runs/" + i, b"/api/runs/" + i + b"/series?channels=t,q1&max_points=50",
                           b"/api/runs/" + i + b"/export.csv", b"/api/runs/" + i + b"/report.html", b"/api/health",
                           b"/api/scenarios", b"/api/compare?ids=" + i, b"/api/runs/" + self.bad(), b"/ws/runs/" + self.bad(),
                           b"/api/runs?status=" + self.bad(), b"/%ff%fe", b"/%zz", b"/../../etc/passwd", b"/index.html",
                           b"/api/runs/" + i + b"/params", b"/api/runs/" + i + b"/stop", b"/" + self.rbytes(8).replace(b" ", b"_").replace(b"\r", b"").replace(b"\n", b"")])
        return t

    def body(self):
        c = self.r.randrange(10)
        if c == 0:
            return b'{"scenario":"' + self.bad() + b'"}'
        if c == 1:
            return b'{"scenario":"x","scenario":"ch2-regulation","mode":"fast","duration":0.05}'
        if c == 2:
            return self.rbytes(self.r.randrange(1, 200))
        if c == 3:
            return b'{"scenario":"ch2-regulation","mode":"fast","duration":0.05,"speed":1e-300}'
        if c == 4:
            return b'{"k":' + str(self.r.choice([-1, 1e999, "x", [1, 2, 3]])).encode() + b"}"
        if c == 5:
            return b"[" * self.r.randrange(1, 5000)
        if c == 6:
            return b'{"scenario":"ch2-regulation","duration":' + str(self.r.choice([1e9, -1, 0, "nan"])).encode() + b"}"
        if c == 7:
            return b'{"params":{"' + self.bad() + b'":1}}'
        return b'{"scenario":"ch2-regulation","mode":"fast","duration":0.05}'

    def request(self):
        c = self.r.randrange(16)
        if c == 0:
            return self.rbytes(self.r.randrange(1, 400))
        if c == 1:  # WebSocket upgrades: bad targets, origins, hosts
            i = str(self.r.choice(self.ids)).encode() if self.ids else b"1"
            t = self.r.choice([b"/ws/runs/" + i, b"/ws/runs/" + self.bad(), b"/ws/runs/99999", b"/ws/x", b"/ws/runs/" + i + b"?" + self.bad()])
            return b"GET " + t + b" HTTP/1.1\r\n" + self.host() + self.origin() + WS.encode() + b"\r\n"
        if c == 2:  # oversized header
            return b"GET /api/health HTTP/1.1\r\n" + self.host() + b"X-Big: " + b"h" * self.r.randrange(8000, 20000) + b"\r\n\r\n"
        if c == 3:  # oversized body
            n = self.r.randrange(65 * 1024, 300 * 1024)
            return b"POST /api/runs HTTP/1.1\r\n" + self.host() + b"Content-Type: application/json\r\nContent-Length: " + str(n).encode() + b"\r\n\r\n" + b"{" * min(n, 2000)
        if c == 4:  # malformed HTTP syntax
            return self.r.choice([b"GET /api/health HTTP/1.x\r\n\r\n", b"GET\r\n\r\n", b"GET /api/health HTTP/1.1\r\nBad Header\r\n\r\n",
                                  b"POST /api/runs HTTP/1.1\r\nContent-Length: abc\r\n\r\n", b"\x00\x01\x02\r\n\r\n",
                                  b"POST /api/runs HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\nab\r\n0\r\n\r\n",
                                  b"GET /api/health HTTP/1.1\r\nX: a\x01b\r\n\r\n", b"G\xffT / HTTP/1.1\r\n\r\n"])
        if c == 5:  # truncated request
            full = b"POST /api/runs HTTP/1.1\r\n" + self.host() + b"Content-Type: application/json\r\nContent-Length: 100\r\n\r\n" + self.body()
            return full[: self.r.randrange(1, len(full))]
        # A request with a random method, target, headers and body.
        method = self.r.choice([b"GET", b"POST", b"PATCH", b"DELETE", b"PUT", b"OPTIONS", b"HEAD", b"TRACE", b"FOO", b"P\xffST"])
        body = self.body() if method not in (b"GET", b"HEAD") or self.r.random() < 0.1 else b""
        ctype = self.r.choice([b"Content-Type: application/json\r\n", b"Content-Type: text/plain\r\n", b"",
                               b"Content-Type: application/x-www-form-urlencoded\r\n", b"Content-Type: " + self.bad() + b"\r\n"])
        extra = self.r.choice([b"", b"X-Name: " + self.bad() + b"\r\n", b"Cookie: a=" + self.bad() + b"\r\n"])
        return (method + b" " + self.target() + b" HTTP/1.1\r\n" + self.host() + self.origin() + ctype + extra +
                b"Connection: close\r\nContent-Length: " + str(len(body)).encode() + b"\r\n\r\n" + body)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--labd", default="build/bin/labd")
    ap.add_argument("--requests", type=int, default=100000)
    ap.add_argument("--seconds", type=float, default=900)
    ap.add_argument("--threads", type=int, default=6)
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--max-rss", type=float, default=300, help="MiB labd's RSS must stay under")
    args = ap.parse_args()

    tmp = tempfile.mkdtemp(prefix="rl-fuzz-")
    proc = subprocess.Popen([args.labd, "--port", "0", "--db", os.path.join(tmp, "fuzz.db")],
                            stdout=subprocess.PIPE, stderr=open(os.path.join(tmp, "labd.err"), "w"), text=True)
    port = 0
    for line in proc.stdout:
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if m:
            port = int(m.group(1))
            break
    if not port:
        print("fuzz: labd did not start", file=sys.stderr)
        return 2
    threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()

    ids = []
    st, j = http_json(port, "POST", "/api/runs", {"scenario": SCENARIO, "mode": "fast", "duration": 2})
    if st == 201:
        ids.append(j["id"])
    for _ in range(2):
        st, j = http_json(port, "POST", "/api/runs", {"scenario": SCENARIO, "duration": 600})
        if st == 201:
            ids.append(j["id"])
    time.sleep(1)

    counts = {"answered": 0, "closed": 0, "2xx": 0, "4xx": 0, "503": 0, "5xx": 0, "errors": 0}
    bad5xx = []
    lock = threading.Lock()
    sent = [0]
    rss = [rss_mib(proc.pid), rss_mib(proc.pid)]
    deadline = time.time() + args.seconds
    died = [None]

    def worker(k):
        gen = Generator(random.Random(args.seed * 1000 + k), port, ids)
        while True:
            with lock:
                if sent[0] >= args.requests or time.time() > deadline or died[0] is not None:
                    return
                sent[0] += 1
            data = gen.request()
            try:
                out = exchange(port, data, timeout=10)
            except OSError:
                with lock:
                    counts["errors"] += 1
                continue
            with lock:
                if not out:
                    counts["closed"] += 1
                    continue
                counts["answered"] += 1
                m = re.match(rb"HTTP/1\.1 (\d{3})", out)
                code = int(m.group(1)) if m else 0
                if 200 <= code < 400:
                    counts["2xx"] += 1
                elif 400 <= code < 500:
                    counts["4xx"] += 1
                elif code == 503:
                    counts["503"] += 1
                elif code >= 500:
                    counts["5xx"] += 1
                    if len(bad5xx) < 5:
                        bad5xx.append((data[:200], out[:300]))

    def watcher():
        while True:
            if proc.poll() is not None:
                died[0] = proc.returncode
                return
            v = rss_mib(proc.pid)
            rss[0] = min(rss[0], v)
            rss[1] = max(rss[1], v)
            with lock:
                if sent[0] >= args.requests or time.time() > deadline:
                    return
            time.sleep(0.2)

    t0 = time.time()
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(args.threads)]
    w = threading.Thread(target=watcher)
    for t in threads + [w]:
        t.start()
    for t in threads + [w]:
        t.join()
    wall = time.time() - t0
    alive = proc.poll() is None
    health = http_json(port, "GET", "/api/health")[0] if alive else 0
    for i in ids[1:]:
        if alive:
            http_json(port, "POST", f"/api/runs/{i}/stop")
    if alive:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
    err = open(os.path.join(tmp, "labd.err")).read()
    shutil.rmtree(tmp, ignore_errors=True)

    print(f"fuzz: {sent[0]} requests in {wall:.1f} s ({sent[0] / wall:.0f}/s), seed {args.seed}, {args.threads} threads")
    print(f"fuzz: answered {counts['answered']} (2xx/3xx {counts['2xx']}, 4xx {counts['4xx']}, 503 {counts['503']}, "
          f"other 5xx {counts['5xx']}), closed without answer {counts['closed']}, client errors {counts['errors']}")
    print(f"fuzz: labd {'alive' if alive else 'DIED with ' + str(died[0] if died[0] is not None else proc.returncode)}, "
          f"health {health}, RSS {rss[0]:.0f}–{rss[1]:.0f} MiB (bound {args.max_rss:.0f})")
    internal = err.count("internal error")
    print(f"fuzz: labd logged {internal} internal errors")
    for d, o in bad5xx:
        print("fuzz: 5xx for", d, "->", o)
    ok = alive and health == 200 and counts["5xx"] == 0 and rss[1] < args.max_rss and sent[0] >= args.requests
    print("fuzz: PASS" if ok else "fuzz: FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
