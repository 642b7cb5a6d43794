#!/usr/bin/python3
"""Variants of the Blender export on one scene, judged under one tone mapping
against one high-sample reference: the "speed against error" tables of
docs/BENCHMARKS.md.

    /usr/bin/python3 scripts/bench/blender_variants.py SCENE_DIR REFERENCE.exr \\
        NAME=[SCRIPTS_DIR:]ARGS... [--lumitex build/lumitex]

SCENE_DIR holds SCENE.blend (scripts/bench/blender_e2e.py's work folders do:
/tmp/lumitex-e2e/spot_room/spot_room.blend and its reference_2048.exr). Each
variant is NAME=ARGS (export_scene.py's options after --samples 128, e.g.
"me075=--max-edge 0.75") or NAME=SCRIPTS_DIR:ARGS, a copy of scripts/ with a
change in it (e.g. a constant edited in imap.py). For each, in order:
export_scene.py, then `lumitex export --formats gltf` with the first variant's
tone mapping (its --key and --white, from its report), so every variant is
shown the same way. Then render.py renders all of them against the reference
once, and tests/blender/check_renders.py's figures are printed per variant:
the map's own seconds and points, spot error, image error over 5 x 5 and
11 x 11 pixels (8-bit levels, glTF). One run each: the times carry the VM's
spread. Benchmarks, not tests: nothing here fails on a figure.
"""
import json
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_e2e as e2e  # noqa: E402  (run, report_of, figures, REPO)


def map_stats(gltf):
    """The map's own seconds and points baked; NaN and 0 for an export that
    does not record them (the uniform map before the adaptive one)."""
    with open(gltf) as f:
        m = json.load(f)["asset"].get("extras", {}).get("lumitex", {}).get("map")
    return (m["seconds"], m["points_baked"]) if m else (float("nan"), 0)


def main():
    args = sys.argv[1:]
    lumitex = os.path.join(e2e.REPO, "build", "lumitex")
    if "--lumitex" in args:
        i = args.index("--lumitex")
        lumitex = args[i + 1]
        del args[i:i + 2]
    if len(args) < 3 or not all("=" in a for a in args[2:]):
        sys.exit(__doc__)
    scene_dir, reference = os.path.abspath(args[0]), os.path.abspath(args[1])
    lumitex = os.path.abspath(lumitex)
    blends = [n for n in os.listdir(scene_dir) if n.endswith(".blend")]
    if len(blends) != 1 or not os.path.isfile(reference):
        sys.exit("%s must hold one .blend, and %s must exist" % (scene_dir, reference))
    blend = os.path.join(scene_dir, blends[0])
    work = os.path.join(scene_dir, "variants")
    os.makedirs(work, exist_ok=True)
    names, key_white = [], None
    for spec in args[2:]:
        name, rest = spec.split("=", 1)
        scripts = os.path.join(e2e.REPO, "scripts")
        if ":" in rest.split(" ", 1)[0]:
            scripts, rest = rest.split(":", 1)
        gltf = os.path.join(work, name + ".gltf")
        e2e.run(["blender", "-b", blend, "-P", os.path.join(os.path.abspath(scripts), "blender", "export_scene.py"),
                 "--", gltf, "--samples", "128"] + rest.split(), log=os.path.join(work, name + ".export.log"))
        out = os.path.join(work, "out_" + name)
        shutil.rmtree(out, ignore_errors=True)
        cmd = [lumitex, "export", gltf, "-o", out, "--formats", "gltf", "--quiet"]
        if key_white is None:
            e2e.run(cmd)
            tm = e2e.report_of(out, name)["tone_mapping"]
            key_white = (tm["scale_per_nit"], tm["white_nits"])
        else:
            probe = out + "_own"
            shutil.rmtree(probe, ignore_errors=True)
            e2e.run(cmd[:4] + [probe] + cmd[5:])
            own = e2e.report_of(probe, name)["tone_mapping"]
            shutil.rmtree(probe)
            e2e.run(cmd + ["--key", repr(key_white[0] * own["log_average_nits"]), "--white", repr(key_white[1])])
        names.append(name)
        print("exported %s" % name, flush=True)
    renders = os.path.join(work, "renders")
    shutil.rmtree(renders, ignore_errors=True)
    env = dict(os.environ, BLENDER_EXTERN_DRACO_LIBRARY_PATH=os.path.join(os.path.dirname(lumitex),
                                                                       "libextern_draco.so"))
    cmd = ["blender", "-b", blend, "-P", os.path.join(e2e.REPO, "scripts", "blender", "render.py"), "--",
           os.path.join(work, "out_" + names[0]), renders, "--stem", names[0], "--lumitex", lumitex,
           "--reference-exr", reference]
    for n in names:
        cmd += ["--gltf", "%s=%s" % (n, os.path.join(work, "out_" + n, n + ".glb"))]
    e2e.run(cmd, env=env, log=os.path.join(work, "render.log"))
    print("| variant | map s | points | spot | image 5 x 5 | 11 x 11 |")
    print("|---|---|---|---|---|---|")
    for n in names:
        seconds, points = map_stats(os.path.join(work, n + ".gltf"))
        f = e2e.figures(renders, n)
        print("| %s | %.2f | %d | %.2f | %.2f | %.2f |" % (n, seconds, points, f["spot_mean_abs_error"],
                                                          f["image_mean_abs_error"], f["image_mean_abs_error_11x11"]))


if __name__ == "__main__":
    main()
