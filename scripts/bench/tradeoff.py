#!/usr/bin/python3
"""Speed and size against error: sweeps the settings that trade one for the
other on the examples and measures every point with `lumitex measure`.

    /usr/bin/python3 scripts/bench/tradeoff.py [--runs 3] [--out docs] [--lumitex build/lumitex]
        [--examples spot_room,lit_panel,blender_spot_room] [--work /tmp/lumitex-peer]

blender_spot_room is examples/blender/spot_room.py exported by Blender (built
once into --work, as scripts/bench/blender_peer.py does).

Sweeps (one setting varied, the rest default):
  density   --density-scale 0.25 .. 4 (multiples of the automatic choice)
  atlas     --atlas-size 256 .. 4096
  image     png; jpeg and webp at quality 50, 75, 90
  draco     --draco-bits 10,8 .. 17,14 (positions, texture coordinates)
For each point: the export's time (median of --runs runs, glTF only), as the
process's wall time and as the report's total_wall (the export's own work,
without the ~0.4 s a process spends loading OpenImageIO's 260 libraries), the .glb's bytes (atlases included), and the glTF's error against the
exact value (mean, 99th percentile, bright-spot mean in 8-bit levels; mean
CIEDE2000). Writes OUT/images/tradeoff_<example>.png (matplotlib, Debian's
python3-matplotlib), OUT/bench/tradeoff.json and prints a Markdown table.
Benchmarks, not tests: nothing here fails on a figure.
"""
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_peer  # noqa: E402  (scene_input: the examples, the Blender scene)

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SWEEPS = {
    "density": [("x%g" % s, ["--density-scale", str(s)]) for s in (0.25, 0.5, 1, 2, 4)],
    "atlas": [("%d" % a, ["--atlas-size", str(a)]) for a in (256, 512, 1024, 2048, 4096)],
    "image": [("png", [])] + [("%s q%d" % (f, q), ["--image-format", f, "--image-quality", str(q)])
                               for f in ("jpeg", "webp") for q in (50, 75, 90)],
    "draco": [("%d,%d" % b, ["--draco-bits", "%d,%d" % b]) for b in ((10, 8), (12, 10), (14, 12), (17, 14))]
             + [("auto", [])],
}


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def export(lumitex, scene, out, extra):
    """One export: (process wall s, the report's in-process total_wall s)."""
    if os.path.exists(out):
        shutil.rmtree(out)
    t = time.perf_counter()
    r = subprocess.run([lumitex, "export", scene, "-o", out, "--quiet", "--formats", "gltf"] + extra,
                       capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError("%s %s: %s" % (scene, " ".join(extra), r.stderr.strip()))
    stem = os.path.splitext(os.path.basename(scene))[0]
    with open(os.path.join(out, stem + ".report.json")) as f:
        return dt, dict(json.load(f)["timings_s"])["total_wall"]


def main():
    runs = int(arg("--runs", "3"))
    out_docs = os.path.abspath(arg("--out", os.path.join(REPO, "docs")))
    lumitex = os.path.abspath(arg("--lumitex", os.path.join(REPO, "build", "lumitex")))
    bench = os.path.abspath(arg("--bench", os.path.join(REPO, "build", "lumitex_bench")))
    examples = arg("--examples", "spot_room,lit_panel,blender_spot_room").split(",")
    if "--plot-only" in sys.argv:  # redraw from OUT/bench/tradeoff.json
        data = json.load(open(os.path.join(out_docs, "bench", "tradeoff.json")))
        plot_and_table(data["results"], examples, data["runs"], out_docs)
        return
    tmp = tempfile.mkdtemp(prefix="lumitex_tradeoff_")
    results = []
    try:
        for ex in examples:
            scene, _ = blender_peer.scene_input(ex, os.path.abspath(arg("--work", "/tmp/lumitex-peer")), bench)
            stem = os.path.splitext(os.path.basename(scene))[0]
            for sweep, points in SWEEPS.items():
                for label, extra in points:
                    out = os.path.join(tmp, "out")
                    try:
                        both = [export(lumitex, scene, out, extra) for _ in range(runs)]
                        times, work = [b[0] for b in both], [b[1] for b in both]
                    except RuntimeError as e:
                        results.append({"example": ex, "sweep": sweep, "label": label, "error": str(e)})
                        print("failed: %s" % e, file=sys.stderr)
                        continue
                    rep = json.load(open(os.path.join(out, stem + ".report.json")))
                    glb = os.path.join(out, stem + ".glb")
                    mj = os.path.join(tmp, "m.json")
                    subprocess.run([lumitex, "measure", scene, out, "--quiet", "--samples", "100000", "--json", mj],
                                   check=True, capture_output=True)
                    m = json.load(open(mj))["outputs"]["gltf"]
                    row = {"example": ex, "sweep": sweep, "label": label, "args": " ".join(extra),
                           "seconds_median": statistics.median(times), "seconds_all": times,
                           "work_seconds_median": statistics.median(work), "work_seconds_all": work,
                           "glb_bytes": os.path.getsize(glb), "texels": rep["texels"]["baked"],
                           "atlases": rep["atlases"]["count"], "mean": m["all"]["mean"], "p99": m["all"]["p99"],
                           "max": m["all"]["max"], "spot_mean": m["spot"]["mean"], "de_mean": m["all"]["ciede2000_mean"]}
                    results.append(row)
                    print("%-10s %-8s %-10s %6.3f s (work %6.3f s) %9d B  mean %.2f p99 %.2f spot %.2f dE %.2f" % (
                        ex, sweep, label, row["seconds_median"], row["work_seconds_median"], row["glb_bytes"], row["mean"], row["p99"],
                        row["spot_mean"], row["de_mean"]), file=sys.stderr)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    os.makedirs(os.path.join(out_docs, "bench"), exist_ok=True)
    os.makedirs(os.path.join(out_docs, "images"), exist_ok=True)
    with open(os.path.join(out_docs, "bench", "tradeoff.json"), "w") as f:
        json.dump({"runs": runs, "machine": os.uname().nodename, "results": results}, f, indent=1)
    plot_and_table(results, examples, runs, out_docs)


def series(results, ex):
    """Plot series: each sweep, with the image formats apart (each from png)."""
    out = {}
    for r in results:
        if r["example"] != ex or "error" in r:
            continue
        if r["sweep"] == "image":
            for fmt in ("jpeg", "webp"):
                if r["label"] == "png" or r["label"].startswith(fmt):
                    out.setdefault(fmt, []).append(r)
        else:
            out.setdefault(r["sweep"], []).append(r)
    return out


def plot_and_table(results, examples, runs, out_docs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for ex in examples:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for sweep, rows in series(results, ex).items():
            for ax, xkey, xlabel in ((axes[0], "glb_bytes", "output size (.glb bytes, atlases included)"),
                                     (axes[1], "work_seconds_median",
                                      "export's own time (s, report total_wall, median of %d)" % runs)):
                xs = [r[xkey] for r in rows]
                ys = [r["mean"] for r in rows]
                ax.plot(xs, ys, marker="o", label=sweep)
                for r, x, y in zip(rows, xs, ys):
                    ax.annotate(r["label"], (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
                ax.set_xlabel(xlabel)
        axes[0].set_xscale("log")
        for ax in axes:
            ax.set_ylabel("mean error vs exact (8-bit levels)")
            ax.grid(True, alpha=0.3)
        axes[0].legend()
        fig.suptitle("%s: glTF output, error against the exact display value (lumitex measure)" % ex)
        fig.tight_layout()
        fig.savefig(os.path.join(out_docs, "images", "tradeoff_%s.png" % ex), dpi=110)
        plt.close(fig)

    print("| example | sweep | setting | process s | work s | .glb bytes | texels | mean | p99 | spot mean | CIEDE2000 mean |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        if "error" in r:
            print("| %s | %s | %s | failed: %s ||||||||" % (r["example"], r["sweep"], r["label"], r["error"][:80]))
            continue
        print("| %s | %s | %s | %.3f | %.3f | %d | %d | %.2f | %.2f | %.2f | %.2f |" % (
            r["example"], r["sweep"], r["label"], r["seconds_median"], r.get("work_seconds_median", float("nan")), r["glb_bytes"], r["texels"], r["mean"],
            r["p99"], r["spot_mean"], r["de_mean"]))


if __name__ == "__main__":
    main()
