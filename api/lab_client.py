#!/usr/bin/env python3
"""Minimal lab client for the filament service: submit a sweep, wait, save CSV.

Usage:
    python3 api/lab_client.py SWEEP.json [--url http://127.0.0.1:8080]
        [--out results.csv] [--poll 0.5] [--token TOKEN]
    python3 api/lab_client.py --selftest

POSTs the sweep spec to /v1/sweeps, polls GET /v1/sweeps/{id} (progress on
stderr), then downloads GET /v1/sweeps/{id}?format=csv to --out (default
sweep-{id}.csv) and prints the path. Any 4xx/5xx answer ends the program with
the server's error message and exit status 1; a 429 (queue full) is retried
after Retry-After seconds. A sweep that ended failed or cancelled still has
its CSV saved, and the exit status is 2. Sends `Authorization: Bearer TOKEN`
when --token or the environment variable FILAMENT_TOKEN is set. When nothing
answers at the URL it says so, naming the URL, and asks whether
`filament serve` is running there (exit status 1).

As a module (standard library only):
    from lab_client import submit_sweep, wait, csv, parse_csv
    sid = submit_sweep("http://127.0.0.1:8080", spec_dict)
    sweep = wait("http://127.0.0.1:8080", sid)   # quiet unless stderr is a terminal
    rows = parse_csv(csv("http://127.0.0.1:8080", sid))
    rows[0]["velocity"]                           # a float; None for an empty cell

wait() prints its progress on stderr when asked (show=True), or, by default
(show=None), only when stderr is a terminal; the command line asks.
parse_csv() gives each row as a dict with typed values: int for index and
cycles_run, float for the numeric columns (sp ... efficiency and the
_error columns, radius), bool for converged, str for the rest (job_id, status,
error_code, error_message, reported, model), and None for an empty cell.
"""

from __future__ import annotations

import argparse
import csv as csvlib
import io
import json
import os
import sys
import time
import urllib.error
import urllib.request
from typing import Any, Callable, Dict, List, Optional, Union

DEFAULT_URL = "http://127.0.0.1:8080"
FINAL = ("succeeded", "failed", "cancelled")
CSV_HEADER = ("index,job_id,status,sp,amplitude,max_angle_deg,drag_ratio,"
              "velocity,velocity_x,velocity_y,axis_angle,power,efficiency,cycles_run,converged,"
              "error_code,error_message,velocity_error,power_error,efficiency_error,reported,"
              "model,radius")
# The type of each numeric or boolean column of the CSV; the others are text.
INT_COLUMNS = ("index", "cycles_run")
FLOAT_COLUMNS = ("sp", "amplitude", "max_angle_deg", "drag_ratio", "velocity", "velocity_x",
                 "velocity_y", "axis_angle", "power", "efficiency", "velocity_error",
                 "power_error", "efficiency_error", "radius")
BOOL_COLUMNS = ("converged",)


class Unreachable(Exception):
    """No HTTP answer at all: refused, unknown host, timeout."""

    def __init__(self, url: str, reason: Any) -> None:
        self.url, self.reason = url, reason
        super().__init__(self.describe())

    def describe(self) -> str:
        return (f"cannot reach the filament service at {self.url}: {self.reason}. "
                f"Is `filament serve` running there? Start it with `filament serve` "
                f"(it listens on {DEFAULT_URL}) or give its address with --url.")


class ApiError(Exception):
    """A 4xx/5xx answer: HTTP status and the service's error object."""

    def __init__(self, status: int, code: str, message: str,
                 field: Optional[str] = None) -> None:
        self.status, self.code, self.message, self.field = status, code, message, field
        super().__init__(self.describe())

    def describe(self) -> str:
        where = f" ({self.field})" if self.field else ""
        return f"HTTP {self.status} {self.code}{where}: {self.message}"


# ----------------------------------------------------------------- helpers

def api_error(status: int, body: bytes) -> ApiError:
    """Builds an ApiError from a body `{"error": {code, message, field?}}`,
    falling back to the raw text when the body is not of that shape."""
    try:
        err = json.loads(body.decode("utf-8"))["error"]
        return ApiError(status, str(err["code"]), str(err["message"]), err.get("field"))
    except (ValueError, KeyError, TypeError, AttributeError):
        text = body.decode("utf-8", "replace").strip() or "(empty body)"
        return ApiError(status, "http_error", text)


def retry_after(value: Optional[str], default: float = 1.0) -> float:
    """Seconds to wait from a Retry-After header (delta-seconds form)."""
    try:
        return max(0.0, float(value)) if value is not None else default
    except ValueError:
        return default  # an HTTP-date or garbage: wait the default


