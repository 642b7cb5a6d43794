"""Cycles throughput on one scene: a render from its camera against the two ways
of baking an illumination map, in samples per second on this machine.

    blender -b SCENE.blend -P scripts/bench/cycles_throughput.py -- [--samples N] [--max-edge M] [--probes N]

- render: the scene's camera at 320 x 240, N samples: pixels x samples / seconds;
- mesh bake (export_scene.py before the probes): every mesh refined to --max-edge
  and baked into its corners in one operator call (Blender bakes selected
  objects one after the other); corners x samples / seconds, and the same per
  vertex (Blender seeds a vertex-colour bake by vertex index, so the corners at
  one vertex repeat one estimate);
- probe bake (scripts/blender/imap.py): --probes points on the meshes' faces, one
  call; corners x samples / seconds (each probe's three corners are independent);
- the fixed cost of one call (1 sample, 1 probe).
Prints one JSON object.
"""
import json
import os
import sys
import time

import bpy
import bmesh
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "blender"))
import imap  # noqa: E402
import lumitex_blender as lb  # noqa: E402


def main():
    args = lb.script_args()
    opts = {"samples": 64, "max_edge": 0.1, "probes": 20000}
    for i in range(0, len(args), 2):
        key = args[i][2:].replace("-", "_")
        opts[key] = type(opts[key])(args[i + 1])
    scene = bpy.context.scene
    lb.setup_cycles(scene, opts["samples"])
    scene.cycles.diffuse_bounces = 4
    scene.cycles.max_bounces = 6
    scene.cycles.glossy_bounces = 0
    scene.render.bake.target = 'VERTEX_COLORS'
    lb.make_materials_lambertian()
    out = {"scene": os.path.basename(bpy.data.filepath), "samples": opts["samples"], "threads": os.cpu_count()}

    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 320, 240, 100
    scene.render.filepath = "/tmp/lumitex_throughput_render.png"
    t = time.perf_counter()
    bpy.ops.render.render(write_still=False)
    dt = time.perf_counter() - t
    out["render"] = {"seconds": round(dt, 2), "msamples_per_s": round(320 * 240 * opts["samples"] / dt / 1e6, 3)}

    objects = [ob for ob in scene.objects if ob.type == 'MESH' and not ob.hide_render]
    rng = np.random.default_rng(1)
    points, normals, faces = [], [], []
    for ob in objects:
        m = np.array(ob.matrix_world)
        me = ob.data
        for poly in me.polygons:
            tri = [m[:3, :3] @ np.array(me.vertices[poly.vertices[k]].co) + m[:3, 3] for k in range(3)]
            n = np.linalg.inv(m[:3, :3]).T @ np.array(poly.normal)
            points.append(sum(tri) / 3.0)
            normals.append(n)
            faces.append(tri)
    # Spread over the faces (area-weighted, random barycentric points), as an
    # illumination map's probes are: piled-up probes would slow the BVH.
    area = np.array([np.linalg.norm(np.cross(f[1] - f[0], f[2] - f[0])) for f in faces])
    pick = rng.choice(len(faces), opts["probes"], p=area / area.sum())
    b = rng.random((opts["probes"], 2))
    b = np.where(b.sum(axis=1, keepdims=True) > 1, 1 - b, b)
    probe_points = [faces[i][0] + b[k, 0] * (faces[i][1] - faces[i][0]) + b[k, 1] * (faces[i][2] - faces[i][0])
                    for k, i in enumerate(pick)]
    mat = bpy.data.materials.new("probe")
    t = time.perf_counter()
    imap.bake_probes(probe_points, [normals[i] for i in pick], [faces[i] for i in pick], 3 * opts["samples"], 1, mat)
    dt = time.perf_counter() - t
    out["probe_bake"] = {"probes": opts["probes"], "seconds": round(dt, 2),
                         "msamples_per_s": round(3 * opts["probes"] * opts["samples"] / dt / 1e6, 3)}
    t = time.perf_counter()
    imap.bake_probes(points[:1], normals[:1], faces[:1], 1, 1, mat)
    out["probe_call_fixed_s"] = round(time.perf_counter() - t, 3)

    corners = vertices = 0
    for ob in objects:
        bm = bmesh.new()
        bm.from_mesh(ob.data)
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
        for _ in range(64):
            long_edges = [e for e in bm.edges if (ob.matrix_world @ e.verts[0].co - ob.matrix_world @ e.verts[1].co).length
                          > opts["max_edge"]]
            if not long_edges:
                break
            bmesh.ops.subdivide_edges(bm, edges=long_edges, cuts=1, use_grid_fill=True)
            bmesh.ops.triangulate(bm, faces=bm.faces[:])
        bm.to_mesh(ob.data)
        bm.free()
        ob.data.update()
        corners += len(ob.data.loops)
        vertices += len(ob.data.vertices)
        ca = ob.data.color_attributes.new("b", 'FLOAT_COLOR', 'CORNER')
        ob.data.color_attributes.active_color = ca
    bpy.ops.object.select_all(action='DESELECT')
    for ob in objects:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]
    for samples, key in ((opts["samples"], "mesh_bake"), (1, "mesh_bake_1_sample")):
        scene.cycles.samples = samples
        t = time.perf_counter()
        bpy.ops.object.bake(type='DIFFUSE', pass_filter={'DIRECT', 'INDIRECT'}, target='VERTEX_COLORS', use_clear=True)
        dt = time.perf_counter() - t
        out[key] = {"objects": len(objects), "corners": corners, "vertices": vertices, "seconds": round(dt, 2),
                    "msamples_per_s_corners": round(corners * samples / dt / 1e6, 3),
                    "msamples_per_s_vertices": round(vertices * samples / dt / 1e6, 3)}
    print("THROUGHPUT " + json.dumps(out))


main()
