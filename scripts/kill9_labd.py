#!/usr/bin/env python3
"""kill -9 during runs, again and again, on one database (issue 18's reliability bar).

Each round: start labd on the database, check what the previous rounds left
(PRAGMA integrity_check is "ok"; every completed run has exactly the samples it
had when first seen completed, bit for bit; every interrupted run says so and
serves exactly the samples it says it has), then start a few realtime runs and
a short fast one, wait a random time and kill -9. Prints one line per round and
a summary; exit 0 when every round held.

    scripts/kill9_labd.py --labd build/bin/labd [--rounds 100] [--seed 9]
"""
import argparse
import hashlib
import json
import os
import random
import re
import shutil
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time


def http(port, method, target, body=None, timeout=30):
    data = f"{method} {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n".encode()
    if body is not None:
        b = json.dumps(body).encode()
        data += b"Content-Type: application/json\r\nContent-Length: " + str(len(b)).encode() + b"\r\n\r\n" + b
    else:
        data += b"\r\n"
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    s.sendall(data)
    out = b""
    while True:
        c = s.recv(1 << 20)
        if not c:
            break
        out += c
    s.close()
    head, _, rest = out.partition(b"\r\n\r\n")
    status = int(head.split(b" ")[1])
    if b"Transfer-Encoding: chunked" in head:  # de-chunk
        body, rest2 = b"", rest
        while rest2:
            size, _, rest2 = rest2.partition(b"\r\n")
            n = int(size, 16)
            if n == 0:
                break
            body += rest2[:n]
            rest2 = rest2[n + 2:]
        rest = body
    return status, rest


def start(labd, db):
    proc = subprocess.Popen([labd, "--port", "0", "--db", db], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    for line in proc.stdout:
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if m:
            return proc, int(m.group(1))
    raise RuntimeError("labd did not start")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--labd", default="build/bin/labd")
    ap.add_argument("--rounds", type=int, default=100)
    ap.add_argument("--seed", type=int, default=9)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    tmp = tempfile.mkdtemp(prefix="rl-kill9-")
    db = os.path.join(tmp, "kill9.db")
    completed = {}  # run id -> sha256 of its CSV
    integrity_ok = rounds_ok = 0
    interrupted_checked = interrupted_with_samples = 0
    flushed_fraction = []
    started_at = {}  # run id -> (wall time started, duration)
    problems = []
    for rnd in range(1, args.rounds + 1):
        with sqlite3.connect(db) as c:
            integ = c.execute("PRAGMA integrity_check").fetchone()[0] if os.path.exists(db) else "ok"
        proc, port = start(args.labd, db)
        ok = True
        if integ == "ok":
            integrity_ok += 1
        else:
            ok = False
            problems.append(f"round {rnd}: integrity_check {integ}")
        st, body = http(port, "GET", "/api/runs?limit=500")
        runs = json.loads(body)["runs"]
        for r in runs:
            rid = r["id"]
            if r["status"] == "completed":
                st, csv = http(port, "GET", f"/api/runs/{rid}/export.csv")
                h = hashlib.sha256(csv).hexdigest()
                if rid in completed and completed[rid] != h:
                    ok = False
                    problems.append(f"round {rnd}: completed run {rid} changed")
                completed.setdefault(rid, h)
            elif r["status"] == "interrupted" and rid in started_at:
                interrupted_checked += 1
                st, s = http(port, "GET", f"/api/runs/{rid}/series?channels=t&max_points=100000000")
                total = json.loads(s)["total"] if st == 200 else -1
                if total != r["samples"]:
                    ok = False
                    problems.append(f"round {rnd}: interrupted run {rid} says {r['samples']} samples, serves {total}")
                if r["samples"] > 0:
                    interrupted_with_samples += 1
                t0, lived = started_at.pop(rid)
                if lived > 1.5:
                    expect = (lived - 0) * 2000
                    flushed_fraction.append(min(1.0, r["samples"] / expect))
            elif r["status"] == "running":
                ok = False
                problems.append(f"round {rnd}: run {rid} still 'running' after a restart")
        # New work: realtime runs (2 kHz), one fast run that usually completes.
        launched = []
        for _ in range(rng.randrange(1, 4)):
            st, b = http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "duration": rng.choice([2, 5, 20, 60])})
            if st == 201:
                launched.append(json.loads(b)["id"])
        http(port, "POST", "/api/runs", {"scenario": "ch2-regulation", "mode": "fast", "duration": 1})
        t0 = time.time()
        wait = rng.uniform(0.3, 4.0)
        time.sleep(wait)
        for rid in launched:
            started_at[rid] = (t0, time.time() - t0)
        proc.kill()
        proc.wait()
        rounds_ok += ok
        print(f"round {rnd:3d}: integrity {integ}, {len(runs)} runs checked, killed after {wait:.1f} s"
              f"{'' if ok else '  <-- ' + problems[-1]}", flush=True)
    # The last round's state.
    with sqlite3.connect(db) as c:
        integ = c.execute("PRAGMA integrity_check").fetchone()[0]
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"\nkill9: {args.rounds} rounds, integrity ok {integrity_ok}/{args.rounds} (final: {integ}), "
          f"rounds without a problem {rounds_ok}/{args.rounds}")
    print(f"kill9: completed runs tracked {len(completed)}, all unchanged: {not any('changed' in p for p in problems)}")
    if flushed_fraction:
        flushed_fraction.sort()
        print(f"kill9: interrupted runs checked {interrupted_checked}, with samples {interrupted_with_samples}; "
              f"samples kept / samples recorded before the kill: median {flushed_fraction[len(flushed_fraction) // 2]:.2f}, "
              f"min {flushed_fraction[0]:.2f} (runs that lived > 1.5 s)")
    for p in problems[:20]:
        print("kill9: problem:", p)
    return 0 if rounds_ok == args.rounds and integ == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