def progress_line(sweep: Dict[str, Any], elapsed: Optional[float] = None) -> str:
    """The one-line progress of a sweep, e.g. '\\r12/40 points done', with
    the sweep's status and the seconds waited when `elapsed` is given."""
    p = sweep.get("progress", {})
    line = f"\r{p.get('done', 0)}/{p.get('total', '?')} points done"
    if elapsed is not None:
        line += f" ({sweep.get('status', '?')}, {elapsed:.0f} s)"
    return line


Cell = Union[int, float, bool, str, None]


def cell(column: str, text: str) -> Cell:
    """One CSV cell as its column's type: int, float or bool for the
    numeric and boolean columns, str for the others, None when empty.
    Raises ValueError for a cell that is not of its column's type."""
    if text == "":
        return None
    if column in INT_COLUMNS:
        return int(text)
    if column in FLOAT_COLUMNS:
        return float(text)
    if column in BOOL_COLUMNS:
        if text not in ("true", "false"):
            raise ValueError(f"{column}: expected true or false, got {text!r}")
        return text == "true"
    return text


def parse_csv(text: str) -> List[Dict[str, Cell]]:
    """Rows of the sweep CSV as dicts of typed values (see `cell`); empty
    cells become None. Raises ValueError when the header is not the
    service's or a cell is not of its column's type."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != CSV_HEADER:
        raise ValueError(f"unexpected CSV header: {lines[0] if lines else '(empty)'}")
    reader = csvlib.DictReader(io.StringIO(text))
    return [{k: cell(k, v) for k, v in row.items()} for row in reader]


def _token(token: Optional[str]) -> Optional[str]:
    return token if token else os.environ.get("FILAMENT_TOKEN") or None


# -------------------------------------------------------------------- HTTP

def request(method: str, url: str, body: Optional[Any] = None,
            token: Optional[str] = None, accept: str = "application/json",
            sleep: Callable[[float], None] = time.sleep) -> bytes:
    """One HTTP exchange; retries on 429 after Retry-After, raises ApiError
    on any other 4xx/5xx. Returns the response body."""
    data = None if body is None else json.dumps(body).encode("utf-8")
    headers = {"Accept": accept}
    if data is not None:
        headers["Content-Type"] = "application/json"
    tok = _token(token)
    if tok:
        headers["Authorization"] = f"Bearer {tok}"
    while True:
        req = urllib.request.Request(url, data=data, headers=headers, method=method)
        try:
            with urllib.request.urlopen(req, timeout=60) as resp:
                return resp.read()
        except urllib.error.HTTPError as e:
            payload = e.read()
            if e.code == 429:
                delay = retry_after(e.headers.get("Retry-After"))
                print(f"queue full; retrying in {delay:g} s", file=sys.stderr)
                sleep(delay)
                continue
            raise api_error(e.code, payload) from None
        except urllib.error.URLError as e:  # no answer: refused, DNS, timeout
            raise Unreachable(url, e.reason) from None
        except (ConnectionError, TimeoutError) as e:
            raise Unreachable(url, e) from None


def submit_sweep(url: str, spec: Dict[str, Any], token: Optional[str] = None) -> str:
    """POSTs a SweepSpec to {url}/v1/sweeps; returns the new sweep's id."""
    sweep = json.loads(request("POST", f"{url.rstrip('/')}/v1/sweeps", spec, token))
    return str(sweep["id"])


def get_sweep(url: str, sweep_id: str, token: Optional[str] = None) -> Dict[str, Any]:
    """GET {url}/v1/sweeps/{id} as JSON."""
    return json.loads(request("GET", f"{url.rstrip('/')}/v1/sweeps/{sweep_id}", token=token))


def wait(url: str, sweep_id: str, poll: float = 0.5, token: Optional[str] = None,
         show: Optional[bool] = None) -> Dict[str, Any]:
    """Polls the sweep every `poll` seconds until it has ended (succeeded,
    failed or cancelled); prints progress to stderr when `show`, or, when
    `show` is None (the default), when stderr is a terminal. Returns the
    final Sweep."""
    if show is None:
        show = sys.stderr.isatty()
    start = time.monotonic()
    while True:
        sweep = get_sweep(url, sweep_id, token)
        if show:
            # Padded so that a shorter line wipes a longer one in place.
            line = progress_line(sweep, time.monotonic() - start).ljust(48)
            print(line, end="", file=sys.stderr, flush=True)
        if sweep.get("status") in FINAL:
            if show:
                print(file=sys.stderr)
            return sweep
        time.sleep(poll)


def csv(url: str, sweep_id: str, token: Optional[str] = None) -> str:
    """The sweep's rows as CSV text (GET ...?format=csv)."""
    body = request("GET", f"{url.rstrip('/')}/v1/sweeps/{sweep_id}?format=csv",
                   token=token, accept="text/csv")
    return body.decode("utf-8")


# --------------------------------------------------------------------- CLI

