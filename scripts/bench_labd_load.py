#!/usr/bin/env python3
"""The heavy requests of issue 18, measured against a real labd (loopback).

1. Liveness under load (item 5): a 2 kHz realtime run streamed to 5 WebSocket
   clients while 6 CSV exports of a large stored run download at once, and
   GET /api/health is probed every 20 ms: the clients' longest silence (gap
   between two frames) and the health latencies (p50, p99, max).
2. Memory (item 4), labd's peak RSS over the sequence the probe reported:
   two POSTs of 1760 s; 40 concurrent POSTs; 40 idle WebSocket clients of an
   18 MB stored run; six concurrent exports of the large run.

    scripts/bench_labd_load.py --labd build/bin/labd [--big-duration 300]

Targets (docs/benchmarks.md): longest silence <= 100 ms, health p99 <= 50 ms,
peak RSS < 300 MB. Run it on a quiet machine; it prints the figures.
"""
import argparse
import base64
import json
import multiprocessing as mp
import os
import re
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time


def rss_mib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return -1


def http(port, method, target, body=None, timeout=120):
    data = f"{method} {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n".encode()
    if body is not None:
        b = json.dumps(body).encode()
        data += b"Content-Type: application/json\r\nContent-Length: " + str(len(b)).encode() + b"\r\n\r\n" + b
    else:
        data += b"\r\n"
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    s.sendall(data)
    out = bytearray()
    while True:
        c = s.recv(1 << 20)
        if not c:
            break
        out += c
    s.close()
    head, _, rest = bytes(out).partition(b"\r\n\r\n")
    status = int(head.split(b" ")[1])
    try:
        return status, json.loads(rest) if rest and b"chunked" not in head else None
    except ValueError:
        return status, None


