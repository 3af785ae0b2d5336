#!/usr/bin/env python3
"""Load/abuse benchmark of stipple-server (issue 15): slow clients, many SSE streams, header floods.

Starts the given stipple-server on a free port of 127.0.0.1 (--workers 0, a temporary --data),
then per scenario opens the hostile connections, waits until the server has accepted them, and
times 20 GET /healthz (a fresh connection each) and one normal upload:
  idle+half    N idle connections and N that sent half a request head
  streams      M open GET /v1/jobs/{id}/events streams (each got its first event)
  flood        F clients each sending a 5 MB header block; server RSS before and after
Prints a Markdown table for docs/BENCHMARKS.md.

Usage: tests/bench/http_abuse.py [--server build/server/stipple-server] [--idle 500]
         [--half 500] [--streams 1000] [--floods 10] [--healthz 20] [--server-arg=--flag ...]
--server-arg passes flags to the server (e.g. to run an older build that lacks a flag, give
none). Not part of CI; run it under `nice` on a quiet machine.
"""
import argparse
import os
import resource
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def connect(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def read_all(s):
    """Everything the server sends until it closes."""
    data = b""
    while True:
        chunk = s.recv(65536)
        if not chunk:
            return data
        data += chunk


def get_closing(port, path):
    s = connect(port)
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
    data = read_all(s)
    s.close()
    return data


def request(port, raw, timeout=30.0):
    """Sends raw bytes on a fresh connection; returns (status, seconds) of the answer."""
    t0 = time.perf_counter()
    s = connect(port)
    s.settimeout(timeout)
    try:
        s.sendall(raw)
        got = b""
        while b"\r\n" not in got:
            chunk = s.recv(65536)
            if not chunk:
                break
            got += chunk
        status = int(got.split(b" ")[1]) if got.startswith(b"HTTP/1.1 ") else 0
    except OSError:
        status = 0
    finally:
        s.close()
    return status, time.perf_counter() - t0


HEALTHZ_CALLS = 20


def healthz_ms(port, n=None):
    n = n or HEALTHZ_CALLS
    times = []
    for _ in range(n):
        status, took = request(port, b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        times.append(took * 1000 if status == 200 else float("inf"))
    times.sort()
    return statistics.median(times), times[max(0, int(len(times) * 0.95) - 1)], times[-1]


def upload(port, seed):
    body = OBJ + b"# %d\n" % seed
    head = (b"POST /v1/jobs?format=obj HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
            b"Connection: close\r\nContent-Length: %d\r\n\r\n" % len(body))
    return request(port, head + body)


def accepted(port, n, deadline_s=120):
    """Waits until /metrics says n connections are open (an older server lacks the gauge)."""
    end = time.time() + deadline_s
    while time.time() < end:
        try:
            data = get_closing(port, "/metrics")
        except OSError:
            data = b""
        for line in data.decode(errors="replace").splitlines():
            if line.startswith("stipple_http_connections "):
                if int(line.split()[1]) >= n:
                    return True
                break
        else:
            time.sleep(2)  # no gauge (older server): give the accept loop a moment, once
            return False
        time.sleep(0.05)
    return False


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def scenario_idle_half(port, idle, half):
    conns = []
    for i in range(idle + half):
        s = connect(port)
        if i < half:
            s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Le")
        conns.append(s)
    gauge = accepted(port, idle + half)
    med, p95, worst = healthz_ms(port)
    up, up_s = upload(port, 1)
    for s in conns:
        s.close()
    return f"{idle} idle + {half} half heads", gauge, med, p95, worst, up, up_s


def scenario_streams(port, streams):
    status, _ = upload(port, 2)
    data = get_closing(port, "/v1/jobs?limit=1")
    job = data.split(b'"id":"')[1][:32].decode()
    conns = []
    for _ in range(streams):
        c = connect(port)
        c.sendall(f"GET /v1/jobs/{job}/events HTTP/1.1\r\nHost: x\r\n\r\n".encode())
        conns.append(c)
    first = 0
    for c in conns:
        c.settimeout(30)
        got = b""
        try:
            while b"event: job" not in got:
                chunk = c.recv(65536)
                if not chunk:
                    break
                got += chunk
        except OSError:
            pass
        first += b"event: job" in got
    med, p95, worst = healthz_ms(port)
    up, up_s = upload(port, 3)
    for c in conns:
        c.close()
    return f"{streams} event streams ({first} got their first event)", True, med, p95, worst, up, up_s


def scenario_flood(port, pid, floods):
    before = rss_kb(pid)
    field = b"X-Flood: " + b"a" * 4000 + b"\r\n"
    block = b"GET /healthz HTTP/1.1\r\nHost: x\r\n" + field * ((5 << 20) // len(field) + 1)
    statuses = []

    def one():
        statuses.append(request(port, block)[0])

    threads = [threading.Thread(target=one) for _ in range(floods)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    after = rss_kb(pid)
    med, p95, worst = healthz_ms(port)
    up, up_s = upload(port, 4)
    label = (f"{floods} x 5 MB header blocks (answers {sorted(set(statuses))}; "
             f"RSS {before // 1024} -> {after // 1024} MB)")
    return label, True, med, p95, worst, up, up_s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--server", default="build/server/stipple-server")
    ap.add_argument("--idle", type=int, default=500)
    ap.add_argument("--half", type=int, default=500)
    ap.add_argument("--streams", type=int, default=1000)
    ap.add_argument("--floods", type=int, default=10)
    ap.add_argument("--healthz", type=int, default=20, help="timed /healthz calls per scenario")
    ap.add_argument("--server-arg", action="append", default=None)
    a = ap.parse_args()
    global HEALTHZ_CALLS
    HEALTHZ_CALLS = a.healthz
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 16384), hard))
    extra = a.server_arg if a.server_arg is not None else [
        "--head-timeout-ms", "120000", "--idle-timeout-ms", "120000"]
    tmp = tempfile.mkdtemp(prefix="stipple-abuse-")
    port_file = os.path.join(tmp, "port")
    log = open(os.path.join(tmp, "server.log"), "w")
    srv = subprocess.Popen([a.server, "--host", "127.0.0.1", "--port", "0", "--port-file",
                            port_file, "--data", os.path.join(tmp, "data"), "--workers", "0",
                            *extra], stdout=log, stderr=log)
    try:
        for _ in range(400):
            if os.path.exists(port_file) and open(port_file).read().strip():
                break
            time.sleep(0.05)
        port = int(open(port_file).read())
        rows = [scenario_idle_half(port, a.idle, a.half), scenario_streams(port, a.streams),
                scenario_flood(port, srv.pid, a.floods)]
    finally:
        srv.terminate()
        srv.wait(timeout=60)
        shutil.rmtree(tmp, ignore_errors=True)
    print("| Open hostile connections | accepted first | /healthz median | p95 | max | upload |")
    print("|---|---|---|---|---|---|")
    for label, gauge, med, p95, worst, up, up_s in rows:
        print(f"| {label} | {'yes' if gauge else 'unknown'} | {med:.1f} ms | {p95:.1f} ms | "
              f"{worst:.1f} ms | {up} in {up_s * 1000:.0f} ms |")


if __name__ == "__main__":
    sys.exit(main())