def selftest() -> None:
    """Offline checks of the helpers (no server needed)."""
    assert progress_line({"progress": {"done": 12, "total": 40}}) == "\r12/40 points done"
    assert progress_line({}) == "\r0/? points done"
    assert (progress_line({"progress": {"done": 1, "total": 4}, "status": "running"}, 3.2)
            == "\r1/4 points done (running, 3 s)")
    u = Unreachable("http://127.0.0.1:9/v1/sweeps", "[Errno 111] Connection refused")
    assert "http://127.0.0.1:9/v1/sweeps" in u.describe() and "filament serve" in u.describe()
    text = (CSV_HEADER + "\n"
            "0,j0,succeeded,2,,60,1.5,-0.0408,-0.0406,0.004,0.1,9.56,0.000753,9,true,,,"
            "2e-05,0.004,3e-07,extrapolated,local,\n"
            "1,j1,running,3,,60,1.5,,,,,,,,,,,,,,,local,\n"
            "2,j2,failed,4,,60,1.5,,,,,,,,,no_convergence,\"did not converge, at t = 1\",,,,,local,\n"
            "3,j3,succeeded,4,0.1,,1.5008,-0.0046,-0.0046,0.0,0.0,95.9,0.00025,4,true,,,"
            "3e-06,0.02,3e-07,extrapolated,rpy,0.03\n")
    rows = parse_csv(text)
    assert len(rows) == 4 and rows[0]["job_id"] == "j0" and rows[0]["converged"] is True
    assert rows[0]["index"] == 0 and rows[0]["cycles_run"] == 9 and rows[0]["sp"] == 2.0
    assert rows[0]["amplitude"] is None and rows[0]["velocity"] == -0.0408
    assert rows[0]["velocity_error"] == 2e-05 and rows[0]["reported"] == "extrapolated"
    assert rows[1]["velocity"] is None and rows[1]["status"] == "running"
    assert rows[2]["error_code"] == "no_convergence" and rows[2]["converged"] is None
    assert rows[2]["error_message"] == "did not converge, at t = 1" and rows[2]["velocity_error"] is None
    assert rows[0]["model"] == "local" and rows[0]["radius"] is None
    assert rows[3]["model"] == "rpy" and rows[3]["radius"] == 0.03
    for bad in ("x", "1.5"):
        try:
            cell("cycles_run", bad)
            raise AssertionError(f"cycles_run {bad!r} accepted")
        except ValueError:
            pass
    assert cell("converged", "false") is False and cell("error_message", "1") == "1"
    try:
        parse_csv("a,b\n1,2\n")
        raise AssertionError("bad header accepted")
    except ValueError:
        pass
    e = api_error(422, b'{"error": {"code": "invalid_field", "message": "must be > 0", '
                       b'"field": "base.sp"}}')
    assert (e.status, e.code, e.field) == (422, "invalid_field", "base.sp")
    assert e.describe() == "HTTP 422 invalid_field (base.sp): must be > 0"
    assert api_error(502, b"Bad Gateway").describe() == "HTTP 502 http_error: Bad Gateway"
    assert retry_after("3") == 3.0 and retry_after(None) == 1.0
    assert retry_after("Wed, 21 Oct 2015 07:28:00 GMT") == 1.0 and retry_after("-2") == 0.0
    os.environ.pop("FILAMENT_TOKEN", None)
    assert _token(None) is None and _token("t") == "t"
    print("selftest ok")


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description="Submit a sweep to the filament service and save its CSV.")
    ap.add_argument("sweep", nargs="?", help="SweepSpec JSON file")
    ap.add_argument("--url", default=DEFAULT_URL, help=f"service base URL (default {DEFAULT_URL})")
    ap.add_argument("--out", help="CSV path (default sweep-{id}.csv)")
    ap.add_argument("--poll", type=float, default=0.5, help="seconds between polls (default 0.5)")
    ap.add_argument("--token", help="bearer token (default: $FILAMENT_TOKEN)")
    ap.add_argument("--selftest", action="store_true", help="check the helpers offline and exit")
    args = ap.parse_args(argv)
    if args.selftest:
        selftest()
        return 0
    if not args.sweep:
        ap.error("SWEEP.json is required")
    try:
        with open(args.sweep, encoding="utf-8") as f:
            spec = json.load(f)
        sid = submit_sweep(args.url, spec, args.token)
        sweep = wait(args.url, sid, args.poll, args.token, show=True)
        out = args.out or f"sweep-{sid}.csv"
        with open(out, "w", encoding="utf-8", newline="") as f:
            f.write(csv(args.url, sid, args.token))
    except (ApiError, Unreachable) as e:
        print(f"\nerror: {e.describe()}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as e:  # unreachable server, bad file or JSON
        print(f"\nerror: {e}", file=sys.stderr)
        return 1
    print(out)
    if sweep.get("status") != "succeeded":
        print(f"sweep {sid} ended {sweep.get('status')}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
