#!/usr/bin/python3
"""The Stippler benchmark: every contestant on every mesh, in one run on one machine.

Run through tests/bench/run (which installs the peers and builds the tools); directly:
  /usr/bin/python3 tests/bench/bench.py --build BUILD_DIR [--doc docs/BENCHMARKS.md] [--quick]

Contestants: our graph-based hierarchy (`stipple build`), the paper's baseline (`stipple build
--method simplification`), uniform random points (the floor), Open3D's Poisson disk and MeshLab's
Poisson-disk filter (skipped, saying so, when not installed). Per mesh and contestant: wall seconds
and peak memory of the whole process (median of several runs, from wait4), points per second, and
the spacing of every level prefix (`stipple measure`; peers without levels at halving prefixes of
their output order). Writes the section between <!-- bench:begin --> and <!-- bench:end --> of the
doc and the plot docs/bench/spacing.png.
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("STIPPLE_SHARED_MESHES", REPO.parent / "shared" / "meshes"))
BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"
SEED = 1


def log(msg):
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


class Timed:
    """Result of one process run: wall seconds, peak RSS (MiB) of it and its waited descendants."""

    def __init__(self, code, wall, cpu, rss_mib, stdout, stderr, timed_out):
        self.code, self.wall, self.cpu, self.rss_mib = code, wall, cpu, rss_mib
        self.stdout, self.stderr, self.timed_out = stdout, stderr, timed_out


def run_timed(cmd, timeout, env=None):
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.monotonic()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, env=env, start_new_session=True)
        timed_out = threading.Event()

        def kill():
            timed_out.set()
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # the group of the process we started
            except ProcessLookupError:
                pass

        timer = threading.Timer(timeout, kill)
        timer.start()
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.monotonic() - start
        timer.cancel()
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return Timed(proc.returncode, wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0,
                     out.read().decode(errors="replace"), err.read().decode(errors="replace"),
                     timed_out.is_set())


class Contestant:
    def __init__(self, key, label, progressive, available, why_not=""):
        self.key, self.label, self.progressive = key, label, progressive
        self.available, self.why_not = available, why_not


def find_contestants(tools, xvfb_display):
    stipple_ok = tools["stipple"].exists()
    have_o3d = subprocess.run(["/usr/bin/python3", "-c", "import open3d"], capture_output=True).returncode == 0
    have_ml = shutil.which("meshlabserver") is not None
    ml_why = "" if have_ml else "meshlabserver not installed (Debian package meshlab)"
    if have_ml and not xvfb_display and not os.environ.get("DISPLAY"):
        have_ml, ml_why = False, "no display and no Xvfb (Debian package xvfb) to run meshlabserver headless"
    return [
        Contestant("graph", "graph (ours)", True, stipple_ok, "stipple not built"),
        Contestant("simplification", "simplification (paper's baseline)", True, True),
        Contestant("uniform", "uniform random", True, True),
        Contestant("open3d", "Open3D Poisson disk", False, have_o3d,
                   "python3-open3d not installed for /usr/bin/python3"),
        Contestant("meshlab", "MeshLab Poisson disk", False, have_ml, ml_why),
    ]


MLX = """<!DOCTYPE FilterScript>
<FilterScript>
 <filter name="Poisson-disk Sampling">
  <Param type="RichInt" value="{points}" name="SampleNum"/>
  <Param type="RichAbsPerc" value="0" min="0" max="1000" name="Radius"/>
  <Param type="RichInt" value="20" name="MontecarloRate"/>
  <Param type="RichBool" value="false" name="SaveMontecarlo"/>
  <Param type="RichBool" value="false" name="ApproximateGeodesicDistance"/>
  <Param type="RichBool" value="false" name="Subsample"/>
  <Param type="RichBool" value="false" name="RefineFlag"/>
  <Param type="RichMesh" value="0" name="RefineMesh"/>
  <Param type="RichBool" value="true" name="BestSampleFlag"/>
  <Param type="RichInt" value="10" name="BestSamplePool"/>
  <Param type="RichBool" value="{exact}" name="ExactNumFlag"/>
  <Param type="RichFloat" value="1" name="RadiusVariance"/>
 </filter>
