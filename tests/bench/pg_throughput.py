#!/usr/bin/env python3
"""Jobs per second on the PostgreSQL store with 1, 2 and 4 stipple-worker processes (issue 12).

Starts a PostgreSQL (build/tests/pg_test_server), one stipple-server --workers 0 and N workers,
each with its own data folder (no shared disk), submits JOBS tiny jobs (the icosahedron, 200
points, distinct seeds) and times from the first submit until all succeeded.
  usage: tests/bench/pg_throughput.py [--build build] [--jobs 40] [--workers 1 2 4]
"""
import argparse, json, os, shutil, subprocess, tempfile, time, urllib.request

ICO = None


def icosahedron():
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    lines = ["v %f %f %f" % p for p in v] + ["f %d %d %d" % (a + 1, b + 1, c + 1) for a, b, c in f]
    return ("\n".join(lines) + "\n").encode()


def wait_port(path, deadline=15):
    end = time.time() + deadline
    while time.time() < end:
        if os.path.exists(path) and open(path).read().strip():
            return int(open(path).read())
        time.sleep(0.05)
    raise RuntimeError("server did not start")


def run(build, url, tmp, workers, jobs, round_no):
    data = os.path.join(tmp, "api-%d" % round_no)
    port_file = os.path.join(tmp, "port-%d" % round_no)
    log = open(os.path.join(tmp, "server.log"), "a")
    server = subprocess.Popen([os.path.join(build, "server/stipple-server"), "--port", "0",
                               "--port-file", port_file, "--data", data, "--workers", "0",
                               "--store", url], stdout=log, stderr=log)
    procs = []
    try:
        base = "http://127.0.0.1:%d" % wait_port(port_file)
        for i in range(workers):
            procs.append(subprocess.Popen(
                [os.path.join(build, "worker/stipple-worker"), "--store", url, "--data",
                 os.path.join(tmp, "w%d-%d" % (round_no, i)), "--threads", "1"],
                stdout=log, stderr=log))
        t0 = time.time()
        ids = []
        for j in range(jobs):
            req = urllib.request.Request(
                base + "/v1/jobs?format=obj&options=" + urllib.parse.quote(
                    json.dumps({"points": 200, "seed": round_no * 1000 + j})),
                data=ICO, headers={"Content-Type": "model/obj"}, method="POST")
            ids.append(json.load(urllib.request.urlopen(req))["id"])
        pending = set(ids)
        while pending:
            for i in list(pending):
                st = json.load(urllib.request.urlopen(base + "/v1/jobs/" + i))["status"]
                if st in ("succeeded", "failed"):
                    assert st == "succeeded", i
                    pending.discard(i)
            time.sleep(0.02)
        return jobs / (time.time() - t0)
    finally:
        for p in procs + [server]:
            p.terminate()
            p.wait()


def main():
    global ICO
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--jobs", type=int, default=40)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4])
    a = ap.parse_args()
    ICO = icosahedron()
    tmp = tempfile.mkdtemp(prefix="stipple_pg_tp_")
    os.chmod(tmp, 0o755)  # the database runs as nobody when we are root
    pg = os.path.join(tmp, "pg")
    subprocess.run([os.path.join(a.build, "tests/pg_test_server"), "start", pg], check=True)
    try:
        url = open(os.path.join(pg, "url")).read().strip()
        for n, w in enumerate(a.workers):
            rate = run(a.build, url, tmp, w, a.jobs, n + 1)
            print("%d worker(s): %d jobs in %.2f s: %.2f jobs/s" % (w, a.jobs, a.jobs / rate, rate))
    finally:
        subprocess.run([os.path.join(a.build, "tests/pg_test_server"), "stop", pg])
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    import urllib.parse
    main()
