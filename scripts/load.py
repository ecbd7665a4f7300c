#!/usr/bin/env python3
"""Load test of a running `filament serve` (Python standard library only).

N client threads (50 by default), each on its own keep-alive connection,
share a fixed number of requests (5000 by default) and stop early at a
duration cap (60 s by default). Each thread cycles through
GET /v1/jobs/{id}, GET /v1/sweeps/{id} and GET /healthz, and every
`--submit-every`-th request submits a small job (POST /v1/jobs). It prints
requests per second, p50 and p99 latency (overall and per kind) and the
count of answers by status, and exits non-zero if any answer is not
200/202 or a documented 429 (`queue_full` with Retry-After), or if a
request failed at the socket level.

Loopback only: the URL's host must be 127.0.0.0/8, localhost or ::1.

    target/release/filament serve --data /tmp/load-data &
    python3 scripts/load.py --url http://127.0.0.1:8080
"""

import argparse
import http.client
import ipaddress
import json
import sys
import threading
import time
import urllib.parse
from collections import Counter, defaultdict

SMALL_JOB = {
    "drive": {"kind": "heave", "amplitude": 0.1},
    "sp": 4.0,
    "beads": 20,
    "steps_per_cycle": 50,
    "cycles": 5,
    "error_estimate": False,
}
SMALL_SWEEP = {"base": SMALL_JOB, "vary": {"sp": [2.0, 3.0, 4.0, 5.0]}}


def loopback(host):
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class Client:
    """One keep-alive HTTP/1.1 connection, reopened after an error."""

    def __init__(self, host, port, token, timeout):
        self.host, self.port, self.timeout = host, port, timeout
        self.headers = {"Content-Type": "application/json"}
        if token:
            self.headers["Authorization"] = "Bearer " + token
        self.conn = None

    def request(self, method, path, body=None):
        if self.conn is None:
            self.conn = http.client.HTTPConnection(self.host, self.port, timeout=self.timeout)
        data = None if body is None else json.dumps(body).encode()
        try:
            self.conn.request(method, path, body=data, headers=self.headers)
            resp = self.conn.getresponse()
            payload = resp.read()
            return resp.status, dict(resp.getheaders()), payload
        except (OSError, http.client.HTTPException):
            self.conn.close()
            self.conn = None
            raise


def percentile(sorted_values, q):
    if not sorted_values:
        return float("nan")
    k = min(len(sorted_values) - 1, max(0, round(q * (len(sorted_values) - 1))))
    return sorted_values[k]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--threads", type=int, default=50)
    ap.add_argument("--requests", type=int, default=5000, help="total requests, shared by the threads")
    ap.add_argument("--max-seconds", type=float, default=60.0, help="stop early after this long")
    ap.add_argument("--submit-every", type=int, default=10, help="every k-th request of a thread is a POST /v1/jobs")
    ap.add_argument("--token", default=None, help="bearer token, if the server wants one")
    ap.add_argument("--timeout", type=float, default=30.0, help="socket timeout of one request, seconds")
    args = ap.parse_args()

    url = urllib.parse.urlsplit(args.url)
    host, port = url.hostname or "", url.port or 80
    if url.scheme != "http" or not loopback(host):
        sys.exit(f"refusing {args.url}: only http:// on a loopback address")

    setup = Client(host, port, args.token, args.timeout)
    status, _, body = setup.request("POST", "/v1/jobs", SMALL_JOB)
    if status != 202:
        sys.exit(f"setup POST /v1/jobs: {status} {body[:200]!r}")
    job_id = json.loads(body)["id"]
    status, _, body = setup.request("POST", "/v1/sweeps", SMALL_SWEEP)
    if status != 202:
        sys.exit(f"setup POST /v1/sweeps: {status} {body[:200]!r}")
    sweep_id = json.loads(body)["id"]

    kinds = [
        ("GET /v1/jobs/{id}", "GET", f"/v1/jobs/{job_id}", None),
        ("GET /v1/sweeps/{id}", "GET", f"/v1/sweeps/{sweep_id}", None),
        ("GET /healthz", "GET", "/healthz", None),
    ]
    submit = ("POST /v1/jobs", "POST", "/v1/jobs", SMALL_JOB)

    lock = threading.Lock()
    latencies = defaultdict(list)
    statuses = Counter()
    bad = Counter()  # (kind, status or error) that is not allowed
    deadline = time.monotonic() + args.max_seconds
    per_thread = [args.requests // args.threads + (1 if t < args.requests % args.threads else 0)
                  for t in range(args.threads)]
    start_gate = threading.Barrier(args.threads + 1)

    def worker(t):
        client = Client(host, port, args.token, args.timeout)
        mine = defaultdict(list)
        seen, wrong = Counter(), Counter()
        start_gate.wait()
        for i in range(per_thread[t]):
            if time.monotonic() > deadline:
                break
            kind, method, path, body = (
                submit if (i + t) % args.submit_every == 0 else kinds[(i + t) % len(kinds)]
            )
            t0 = time.perf_counter()
            try:
                status, headers, _ = client.request(method, path, body)
            except (OSError, http.client.HTTPException) as e:
                seen["error"] += 1
                wrong[(kind, type(e).__name__)] += 1
                continue
            mine[kind].append(time.perf_counter() - t0)
            seen[status] += 1
            ok = status in (200, 202) or (
                status == 429 and method == "POST"
                and any(k.lower() == "retry-after" for k in headers)
            )
            if not ok:
                wrong[(kind, status)] += 1
        with lock:
            for k, v in mine.items():
                latencies[k].extend(v)
            statuses.update(seen)
            bad.update(wrong)

    threads = [threading.Thread(target=worker, args=(t,)) for t in range(args.threads)]
    for th in threads:
        th.start()
    start_gate.wait()
    began = time.perf_counter()
    for th in threads:
        th.join()
    elapsed = time.perf_counter() - began

    every = sorted(x for v in latencies.values() for x in v)
    done = sum(statuses.values())
    print(f"{done} requests from {args.threads} threads in {elapsed:.2f} s: {done / elapsed:.0f} requests/s")
    print(f"latency p50 {percentile(every, 0.5) * 1e3:.2f} ms, p99 {percentile(every, 0.99) * 1e3:.2f} ms")
    for kind in sorted(latencies):
        v = sorted(latencies[kind])
        print(f"  {kind:22s} {len(v):6d}  p50 {percentile(v, 0.5) * 1e3:7.2f} ms  p99 {percentile(v, 0.99) * 1e3:7.2f} ms")
    print("answers by status: " + ", ".join(f"{k}: {n}" for k, n in sorted(statuses.items(), key=str)))
    if done < args.requests:
        print(f"stopped at the {args.max_seconds:.0f} s cap after {done} of {args.requests} requests")
    if bad:
        print("not allowed: " + ", ".join(f"{k} {s}: {n}" for (k, s), n in sorted(bad.items(), key=str)))
        return 1
    print("errors: none (only 200, 202 and documented 429s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