</FilterScript>
"""


def command(c, mesh, work, points, tools, display):
    """(argv, points file, env) of one run of contestant c on mesh."""
    out_dir = work / f"{c.key}-out"
    if c.key == "graph":
        return ([str(tools["stipple"]), "build", str(mesh["path"]), "-o", str(out_dir), "--points",
                 str(points), "--seed", str(SEED), "--threads", "0"], out_dir / "hierarchy.ply", None)
    if c.key == "simplification":
        if tools["stipple"].exists():
            return ([str(tools["stipple"]), "build", str(mesh["path"]), "-o", str(out_dir),
                     "--points", str(points), "--seed", str(SEED), "--method", "simplification"],
                    out_dir / "hierarchy.ply", None)
        return ([str(tools["bench_tool"]), "simplification", str(mesh["path"]), "-o",
                 str(work / "simplification.ply"), "--points", str(points), "--seed", str(SEED)],
                work / "simplification.ply", None)
    if c.key == "uniform":
        return ([str(tools["bench_tool"]), "uniform", str(mesh["path"]), "-o", str(work / "uniform.ply"),
                 "--points", str(points), "--seed", str(SEED)], work / "uniform.ply", None)
    if c.key == "open3d":
        return (["/usr/bin/python3", str(REPO / "tests/bench/peer_open3d.py"), str(mesh["path"]),
                 str(work / "open3d.ply"), str(points), str(SEED)], work / "open3d.ply", None)
    if c.key == "meshlab":
        script = work / "poisson.mlx"
        # ExactNumFlag makes MeshLab search the radius over many passes (4 min for 100k points
        # here); one pass with the radius estimated from the count is its usual use.
        script.write_text(MLX.format(points=points, exact="false"))
        env = dict(os.environ)
        if display:
            env["DISPLAY"] = display
        return (["meshlabserver", "-i", str(mesh["ply"]), "-o", str(work / "meshlab.ply"), "-s",
                 str(script)], work / "meshlab.ply", env)
    raise ValueError(c.key)


def ply_vertex_count(path):
    try:
        with open(path, "rb") as f:
            for raw in f:
                line = raw.decode(errors="replace").strip()
                if line.startswith("element vertex"):
                    return int(line.split()[2])
                if line == "end_header":
                    break
    except (OSError, ValueError, IndexError):
        pass
    return 0


def measure(tools, points_file, mesh_path):
    r = subprocess.run([str(tools["stipple"]), "measure", str(points_file), "--mesh", str(mesh_path),
                        "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"stipple measure failed: {r.stderr.strip()}")
    return json.loads(r.stdout)


def machine():
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(next(l for l in Path("/proc/meminfo").read_text().splitlines()
                      if l.startswith("MemTotal")).split()[1])
        mem = f"{kb / 1024 / 1024:.0f} GiB RAM"
    except (OSError, StopIteration, ValueError):
        pass
    os_name = platform.platform()
    try:
        os_name = next(l.split("=", 1)[1].strip('"') for l in Path("/etc/os-release").read_text().splitlines()
                       if l.startswith("PRETTY_NAME="))
    except (OSError, StopIteration):
        pass
    cxx = subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout.splitlines()
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain"], capture_output=True,
                           text=True).stdout.strip()
    return {"cpu": cpu, "cores": os.cpu_count(), "mem": mem, "os": os_name,
            "compiler": cxx[0] if cxx else "unknown", "commit": commit + (" (with uncommitted changes)" if dirty else ""),
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}


def worst(prefixes, key, best_high):
    vals = [p[key] for p in prefixes if p["points"] >= 10]
    if not vals:
        return float("nan")
    return min(vals) if best_high else max(vals)


def fmt(x, digits=2):
    if x is None or x != x:
        return "–"
    return f"{x:.{digits}f}"


def fmt_int(n):
    return f"{int(n):,}"


def bench_mesh(mesh, contestants, tools, runs, work_root, display, peers_on, timeout):
    log(f"mesh {mesh['name']}: {mesh['faces']:,} faces, {mesh['points']:,} points, {runs} run(s)")
    results = {}
    for c in contestants:
        entry = {"label": c.label, "progressive": c.progressive}
        results[c.key] = entry
        if not c.available:
            entry["skipped"] = c.why_not
            log(f"  {c.key}: skipped ({c.why_not})")
            continue
        if not c.progressive and not peers_on:
            entry["skipped"] = ("not run on this mesh by default (Open3D needs about 5.5 min "
                                "for 1.5M points here); STIPPLE_BENCH_LARGE_PEERS=1 runs it")
            log(f"  {c.key}: skipped on the large mesh")
            continue
        work = work_root / f"{mesh['name']}-{c.key}"
        work.mkdir(parents=True, exist_ok=True)
        walls, cpus, rss = [], [], []
        failure = None
        points_file = None
        request = mesh["points"]
        if c.key == "meshlab":
            # One pass of MeshLab's filter overshoots the count by a mesh-dependent factor (1.46 on
            # the horse); an untimed calibration run scales the request so the sets compare.
            argv, points_file, env = command(c, mesh, work, request, tools, display)
            t = run_timed(argv, timeout, env)
            got = ply_vertex_count(points_file) if t.code == 0 and not t.timed_out else 0
            if got > 0:
                request = max(10, round(request * request / got))
                entry["requested"] = request
                log(f"  meshlab: {mesh['points']} asked gave {got}; asking {request}")
        for i in range(runs):
            argv, points_file, env = command(c, mesh, work, request, tools, display)
            t = run_timed(argv, timeout, env)
            if t.timed_out:
                failure = f"did not finish within {timeout:.0f} s"
                break
            if t.code != 0:
                tail = (t.stderr.strip().splitlines() or ["(no message)"])[-1][:200]
                failure = f"failed (exit {t.code}): {tail}"
                break
            walls.append(t.wall)
            cpus.append(t.cpu)
            rss.append(t.rss_mib)
            log(f"  {c.key} run {i + 1}: {t.wall:.2f} s ({t.cpu:.2f} s CPU), {t.rss_mib:.0f} MiB")
        if failure:
            entry["failed"] = failure
            log(f"  {c.key}: {failure}")
            continue
        entry["wall"] = statistics.median(walls)
        entry["walls"] = walls
        entry["cpu"] = statistics.median(cpus)
        entry["rss"] = statistics.median(rss)
        if c.key in ("graph", "simplification") and (points_file.parent / "stats.json").exists():
            stats = json.loads((points_file.parent / "stats.json").read_text())
            entry["stages"] = stats.get("seconds", {})
        try:
            m = measure(tools, points_file, mesh["path"])
        except RuntimeError as e:
            entry["failed"] = str(e)
            continue
        entry["points"] = m["points"]
        entry["levels"] = m["levels"]
        entry["prefixes"] = m["prefixes"]
        entry["surface_area"] = m["surface_area"]
        entry["pps"] = m["points"] / entry["wall"]
        full = m["prefixes"][-1]
        entry["full"] = full
        entry["worst_p1"] = worst(m["prefixes"], "p1", True)
        entry["worst_cv"] = worst(m["prefixes"], "cv", False)
        entry["worst_rho"] = worst(m["prefixes"], "rho", True)
    return results


def verdicts(results):
    """Sentences that say where our method wins and where it loses on this mesh."""
    done = {k: r for k, r in results.items() if "wall" in r and "prefixes" in r}
    if "graph" not in done or len(done) < 2:
        return []
    measures = [
        ("wall time", lambda r: r["wall"], False, "{:.2f} s"),
        ("peak memory", lambda r: r["rss"], False, "{:.0f} MiB"),
        ("worst-prefix 1st-percentile ratio", lambda r: r["worst_p1"], True, "{:.2f}"),
        ("worst-prefix CV", lambda r: r["worst_cv"], False, "{:.3f}"),
        ("full-set 1st-percentile ratio", lambda r: r["full"]["p1"], True, "{:.2f}"),
        ("full-set CV", lambda r: r["full"]["cv"], False, "{:.3f}"),
    ]
    lines = []
    for name, get, high, f in measures:
        ranked = sorted(done.items(), key=lambda kv: -get(kv[1]) if high else get(kv[1]))
        best_key, best = ranked[0]
        ours = get(done["graph"])
        if best_key == "graph":
            second = ranked[1]
            lines.append(f"- {name}: **graph wins** ({f.format(ours)}; next {second[1]['label']} "
                         f"{f.format(get(second[1]))})")
        else:
            rank = [k for k, _ in ranked].index("graph") + 1
            lines.append(f"- {name}: **graph loses** to {best['label']} ({f.format(get(best))} vs "
                         f"{f.format(ours)}; graph ranks {rank} of {len(ranked)})")
    return lines


def render(meshes, all_results, info, args, stage_table, plot_rel):
    out = [BEGIN, "", "## Contestants, side by side (generated by `tests/bench/run`)", ""]
    out.append(f"Measured {info['date']} on {info['cpu']} ({info['cores']} cores, {info['mem']}), "
               f"{info['os']}, {info['compiler']}, commit {info['commit']}. "
               f"Command: `{args.command_line}`.")
    out.append("")
    out.append("Wall time and peak memory are of the whole process (reading the mesh and writing the "
               "output included; peak = max RSS from `wait4`), the median of the runs shown. "
               "Spacing per prefix as in `stipple measure` (n points, d_hex = sqrt(2A/(sqrt(3) n)); "
               "rho = min NN / d_hex, p1 = 1st-percentile NN / d_hex, mean = mean NN / d_hex, "
               "CV of the NN distances). Progressive contestants are measured at their level "
               "prefixes; the non-progressive peers at the full set and at halving prefixes of "
               "their output order (n, n/2, n/4, ...), which is how a renderer drawing a prefix "
               "would see them. \"worst\" is over all prefixes of at least 10 points. "
               "CPU s is user + system time of the process: graph runs with --threads 0 (all "
               "cores); the baselines and peers use one core. "
               "The machine is shared by several builds at once: times are noisy, compare within "
               "a table rather than across runs.")
    out.append("")
    out.append("Reproduce: `tests/bench/run` (about 8 minutes on a quiet machine, 16 with "
               "`STIPPLE_BENCH_LARGE_PEERS=1`; it apt-installs the peers "
               "python3-open3d, meshlab + xvfb and python3-matplotlib, builds `stipple`, "
               "`stipple_bench_tool` and `stipple_stage_bench` in build-bench-run/, and rewrites "
               "this section and the plot); `tests/bench/run --quick` checks the harness in a "
               "minute. Any point set can be measured alone with "
               "`stipple measure POINTS.ply --mesh MESH [--json]`.")
    out.append("")
    for mesh in meshes:
        res = all_results[mesh["name"]]
        out.append(f"### {mesh['title']}")
        out.append("")
        out.append(f"{mesh['faces']:,} faces, {mesh['vertices']:,} vertices; target "
                   f"{mesh['points']:,} points, seed {SEED}, {mesh['runs']} run(s) per contestant.")
        out.append("")
        out.append("| contestant | points | wall s | CPU s | peak MiB | points/s | worst p1 | "
                   "worst CV | full rho | full p1 | full mean | full CV | prefixes |")
        out.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for key, r in res.items():
            if "skipped" in r or "failed" in r:
                why = r.get("skipped") or r.get("failed")
                out.append(f"| {r['label']} | – | – | – | – | – | – | – | – | – | – | – | "
                           f"{'skipped' if 'skipped' in r else 'FAILED'}: {why} |")
                continue
            full = r["full"]
            kind = "levels" if r["levels"] == "file" else "halving"
            out.append(f"| {r['label']} | {fmt_int(r['points'])} | {fmt(r['wall'])} | "
                       f"{fmt(r.get('cpu'))} | {fmt(r['rss'], 0)} | {fmt_int(r['pps'])} | {fmt(r['worst_p1'])} | "
                       f"{fmt(r['worst_cv'], 3)} | {fmt(full['rho'])} | {fmt(full['p1'])} | "
                       f"{fmt(full['mean'])} | {fmt(full['cv'], 3)} | {len(r['prefixes'])} {kind} |")
        out.append("")
        g, s = res.get("graph", {}), res.get("simplification", {})
        if "wall" in g and "wall" in s:
            ratio = g["wall"] / s["wall"]
            verdict = ("inside" if 0.45 <= ratio <= 0.60 else
                       "better than" if ratio < 0.45 else "worse than")
            line = (f"The paper's claim (graph-based relaxation takes 45–60% of the time of "
                    f"simplification and subdivision): here graph / simplification = "
                    f"{g['wall']:.2f} s / {s['wall']:.2f} s = **{100 * ratio:.0f}%** of the whole "
                    f"process, {verdict} the paper's range (CPU time: "
                    f"{100 * g.get('cpu', 0) / max(s.get('cpu', 0), 1e-9):.0f}%)")
            gs, ss = g.get("stages", {}), s.get("stages", {})
            g_work = sum(v for k, v in gs.items() if k not in ("load", "output", "total"))
            s_work = sum(v for k, v in ss.items() if k not in ("load", "output", "total"))
            if g_work > 0 and s_work > 0:
                line += (f"; without loading and writing ({g_work:.2f} s vs {s_work:.2f} s of "
                         f"stages) {100 * g_work / s_work:.0f}%")
            cap = mesh["vertices"]
            out.append(line + ". Points produced: graph " + fmt_int(g.get("points", 0)) +
                       ", simplification " + fmt_int(s.get("points", 0)) +
                       ". This baseline subdivides first, so both reach the target; the paper's "
                       "simplification-only runs were capped at the vertex count (" +
                       fmt_int(cap) + " here), and against that cap the graph method gives " +
                       f"{g.get('points', 0) / cap:.1f}x the points (the paper: about 2x).")
            out.append("")
        if "stages" in g:
            st = g["stages"]
            ratio = (f" The whole build takes {st['total'] / st['load']:.1f}x the time of loading "
                     "the mesh alone." if st.get("load", 0) > 0 and "total" in st else "")
            out.append("Graph stages (stats.json, s): " + ", ".join(
                f"{k} {v:.3f}" for k, v in st.items()) + "." + ratio)
            out.append("")
        v = verdicts(res)
        if v:
            out.append("Where we stand on this mesh:")
            out.append("")
            out.extend(v)
            out.append("")
        out.append("<details><summary>Spacing of every prefix</summary>")
        out.append("")
        for key, r in res.items():
            if "prefixes" not in r:
                continue
            out.append(f"**{r['label']}**")
            out.append("")
            out.append("| level | points | rho | p1 | mean | CV |")
            out.append("|---:|---:|---:|---:|---:|---:|")
            for p in r["prefixes"]:
                out.append(f"| {p['level']} | {fmt_int(p['points'])} | {fmt(p['rho'])} | "
                           f"{fmt(p['p1'])} | {fmt(p['mean'])} | {fmt(p['cv'], 3)} |")
            out.append("")
        out.append("</details>")
        out.append("")
    if plot_rel:
        out.append(f"![Spacing against prefix size]({plot_rel})")
        out.append("")
        out.append("The plot: 1st-percentile ratio (top, higher is better) and CV (bottom, lower is "
                   "better, clipped at 1) of each prefix against its size, per mesh and contestant.")
        out.append("")
    if stage_table:
        out.append("### Engine stages (Google Benchmark, `stipple_stage_bench`)")
        out.append("")
        out.append("A generated 48,000-face torus, 20,000 points; each stage's input is made once "
                   "outside the timing. Run it alone with "
                   "`build/tests/bench/stipple_stage_bench`.")
        out.append("")
        out.extend(stage_table)
        out.append("")
    out.append(END)
    return "\n".join(out) + "\n"


def write_doc(doc, section):
    if doc.exists():
        text = doc.read_text()
        if BEGIN in text and END in text:
            head, rest = text.split(BEGIN, 1)
            _, tail = rest.split(END, 1)
            doc.write_text(head + section.rstrip("\n") + tail)
            return
        doc.write_text(text.rstrip("\n") + "\n\n" + section)
        return
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text("# Benchmarks\n\n" + section)


def plot(meshes, all_results, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("matplotlib not installed (python3-matplotlib): no plot")
        return False
    shown = [m for m in meshes if any("prefixes" in r for r in all_results[m["name"]].values())]
    if not shown:
        return False
    fig, axes = plt.subplots(2, len(shown), figsize=(4.2 * len(shown), 7), squeeze=False)
    styles = {"graph": ("C0", "o"), "simplification": ("C1", "s"), "uniform": ("C7", "x"),
              "open3d": ("C2", "^"), "meshlab": ("C3", "v")}
    for col, m in enumerate(shown):
        for key, r in all_results[m["name"]].items():
            if "prefixes" not in r:
                continue
            pre = [p for p in r["prefixes"] if p["points"] >= 10]
            xs = [p["points"] for p in pre]
            color, marker = styles.get(key, ("k", "."))
            for row, metric in enumerate(("p1", "cv")):
                axes[row][col].plot(xs, [p[metric] for p in pre], marker=marker, color=color,
                                    label=r["label"], linewidth=1.2, markersize=4)
        for row, (metric, name) in enumerate((("p1", "1st-percentile NN / d_hex"), ("cv", "CV of NN"))):
            ax = axes[row][col]
            ax.set_xscale("log")
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("prefix size (points)")
            ax.set_ylabel(name)
            if row == 0:
                ax.set_title(m["title"], fontsize=10)
                ax.set_ylim(0, 0.9)
            else:
                ax.set_ylim(0, 1.0)  # prefixes of a non-progressive order reach CV 3: clipped
    handles, labels = [], []
    for ax in axes[0]:
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l not in labels:
                handles.append(h)
                labels.append(l)
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def stage_bench(tools, quick):
    exe = tools["stage_bench"]
    if not exe.exists():
        log("stipple_stage_bench not built: no stage table")
        return []
    argv = [str(exe), "--benchmark_format=json", f"--benchmark_min_time={0.05 if quick else 0.3}"]
    t = run_timed(argv, 900)
    if t.code != 0:
        log(f"stipple_stage_bench failed: {t.stderr.strip()[-300:]}")
        return [f"stipple_stage_bench failed (exit {t.code})."]
    data = json.loads(t.stdout)
    rows = ["| benchmark | ms per run | runs | counters |", "|---|---:|---:|---|"]
    for b in data.get("benchmarks", []):
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        extra = {k: v for k, v in b.items() if k not in (
            "name", "family_index", "per_family_instance_index", "run_name", "run_type",
            "repetitions", "repetition_index", "threads", "iterations", "real_time", "cpu_time",
            "time_unit")}
        counters = ", ".join(f"{k} {v:,.0f}" for k, v in extra.items() if isinstance(v, (int, float)))
        rows.append(f"| {b['name']} | {b['real_time'] * unit:.1f} | {b['iterations']} | {counters} |")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", required=True, help="build directory with stipple and the bench tools")
    ap.add_argument("--doc", default=str(REPO / "docs/BENCHMARKS.md"))
    ap.add_argument("--plot", default=str(REPO / "docs/bench/spacing.png"))
    ap.add_argument("--quick", action="store_true", help="one small mesh, one run (checks the harness)")
    ap.add_argument("--command-line", default="tests/bench/run")
    ap.add_argument("--no-stage-bench", action="store_true")
    ap.add_argument("--render-only", metavar="RESULTS.json",
                    help="rewrite the doc and plot from a previous run's results file")
    ap.add_argument("--results", default=str(Path(tempfile.gettempdir()) / "stipple-bench-last.json"),
                    help="where to keep this run's raw results (for --render-only)")
    args = ap.parse_args()
    doc, plot_path = Path(args.doc), Path(args.plot)

    if args.render_only:
        saved = json.loads(Path(args.render_only).read_text())
        meshes, results = saved["meshes"], saved["results"]
        plot_rel = os.path.relpath(plot_path, doc.parent) if plot(meshes, results, plot_path) else None
        args.command_line = saved.get("command_line", args.command_line)
        write_doc(doc, render(meshes, results, saved["machine"], args, saved["stage_rows"], plot_rel))
        log(f"wrote {doc} from {args.render_only}")
        return

    build = Path(args.build).resolve()
    tools = {"stipple": build / "worker/stipple", "bench_tool": build / "tests/bench/stipple_bench_tool",
             "stage_bench": build / "tests/bench/stipple_stage_bench"}
    if not tools["bench_tool"].exists():
        sys.exit(f"bench: {tools['bench_tool']} is missing: build the target stipple_bench_tool")
    if not tools["stipple"].exists():
        log("stipple is not built: the graph contestant is skipped and nothing can be measured")
        sys.exit("bench: worker/stipple is missing (stipple measure is the spacing measure)")
    runs_small = int(os.environ.get("STIPPLE_BENCH_RUNS", "1" if args.quick else "3"))
    runs_large = int(os.environ.get("STIPPLE_BENCH_LARGE_RUNS", "1"))
    large_peers = os.environ.get("STIPPLE_BENCH_LARGE_PEERS") == "1"
    timeout = float(os.environ.get("STIPPLE_BENCH_TIMEOUT", "600"))

    work_root = Path(tempfile.mkdtemp(prefix="stipple-bench-"))
    xvfb = None
    display = None
    try:
        if shutil.which("meshlabserver") and shutil.which("Xvfb") and not os.environ.get("DISPLAY"):
            # One X server for all MeshLab runs, so its start-up is not in MeshLab's time.
            # Xvfb picks a free display and writes its number to the pipe once it listens.
            rfd, wfd = os.pipe()
            xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(wfd), "-screen", "0", "640x480x24",
                                     "-nolisten", "tcp"], pass_fds=(wfd,),
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            os.close(wfd)
            with os.fdopen(rfd) as r:
                number = r.readline().strip()
            if number.isdigit():
                display = ":" + number
            else:
                xvfb.terminate()
                xvfb.wait()
                xvfb = None
        contestants = find_contestants(tools, display)

        def make(name, title, path, points, runs, peers=True):
            ply = work_root / f"{name}.ply"
            r = subprocess.run([str(tools["bench_tool"]), "convert", str(path), "-o", str(ply)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise RuntimeError(r.stderr.strip())
            counts = json.loads(r.stdout)
            return {"name": name, "title": title, "path": path, "ply": ply, "points": points,
                    "runs": runs, "peers": peers, "faces": counts["faces"], "vertices": counts["vertices"]}

        meshes = []
        torus = work_root / "torus-src.ply"
        subprocess.run([str(tools["bench_tool"]), "torus", "-o", str(torus)], check=True,
                       capture_output=True)
        if args.quick:
            meshes.append(make("torus", "Generated torus (quick check)", torus, 20000, runs_small))
        else:
            bunny, horse = SHARED / "stanford-bunny.obj", SHARED / "horse.ply"
            if bunny.exists():
                meshes.append(make("bunny", "Stanford bunny (shared)", bunny, 100000, runs_small))
            else:
                log(f"{bunny} absent: bunny skipped")
            if horse.exists():
                meshes.append(make("horse", "Horse (shared)", horse, 100000, runs_small))
            else:
                log(f"{horse} absent: horse skipped")
            meshes.append(make("torus", "Generated torus (R 1, r 0.35, 300 x 150 quads)", torus,
                               100000, runs_small))
            if horse.exists():
                big = work_root / "horse-loop2.ply"
                subprocess.run([str(tools["bench_tool"]), "loop", str(horse), "-o", str(big),
                                "--steps", "2"], check=True, capture_output=True)
                meshes.append(make("horse-1.5M", "Horse after two Loop steps (1.5M faces)", big,
                                   1500000, runs_large, peers=large_peers))
        results = {}
        for m in meshes:
            results[m["name"]] = bench_mesh(m, contestants, tools, m["runs"], work_root, display,
                                            m["peers"], timeout)
        stage_rows = [] if args.no_stage_bench else stage_bench(tools, args.quick)
        plot_rel = os.path.relpath(plot_path, doc.parent) if plot(meshes, results, plot_path) else None
        info = machine()
        Path(args.results).write_text(json.dumps(
            {"machine": info, "meshes": meshes, "results": results, "stage_rows": stage_rows,
             "command_line": args.command_line}, indent=1, default=str))
        write_doc(doc, render(meshes, results, info, args, stage_rows, plot_rel))
        log(f"wrote {doc}" + (f" and {plot_path}" if plot_rel else ""))
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait()
        shutil.rmtree(work_root, ignore_errors=True)


if __name__ == "__main__":
    main()
