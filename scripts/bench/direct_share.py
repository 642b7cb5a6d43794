"""How much of a scene's baked light is direct, and where its noise is
(docs/BENCHMARKS.md, "the direct light baked apart"): random points on every
renderable mesh (20 a square metre of each face), baked by imap.bake_probes
with the whole light at --samples twice (two seeds), with no bounce (the
direct light alone) twice, and with the whole light at 8x --samples.

    blender -b SCENE.blend -P scripts/bench/direct_share.py -- [--samples 128]

Prints the bake seconds, the direct light's share of the light (mean and at
the median point) and the median relative difference between two seeds of
each. Benchmarks, not tests.
"""
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender"))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import export_scene as es  # noqa: E402
import imap  # noqa: E402
import lumitex_blender as lb  # noqa: E402


def main():
    args = lb.script_args()
    samples = int(args[args.index("--samples") + 1]) if "--samples" in args else 128
    scene = bpy.context.scene
    lb.setup_cycles(scene, samples, 0)
    scene.cycles.max_bounces, scene.cycles.diffuse_bounces, scene.cycles.glossy_bounces = 6, 4, 0
    scene.render.bake.target = 'VERTEX_COLORS'
    scene.cycles.use_auto_tile, scene.cycles.tile_size = True, es.BAKE_TILE_SIZE
    rng = np.random.default_rng(1)
    p, n, f = [], [], []
    for ob in es.renderable_meshes(scene):
        me, m = ob.data, np.array(ob.matrix_world)
        for poly in me.polygons:
            vs = [m[:3, :3] @ np.array(me.vertices[v].co) + m[:3, 3] for v in poly.vertices[:3]]
            nrm = m[:3, :3] @ np.array(poly.normal)
            area = 0.5 * np.linalg.norm(np.cross(vs[1] - vs[0], vs[2] - vs[0]))
            for _ in range(max(1, int(area * 20))):
                a, b = rng.random(2)
                if a + b > 1:
                    a, b = 1 - a, 1 - b
                p.append(vs[0] + a * (vs[1] - vs[0]) + b * (vs[2] - vs[0]))
                n.append(nrm / np.linalg.norm(nrm))
                f.append(vs)
    p, n, f = np.array(p), np.array(n), np.array(f)
    _, restore = lb.make_materials_lambertian()
    mat = bpy.data.materials.new("lumitex_probe")

    def bake(s, seed, bounces=None):
        t = time.time()
        v, _ = imap.bake_probes(p, n, f, s, seed, mat, max_bounces=bounces)
        return v @ imap.LUMA, time.time() - t
    whole, t_whole = bake(samples, 1)
    whole2, _ = bake(samples, 2)
    direct, t_direct = bake(samples, 3, bounces=0)
    direct2, _ = bake(samples, 4, bounces=0)
    ref, _ = bake(8 * samples, 5)
    restore()
    lit = ref > 1e-3 * ref.max()
    rel = lambda a, b: float(np.median(np.abs(a - b)[lit] / ref[lit]))  # noqa: E731
    print("direct_share: %d points, %d samples: whole bake %.2f s, no bounce %.2f s (%.2fx)"
          % (len(p), samples, t_whole, t_direct, t_direct / t_whole))
    print("direct_share: the direct light is %.1f %% of the light (mean), %.1f %% at the median point"
          % (100 * direct[lit].sum() / ref[lit].sum(), 100 * float(np.median(direct[lit] / ref[lit]))))
    print("direct_share: two seeds differ by %.1f %% (whole) and %.1f %% (direct) at the median point"
          % (100 * rel(whole, whole2), 100 * rel(direct, direct2)))
    lb.end_process(0)


main()