def ws_connect(port, path, rcvbuf=0):
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.connect(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: {key}\r\n\r\n").encode())
    buf = b""
    while b"\r\n\r\n" not in buf:
        buf += s.recv(4096)
    head, _, rest = buf.partition(b"\r\n\r\n")
    assert b" 101 " in head.split(b"\r\n")[0], head
    return s, rest


def ws_frames(s, rest):
    """Yields (time received, payload) of each server frame until the close."""
    buf = bytearray(rest)
    while True:
        while len(buf) < 2:
            c = s.recv(1 << 16)
            if not c:
                return
            buf += c
        n = buf[1] & 0x7F
        hl = 2
        if n == 126:
            hl = 4
        elif n == 127:
            hl = 10
        while len(buf) < hl:
            buf += s.recv(1 << 16)
        if n == 126:
            n = struct.unpack(">H", buf[2:4])[0]
        elif n == 127:
            n = struct.unpack(">Q", buf[2:10])[0]
        while len(buf) < hl + n:
            c = s.recv(1 << 20)
            if not c:
                return
            buf += c
        op = buf[0] & 0x0F
        payload = bytes(buf[hl:hl + n])
        del buf[:hl + n]
        if op == 8:
            return
        if op == 1:
            yield time.monotonic(), payload


def live_clients(port, run_id, clients, out):
    """5 clients of a live run: the longest gap between frames, per client (in a process of its own)."""
    gaps = mp.Manager().list() if False else []
    threads = []
    results = [0.0] * clients
    rows = [0] * clients

    def one(i):
        s, rest = ws_connect(port, f"/ws/runs/{run_id}")
        last = None
        for t, payload in ws_frames(s, rest):
            if payload.startswith(b'{"type":"samples"'):
                if last is not None:
                    results[i] = max(results[i], t - last)
                last = t
                m = re.search(rb'"count":(\d+)', payload)
                rows[i] += int(m.group(1)) if m else 0
            elif b'"type":"status"' in payload[:30]:
                break
        s.close()

    for i in range(clients):
        threads.append(threading.Thread(target=one, args=(i,)))
        threads[-1].start()
    for t in threads:
        t.join()
    out.put((results, rows))


def health_probe(port, seconds, out):
    lat = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        t0 = time.monotonic()
        http(port, "GET", "/api/health", timeout=30)
        lat.append(time.monotonic() - t0)
        time.sleep(0.02)
    out.put(lat)


def export(port, run_id):
    subprocess.run(["curl", "-s", "-o", "/dev/null", f"http://127.0.0.1:{port}/api/runs/{run_id}/export.csv"], check=False)


def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, int(p / 100 * len(v)))]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--labd", default="build/bin/labd")
    ap.add_argument("--big-duration", type=float, default=300, help="s of the large stored run (300: 87 MiB raw)")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="rl-bench-load-")
    proc = subprocess.Popen([args.labd, "--port", "0", "--db", os.path.join(tmp, "b.db")], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    port = 0
    for line in proc.stdout:
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if m:
            port = int(m.group(1))
            break
    threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()
    peak = [rss_mib(proc.pid)]
    stop = [False]

    def watch():
        while not stop[0]:
            peak[0] = max(peak[0], rss_mib(proc.pid))
            time.sleep(0.05)

    threading.Thread(target=watch, daemon=True).start()

    def wait_stored(i):
        while True:
            st, j = http(port, "GET", f"/api/runs/{i}")
            if j and j.get("stored"):
                return j
            time.sleep(0.1)

    print(f"labd {args.labd} on port {port}; baseline RSS {peak[0]:.0f} MiB")
    st, j = http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "mode": "fast", "duration": args.big_duration})
    big = j["id"]
    wait_stored(big)
    st, j = http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "mode": "fast", "duration": 60})
    mid = j["id"]
    wait_stored(mid)
    time.sleep(0.5)
    print(f"stored runs: {big} ({args.big_duration:.0f} s, {int(args.big_duration * 2000 + 1)} rows x 19, "
          f"{(args.big_duration * 2000 + 1) * 19 * 8 / 2**20:.0f} MiB raw), {mid} (60 s, 17 MiB raw); RSS {rss_mib(proc.pid):.0f} MiB")

    # 1. Liveness: 5 live clients + health probes while 6 exports run.
    st, j = http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "duration": 8})
    live = j["id"]
    q1, q2 = mp.Queue(), mp.Queue()
    pl = mp.Process(target=live_clients, args=(port, live, 5, q1))
    pl.start()
    time.sleep(0.5)
    ph = mp.Process(target=health_probe, args=(port, 6.0, q2))
    ph.start()
    exports = [threading.Thread(target=export, args=(port, big)) for _ in range(6)]
    t0 = time.monotonic()
    for t in exports:
        t.start()
    lat = q2.get()
    gaps, rows = q1.get()
    for t in exports:
        t.join()
    ph.join()
    pl.join()
    wall = time.monotonic() - t0
    print(f"\n[item 5] 6 exports of run {big} at once ({wall:.1f} s for all), 5 live clients of a 2 kHz run:")
    print(f"  live clients' longest silence: {max(gaps) * 1000:.0f} ms (per client: {', '.join(f'{g * 1000:.0f}' for g in gaps)}); "
          f"rows received per client: {rows}")
    print(f"  health: {len(lat)} probes, p50 {pct(lat, 50) * 1000:.1f} ms, p99 {pct(lat, 99) * 1000:.1f} ms, max {max(lat) * 1000:.1f} ms")

    # 2. Memory over the reported sequence.
    peak[0] = rss_mib(proc.pid)
    print(f"\n[item 4] RSS before the sequence: {peak[0]:.0f} MiB")
    ids = []
    results = []

    def post():
        st, j = http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "duration": 20})
        results.append(st)
        if st == 201:
            ids.append(j["id"])

    ts = [threading.Thread(target=post) for _ in range(40)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    st, h = http(port, "GET", "/api/health")
    print(f"  40 concurrent POSTs: {results.count(201)} started, {results.count(409)} refused (409), "
          f"{results.count(503)} over budget (503); active {h['runs_active']}; RSS {rss_mib(proc.pid):.0f} MiB")
    for i in ids:
        http(port, "POST", f"/api/runs/{i}/stop")
    time.sleep(1.5)  # stored and out of memory: their share of the budget is back
    for _ in range(2):
        st, j = http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "duration": 1760})
        print(f"  POST duration 1760 s -> {st}")
        if st == 201:
            ids.append(j["id"])
    time.sleep(1.0)
    print(f"  after two 1760 s runs: RSS {rss_mib(proc.pid):.0f} MiB")
    socks = []
    for _ in range(40):
        s, _ = ws_connect(port, f"/ws/runs/{mid}", rcvbuf=8192)
        socks.append(s)
    time.sleep(2.0)
    print(f"  40 idle WebSocket clients of run {mid}: RSS {rss_mib(proc.pid):.0f} MiB")
    for s in socks:
        s.close()
    exports = [threading.Thread(target=export, args=(port, big)) for _ in range(6)]
    for t in exports:
        t.start()
    for t in exports:
        t.join()
    print(f"  6 exports of run {big}: done; RSS {rss_mib(proc.pid):.0f} MiB")
    print(f"  peak RSS over the sequence: {peak[0]:.0f} MiB (target < 300 MB = 286 MiB)")
    for i in ids:
        http(port, "POST", f"/api/runs/{i}/stop")
    stop[0] = True
    proc.terminate()
    proc.wait(60)
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
