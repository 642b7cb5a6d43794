#!/usr/bin/python3
"""The Blender path end to end, an older export script against today's, run
interleaved on the same machine, both judged against one high-sample
path-traced reference per scene (docs/BENCHMARKS.md).

    /usr/bin/python3 scripts/bench/blender_e2e.py --old OLD_CHECKOUT
        [--scenes spot_room,indirect_room,furnished_room] [--runs 2] [--samples 128]
        [--reference-samples 2048] [--work /tmp/lumitex-e2e] [--lumitex build/lumitex]
        [--new-args "..."] [--out docs/bench/blender_e2e.json]

For each examples/blender scene, --runs times in the order old, new:
  1. OLD_CHECKOUT/scripts/blender/export_scene.py -- --samples N at that
     script's defaults (c437786: the uniform map, --max-edge 0.1), then
     `lumitex export --gzip --baseline vertex-color`; the same for today's
     export_scene.py at its defaults (plus --new-args). Timed as whole
     processes, Blender's start included, and by the script's own "in all".
  2. Once, after the runs: the reference (render.py at --reference-samples,
     rendered the first time and reused by --reference-exr), today's outputs
     rendered against it, and the old map exported again with today's tone
     mapping (--key, --white) so both are judged against the same image;
     tests/blender/check_renders.py's figures (spot, image over 5 x 5 and
     11 x 11 pixels, 8-bit levels).
Why a high-sample reference: check_renders.py box-filters display values, and
the tone curve is concave, so a noisy reference averages darker than its mean
(Jensen's inequality). At 128 samples that makes spot_room's indirectly lit
floor and walls read 3-5 % dark after the box filter, which counted as error
of every output (docs/BENCHMARKS.md, "A reference that is its own mean").
Benchmarks, not tests: nothing here fails on a figure.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "tests", "blender"))
import check_renders  # noqa: E402

def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def run(cmd, env=None, log=None):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    dt = time.perf_counter() - t
    if log:
        with open(log, "w") as f:
            f.write(r.stdout + r.stderr)
    if r.returncode != 0:
        sys.exit("failed (%d): %s\n%s%s" % (r.returncode, " ".join(cmd), r.stdout[-3000:], r.stderr[-3000:]))
    return dt, r


def in_all(stdout):
    m = re.search(r"wrote \S+ \((\d+) triangles, ([0-9.]+) s in all\)", stdout)
    return (int(m.group(1)), float(m.group(2))) if m else (0, float("nan"))


def report_of(out_dir, stem):
    with open(os.path.join(out_dir, stem + ".report.json")) as f:
        return json.load(f)


def figures(render_dir, label):
    ref = check_renders.load(os.path.join(render_dir, "reference.png"))
    spot = check_renders.spot_region(ref)
    f = check_renders.compare(ref, check_renders.load(os.path.join(render_dir, label + ".png")), spot)
    f["spot_pixels"] = int(spot.sum())
    return f


def main():
    old = arg("--old", None)
    if old is None or not os.path.isfile(os.path.join(old, "scripts", "blender", "export_scene.py")):
        sys.exit(__doc__)
    scenes = arg("--scenes", "spot_room,indirect_room,furnished_room").split(",")
    runs = int(arg("--runs", "2"))
    samples = arg("--samples", "128")
    ref_samples = arg("--reference-samples", "2048")
    work = os.path.abspath(arg("--work", "/tmp/lumitex-e2e"))
    lumitex = os.path.abspath(arg("--lumitex", os.path.join(REPO, "build", "lumitex")))
    new_args = arg("--new-args", "").split()
    out_json = arg("--out", os.path.join(REPO, "docs", "bench", "blender_e2e.json"))
    env = dict(os.environ, BLENDER_EXTERN_DRACO_LIBRARY_PATH=os.path.join(os.path.dirname(lumitex),
                                                                       "libextern_draco.so"))
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), "?")
    result = {"machine": "%d cores, %s" % (os.cpu_count(), cpu), "samples": int(samples),
              "reference_samples": int(ref_samples), "old": old, "new_args": new_args, "scenes": {}}
    for scene in scenes:
        d = os.path.join(work, scene)
        os.makedirs(d, exist_ok=True)
        blend = os.path.join(d, scene + ".blend")
        if not os.path.isfile(blend):
            run(["blender", "-b", "--factory-startup", "-P", os.path.join(REPO, "examples", "blender", scene + ".py"),
                 "--", blend])
        rows = {"old": [], "new": []}
        for r in range(runs):
            for which in ("old", "new"):
                script = os.path.join(old if which == "old" else REPO, "scripts", "blender", "export_scene.py")
                gltf = os.path.join(d, "%s.gltf" % which)
                extra = [] if which == "old" else new_args
                t_export, res = run(["blender", "-b", blend, "-P", script, "--", gltf, "--samples", samples] + extra,
                                    log=os.path.join(d, which + ".export.log"))
                triangles, script_s = in_all(res.stdout)
                out = os.path.join(d, "out_" + which)
                shutil.rmtree(out, ignore_errors=True)
                t_lumitex, _ = run([lumitex, "export", gltf, "-o", out, "--gzip", "--baseline", "vertex-color",
                                    "--quiet"])
                rep = report_of(out, which)
                rows[which].append({"export_s": round(t_export, 2), "script_in_all_s": script_s,
                                    "lumitex_s": round(t_lumitex, 2), "map_triangles": triangles,
                                    "texels": rep["texels"]["baked"],
                                    "written_triangles": rep["output_triangles"],
                                    "glb_bytes": os.path.getsize(os.path.join(out, which + ".glb"))})
                print("%s run %d %s: export %.1f s (script %.1f s), lumitex %.2f s, %d map triangles"
                      % (scene, r + 1, which, t_export, script_s, t_lumitex, triangles), flush=True)
        # Errors: today's outputs against the reference; the old map under today's mapping.
        ref_exr = os.path.join(d, "reference_%s.exr" % ref_samples)
        rd = os.path.join(d, "renders_new")
        shutil.rmtree(rd, ignore_errors=True)
        cmd = ["blender", "-b", blend, "-P", os.path.join(REPO, "scripts", "blender", "render.py"), "--",
               os.path.join(d, "out_new"), rd, "--stem", "new", "--lumitex", lumitex, "--samples", ref_samples]
        if os.path.isfile(ref_exr):
            cmd += ["--reference-exr", ref_exr]
        run(cmd, env=env, log=os.path.join(d, "render_new.log"))
        if not os.path.isfile(ref_exr):
            shutil.copyfile(os.path.join(rd, "reference.exr"), ref_exr)
        tm = report_of(os.path.join(d, "out_new"), "new")["tone_mapping"]
        old_tm = report_of(os.path.join(d, "out_old"), "old")["tone_mapping"]
        key = tm["scale_per_nit"] * old_tm["log_average_nits"]
        same = os.path.join(d, "out_old_same_mapping")
        shutil.rmtree(same, ignore_errors=True)
        run([lumitex, "export", os.path.join(d, "old.gltf"), "-o", same, "--formats", "gltf", "--quiet",
             "--key", repr(key), "--white", repr(tm["white_nits"])])
        rd_old = os.path.join(d, "renders_old")
        shutil.rmtree(rd_old, ignore_errors=True)
        run(["blender", "-b", blend, "-P", os.path.join(REPO, "scripts", "blender", "render.py"), "--",
             os.path.join(d, "out_new"), rd_old, "--stem", "new", "--lumitex", lumitex, "--reference-exr", ref_exr,
             "--gltf", "old=" + os.path.join(same, "old.glb")], env=env, log=os.path.join(d, "render_old.log"))
        errors = {"new": figures(rd, "gltf"), "new_vrml": figures(rd, "vrml"), "old": figures(rd_old, "old")}

        def total(row, key):
            return row[key] + row["lumitex_s"]
        ratios = [total(o, "export_s") / total(n, "export_s") for o, n in zip(rows["old"], rows["new"])]
        ratios_script = [total(o, "script_in_all_s") / total(n, "script_in_all_s")
                         for o, n in zip(rows["old"], rows["new"])]
        result["scenes"][scene] = {"runs": rows, "errors": errors, "ratio_processes": ratios,
                                   "ratio_scripts": ratios_script}
        print("%s: old/new %s (processes), %s (scripts' in all + lumitex)" %
              (scene, " ".join("%.1fx" % x for x in ratios), " ".join("%.1fx" % x for x in ratios_script)))
        for k, f in errors.items():
            print("  %-8s spot %.2f  image %.2f  11x11 %.2f" % (k, f["spot_mean_abs_error"], f["image_mean_abs_error"],
                                                              f["image_mean_abs_error_11x11"]), flush=True)
    os.makedirs(os.path.dirname(out_json), exist_ok=True)
    with open(out_json, "w") as f:
        json.dump(result, f, indent=1)
    print("| scene | old export + lumitex | new export + lumitex | old / new | spot old / new | image 5x5 old / new "
          "| 11x11 old / new | map triangles old / new | texels old / new |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scene, s in result["scenes"].items():
        o, n = s["runs"]["old"], s["runs"]["new"]
        eo, en = s["errors"]["old"], s["errors"]["new"]
        print("| %s | %s | %s | %s | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %d / %d | %d / %d |" % (
            scene, ", ".join("%.1f + %.2f s" % (r["export_s"], r["lumitex_s"]) for r in o),
            ", ".join("%.1f + %.2f s" % (r["export_s"], r["lumitex_s"]) for r in n),
            ", ".join("%.1fx" % x for x in s["ratio_processes"]),
            eo["spot_mean_abs_error"], en["spot_mean_abs_error"], eo["image_mean_abs_error"],
            en["image_mean_abs_error"], eo["image_mean_abs_error_11x11"], en["image_mean_abs_error_11x11"],
            o[-1]["map_triangles"], n[-1]["map_triangles"], o[-1]["texels"], n[-1]["texels"]))


if __name__ == "__main__":
    main()
