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

With `--saturate` it first fills the workers with a long sweep (200
beads, 800 steps per cycle, `--saturate-workers` running points and as
many queued behind them), waits until that many points are running, and
only then sends the load; the GET of a sweep and of a job are then the
long sweep and one of its running points, as a lab polling its sweep
would. It prints p50, p99 and max of each route and overall, the machine
(cores, load average before and after, the processes that used the CPU
during the load), the server's own latency histogram for the load (from
its /metrics) and, with `--pid`, each thread group's CPU time and time
spent waiting for a core (/proc/PID/task/*/schedstat). The long sweep is
cancelled at the end unless `--keep`.

Loopback only: the URL's host must be 127.0.0.0/8, localhost or ::1.

    target/release/filament serve --data /tmp/load-data &
    python3 scripts/load.py --url http://127.0.0.1:8080
    python3 scripts/load.py --saturate --threads 40 --requests 8000 --pid $(pgrep -n filament)
"""

import argparse
import http.client
import os
import re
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


def long_sweep(points, cycles):
    """The saturating sweep: 200 beads, 800 steps per cycle, `points`
    values of Sp, each `cycles` cycles long: no error estimate (one run a
    point) and a tolerance no cycle-to-cycle change meets, so that a point
    does not stop early at its periodic state (about 35 ms a cycle on one
    core here, so the default 3000 cycles outlast any load)."""
    base = {
        "drive": {"kind": "heave", "amplitude": 0.1},
        "sp": 4.0,
        "beads": 200,
        "steps_per_cycle": 800,
        "cycles": cycles,
        "tolerance": 1e-300,
        "error_estimate": False,
    }
    return {"base": base, "vary": {"sp": [4.0 + 0.01 * i for i in range(points)]}}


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


def read_loadavg():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "unknown"


def cpu_by_process():
    """{pid: (name, command, CPU seconds so far)} of every process readable."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/stat") as f:
                stat = f.read()
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except OSError:
            continue
        fields = stat[stat.rfind(")") + 2:].split()
        name = stat[stat.find("(") + 1:stat.rfind(")")]
        cpu = (int(fields[11]) + int(fields[12])) / tick
        out[int(pid)] = (name, cmd or name, cpu)
    return out


def what_ran(before, after, seconds, top=8):
    """The programs that used most CPU between two `cpu_by_process`, by
    process name (the many backends of a PostgreSQL count as one line),
    each with the start of its busiest process's command line."""
    groups = defaultdict(lambda: [0.0, 0, 0.0, ""])
    for pid, (name, cmd, cpu) in after.items():
        b = before.get(pid)
        d = cpu - (b[2] if b and b[0] == name else 0.0)
        if d <= 0:
            continue
        g = groups[name]
        g[0] += d
        g[1] += 1
        if d > g[2]:
            g[2], g[3] = d, cmd
    used = sorted(groups.items(), key=lambda kv: -kv[1][0])
    lines = []
    for name, (d, n, _, cmd) in used[:top]:
        if d < 0.01 * seconds:
            break
        # The program and its first words only: a command line may carry
        # more than a reader needs (settings, paths, tokens).
        short = " ".join(cmd.split()[:4])
        short = short if len(short) <= 70 else short[:67] + "..."
        lines.append(f"  {d / seconds * 100:5.0f}% of a core  {n:3d} x {name:16s} {short}")
    return lines


def thread_sched(pid):
    """{thread name: [CPU s, run-queue wait s, threads]} of `pid`'s threads."""
    out = defaultdict(lambda: [0.0, 0.0, 0])
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return {}
    for tid in tids:
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                name = f.read().strip()
            with open(f"/proc/{pid}/task/{tid}/schedstat") as f:
                run_ns, wait_ns, _ = (int(x) for x in f.read().split())
        except (OSError, ValueError):
            continue
        # Group numbered threads: filament-sim-0 and -1, tokio-runtime-w.
        group = re.sub(r"[-_]?\d+$", "", name)
        g = out[(tid, group)]
        g[0] += run_ns / 1e9
        g[1] += wait_ns / 1e9
        g[2] = 1
    return dict(out)


def sched_delta(before, after):
    groups = defaultdict(lambda: [0.0, 0.0, 0])
    for key, (run, wait, _) in after.items():
        b = before.get(key, (0.0, 0.0, 0))
        g = groups[key[1]]
        g[0] += run - b[0]
        g[1] += wait - b[1]
        g[2] += 1
    return groups


def server_histogram(client):
    """{(method, route): {le: cumulative count}} of the server's
    request-duration histogram, summed over statuses."""
    status, _, body = client.request("GET", "/metrics")
    if status != 200:
        return {}
    out = defaultdict(lambda: defaultdict(int))
    pat = re.compile(r'^filament_http_request_duration_seconds_bucket\{method="([^"]*)",'
                     r'route="([^"]*)",status="[^"]*",le="([^"]*)"\} (\d+)$')
    for line in body.decode().splitlines():
        m = pat.match(line)
        if m:
            out[(m.group(1), m.group(2))][m.group(3)] += int(m.group(4))
    return out


def histogram_lines(before, after, routes):
    """Per route, the server-side share of answers within each bucket
    during the load, and the bucket its p99 falls in."""
    lines = []
    for method, route in routes:
        a, b = after.get((method, route), {}), before.get((method, route), {})
        les = sorted(a, key=lambda x: float("inf") if x == "+Inf" else float(x))
        n = a.get("+Inf", 0) - b.get("+Inf", 0)
        if n <= 0:
            continue
        p99 = next((le for le in les if a[le] - b.get(le, 0) >= 0.99 * n), "+Inf")
        within = "  ".join(
            f"<={float(le) * 1e3:g}ms {100 * (a[le] - b.get(le, 0)) / n:.1f}%"
            for le in les if le != "+Inf" and 0.0025 <= float(le) <= 0.25)
        lines.append(f"  {method} {route:20s} {n:6d}  p99 in bucket <= {p99} s;  {within}")
    return lines


def wait_running(client, sweep_id, want, timeout):
    """Waits until `want` points of the sweep are running."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status, _, body = client.request("GET", f"/v1/sweeps/{sweep_id}")
        if status == 200:
            view = json.loads(body)
            if view["counts"]["running"] >= want:
                return view
        time.sleep(0.2)
    sys.exit(f"the long sweep {sweep_id} did not reach {want} running points in {timeout:.0f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--threads", type=int, default=50)
    ap.add_argument("--requests", type=int, default=5000, help="total requests, shared by the threads")
    ap.add_argument("--max-seconds", type=float, default=60.0, help="stop early after this long")
    ap.add_argument("--submit-every", type=int, default=10, help="every k-th request of a thread is a POST /v1/jobs")
    ap.add_argument("--token", default=None, help="bearer token, if the server wants one")
    ap.add_argument("--timeout", type=float, default=30.0, help="socket timeout of one request, seconds")
    ap.add_argument("--saturate", action="store_true",
                    help="first fill the workers with a long sweep (200 beads, 800 steps per cycle)")
    ap.add_argument("--saturate-workers", type=int, default=2,
                    help="workers to fill (all processes'); the sweep has twice as many points")
    ap.add_argument("--saturate-cycles", type=int, default=3000,
                    help="cycles of each point of the long sweep (enough to outlast the load)")
    ap.add_argument("--keep", action="store_true", help="leave the long sweep running at the end")
    ap.add_argument("--pid", type=int, default=None,
                    help="the server's pid: print its threads' CPU and run-queue wait during the load")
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

    long_id = None
    if args.saturate:
        status, _, body = setup.request(
            "POST", "/v1/sweeps", long_sweep(2 * args.saturate_workers, args.saturate_cycles))
        if status != 202:
            sys.exit(f"setup POST /v1/sweeps (long): {status} {body[:200]!r}")
        long_id = json.loads(body)["id"]
        waited = time.monotonic()
        view = wait_running(setup, long_id, args.saturate_workers, 120.0)
        running = [r["job_id"] for r in view.get("rows", []) if r.get("status") == "running"]
        if running:
            job_id = running[0]
        sweep_id = long_id
        print(f"saturated: sweep {long_id}, {args.saturate_workers} points running "
              f"after {time.monotonic() - waited:.1f} s; polling it and its point {job_id}")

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
    hist_before = server_histogram(setup)
    sched_before = thread_sched(args.pid) if args.pid else {}
    load_before = read_loadavg()
    cpu_before = cpu_by_process()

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
    cpu_after = cpu_by_process()
    load_after = read_loadavg()
    sched_after = thread_sched(args.pid) if args.pid else {}
    hist_after = server_histogram(setup)

    if long_id is not None:
        status, _, body = setup.request("GET", f"/v1/sweeps/{long_id}")
        still = json.loads(body)["counts"]["running"] if status == 200 else "?"
        print(f"the long sweep still had {still} points running at the end")
        if not args.keep:
            setup.request("POST", f"/v1/sweeps/{long_id}/cancel")

    every = sorted(x for v in latencies.values() for x in v)
    done = sum(statuses.values())
    ms = lambda v, q: percentile(v, q) * 1e3  # noqa: E731
    print(f"{done} requests from {args.threads} threads in {elapsed:.2f} s: {done / elapsed:.0f} requests/s")
    print(f"latency p50 {ms(every, 0.5):.2f} ms, p99 {ms(every, 0.99):.2f} ms, "
          f"max {every[-1] * 1e3 if every else float('nan'):.2f} ms")
    for kind in sorted(latencies):
        v = sorted(latencies[kind])
        print(f"  {kind:22s} {len(v):6d}  p50 {ms(v, 0.5):7.2f} ms  p99 {ms(v, 0.99):7.2f} ms"
              f"  max {v[-1] * 1e3:7.2f} ms")
    print(f"machine: {os.cpu_count()} cores, load average {load_before} before, {load_after} after")
    print("what ran during the load (CPU of each process over the load's wall time):")
    for line in what_ran(cpu_before, cpu_after, elapsed):
        print(line)
    lines = histogram_lines(hist_before, hist_after,
                            [("GET", "/v1/jobs/{id}"), ("GET", "/v1/sweeps/{id}"),
                             ("GET", "/healthz"), ("POST", "/v1/jobs")])
    if lines:
        print("the server's own latency (its /metrics, to the response's headers):")
        for line in lines:
            print(line)
    if sched_after:
        print(f"server pid {args.pid}, its threads during the load (CPU s, waiting for a core s):")
        for group, (run, wait, n) in sorted(sched_delta(sched_before, sched_after).items(),
                                            key=lambda kv: -kv[1][0] - kv[1][1]):
            if run + wait >= 0.001:
                print(f"  {group:24s} x{n:<3d} cpu {run:7.3f} s  waiting {wait:7.3f} s")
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
