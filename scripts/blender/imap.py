"""The adaptive illumination map: Cycles bakes illuminance at probe points, and
the meshes are refined only where the light changes beyond a tolerance and
beyond the measured noise.

Probes. A probe is a tiny triangle (PROBE_SIZE) floating PROBE_OFFSET above a
surface point, inside the surface's triangle there, facing the way the surface
does (or the other way, for a back side). All the probes of one pass are one mesh, baked with one call of
Cycles' DIFFUSE bake (DIRECT + INDIRECT, no COLOR) into a corner colour
attribute. The probe object is visible to camera rays only (a bake needs one
ray type on), so it neither shadows nor reflects: the scene is lit as it is.

Why probes and not the objects' own corners. Blender seeds a vertex-colour
bake by vertex index, so the corners at one vertex get the same random numbers
(measured: they agree to 0.03 % where two seeds differ by 11-17 %): baking a
mesh pays for every corner (about 6 per vertex) and learns one value. The three
corners of a probe are three vertices, hence three independent estimates of the
same point: a probe costs samples/3 per corner for the value of `samples`, and
their spread gives the value's standard error (two degrees of freedom) at no
extra cost. One call per pass also replaces Blender's call per object (each
one syncs the scene again).

Refinement. Each object starts from its own mesh, triangulated, with no edge
longer than max_edge. Every pass bakes the values still missing (vertices, per
face normal and side), the midpoints of the candidate edges and the centroids
of the candidate triangles, then compares each midpoint (centroid) with the
value interpolated from the edge's ends (the triangle's corners) through the
tone curve the export will use (centroids in the first pass only: a feature can
hide inside a coarse triangle, but once the mesh around it is refined the new
edges find it) (Reinhard on the scene's log-average, 8-bit
sRGB levels). An edge is split when the two differ by more than `tolerance`
levels and by more than NOISE_SIGMAS standard errors, and its halves are at
least min_edge long; a triangle whose centroid disagrees has its edges split.
The split edges' midpoints become vertices with the values already baked;
the new edges and triangles are the next pass's candidates. It stops when
nothing disagrees, at max_passes, or when the next pass would take the probes
past max_points (then only the missing vertex values are baked).

Then, optionally, more samples where the noise shows (reduce_noise, --noise-target),
and every probe is pooled into the vertex values (ObjectMap.pool): the least-squares
fit of the piecewise-linear map to the vertices, the unsplit edges' midpoints and
the centroids. Last, on the objects whose map is still noisy, the direct light
alone is baked at the vertices (bake_direct), for the filter (map_filter.py).
"""
import math
import struct
import time

import bpy
import bmesh
import numpy as np

import lumitex_blender as lb
from map_filter import LUMA  # noqa: F401  (Rec. 709 luminance weights, one definition)

PROBE_OFFSET = 2e-5     # metres above the surface (at least 100 float32 steps of the coordinates)
PROBE_SIZE = 2e-5       # metres: the probe triangle's legs
NOISE_SIGMAS = 3.0      # a difference within this many standard errors is noise
_F32 = struct.Struct("f")


class Probes:
    """Points to bake in one pass, in object space (turned into world space in
    one go per object by `world`), and what each is for."""

    def __init__(self):
        self.keys, self.owner, self.co, self.normal, self.side, self.face = [], [], [], [], [], []
        self.index = {}

    def add(self, key, owner, co, f, side):
        """A point `co` (object space) on face `f` of ObjectMap number `owner`,
        on side `side` (1 front, -1 back); the probe stays inside `f`."""
        if key in self.index:
            return
        self.index[key] = len(self.keys)
        self.keys.append(key)
        self.owner.append(owner)
        self.co.append(tuple(co))
        self.normal.append(tuple(f.normal))
        self.side.append(side)
        self.face.append(tuple(c for v in f.verts for c in v.co))

    def __len__(self):
        return len(self.keys)

    def world(self, maps):
        """(points[n, 3], normals[n, 3] (bake_probes normalises them), triangles[n, 3, 3]) in world space."""
        n = len(self.keys)
        owner = np.asarray(self.owner, dtype=np.int64)
        co = np.asarray(self.co, dtype=np.float64).reshape(n, 3)
        nrm = np.asarray(self.normal, dtype=np.float64).reshape(n, 3)
        tri = np.asarray(self.face, dtype=np.float64).reshape(n, 3, 3)
        side = np.asarray(self.side, dtype=np.float64).reshape(n, 1)
        for i in np.unique(owner):
            sel = owner == i
            m = maps[i].m
            co[sel] = co[sel] @ m[:3, :3].T + m[:3, 3]
            tri[sel] = tri[sel] @ m[:3, :3].T + m[:3, 3]
            nrm[sel] = nrm[sel] @ maps[i].normal_m.T
        return co, nrm * side, tri


def bake_probes(points, normals, faces, samples, seed, material, max_bounces=None):
    """Bakes the illuminance (lux) at each point, on the side its normal faces.
    The probe's corners lie inside the point's triangle (each PROBE_SIZE from the
    point towards the middle of the triangle's corner and centre): a probe at a
    vertex or on an edge would otherwise reach past the neighbouring face's
    plane (at a box's edge, into the box, or out of it) and rays starting on that
    plane can slip through it. `max_bounces` 0 bakes the direct light alone.
    Returns (value[n, 3], standard error[n, 3])."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
    tri = np.asarray(faces, dtype=np.float64).reshape(-1, 3, 3)
    n = len(p)
    scale = np.maximum(1.0, np.abs(p).max(axis=1, keepdims=True) / 10.0)
    target = 0.5 * tri + 0.5 * tri.mean(axis=1, keepdims=True)        # (n, 3, 3)
    d = target - p[:, None, :]
    length = np.maximum(np.linalg.norm(d, axis=2, keepdims=True), 1e-30)
    t = np.minimum(1.0, PROBE_SIZE * scale[:, :, None] / length)
    corners = p[:, None, :] + t * d + PROBE_OFFSET * scale[:, :, None] * nrm[:, None, :]
    facing = np.einsum("ij,ij->i", np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), nrm)
    flip = facing < 0           # the probe triangle must face along n
    corners[flip] = corners[flip][:, [0, 2, 1]]
    verts = corners.reshape(-1, 3)

    me = bpy.data.meshes.new("lumitex_probes")
    me.vertices.add(3 * n)
    me.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    me.loops.add(3 * n)
    me.loops.foreach_set("vertex_index", np.arange(3 * n, dtype=np.int32))
    me.polygons.add(n)
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * n, 3, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(n, 3, dtype=np.int32))
    me.update()
    me.materials.append(material)
    ob = bpy.data.objects.new("lumitex_probes", me)
    bpy.context.scene.collection.objects.link(ob)
    # Visible to camera rays only: a bake needs one ray type, and no bake ray
    # is a camera ray, so the probes neither shadow nor reflect anything.
    for attr in ("visible_diffuse", "visible_glossy", "visible_transmission", "visible_volume_scatter",
                 "visible_shadow"):
        setattr(ob, attr, False)
    ca = me.color_attributes.new("lumitex_bake", 'FLOAT_COLOR', 'CORNER')
    me.color_attributes.active_color = ca
    scene = bpy.context.scene
    old_samples, old_seed, old_bounces = scene.cycles.samples, scene.cycles.seed, scene.cycles.max_bounces
    scene.cycles.samples = max(1, int(math.ceil(samples / 3.0)))
    scene.cycles.seed = seed
    if max_bounces is not None:
        scene.cycles.max_bounces = max_bounces
    try:
        bpy.ops.object.select_all(action='DESELECT')
        ob.select_set(True)
        bpy.context.view_layer.objects.active = ob
        result = bpy.ops.object.bake(type='DIFFUSE', pass_filter={'DIRECT', 'INDIRECT'},
                                     target='VERTEX_COLORS', use_clear=True)
        if 'FINISHED' not in result:
            lb.fail("Cycles bake did not finish (%s)" % result)
        rgba = np.empty(3 * n * 4, dtype=np.float32)
        ca.data.foreach_get("color", rgba)
    finally:
        scene.cycles.samples, scene.cycles.seed, scene.cycles.max_bounces = old_samples, old_seed, old_bounces
        bpy.data.objects.remove(ob)
        bpy.data.meshes.remove(me)
    corners = rgba.reshape(n, 3, 4)[:, :, :3].astype(np.float64) * lb.LUX_PER_DIFFUSE_BAKE
    if not np.isfinite(corners).all():
        lb.fail("Cycles baked a non-finite value")
    value = np.maximum(corners.mean(axis=1), 0.0)
    sigma = corners.std(axis=1, ddof=1) / math.sqrt(3.0)
    return value, sigma


class ToneCurve:
    """Display levels (0-255, sRGB) of a luminance, by lumitex's default tone
    mapping (Reinhard et al. 2002, key 0.18 on the log-average, white at the
    maximum), from the luminances the map has so far."""

    def __init__(self, nits, weights):
        nits = np.asarray(nits, dtype=np.float64)
        weights = np.asarray(weights, dtype=np.float64)
        if len(nits) == 0 or weights.sum() <= 0:
            nits, weights = np.array([1.0]), np.array([1.0])
        self.log_average = max(math.exp(np.sum(weights * np.log(1e-4 + nits)) / weights.sum()), 1e-9)
        self.scale = 0.18 / self.log_average
        self.white = max(nits.max(), 1e-9) * self.scale

    def level(self, nits):
        """The display level of one luminance (plain floats: it is called per
        comparison, where numpy's per-call cost dominated)."""
        ls = self.scale * nits
        ld = min(ls * (1.0 + ls / (self.white * self.white)) / (1.0 + ls), 1.0)
        return 255.0 * (12.92 * ld if ld <= 0.0031308 else 1.055 * math.pow(max(ld, 0.0), 1 / 2.4) - 0.055)


def entry(value, sigma, y=None, sy=None):
    """A baked value as the map keeps it: (value, sigma, their luminances), the
    luminances computed once here rather than at every comparison (or given:
    a whole pass's, as `values @ LUMA`, which gives the same floats)."""
    return (value, sigma, float(LUMA @ value) if y is None else y, float(LUMA @ sigma) if sy is None else sy)


def vkey(v):
    """A vertex's position, exactly (bmesh's midpoint of a split edge is computed
    the same way as midpoint_key, in float32, so the two keys are equal)."""
    return (v.co.x, v.co.y, v.co.z)


def f32(x):
    """x rounded to float32."""
    return _F32.unpack(_F32.pack(x))[0]


def midpoint_key(a, b):
    """The float32 midpoint of two vertex keys, as bmesh computes a split edge's
    new vertex: (a + b) * 0.5 in float32 (a + b of two float32 values is exact
    in a Python float, or rounds where float32 rounds the same way)."""
    return (f32(a[0] + b[0]) * 0.5, f32(a[1] + b[1]) * 0.5, f32(a[2] + b[2]) * 0.5)


def nkey(f):
    n = f.normal
    return (round(n.x * 1e4), round(n.y * 1e4), round(n.z * 1e4))


def ordered(a, b):
    return (a, b) if a <= b else (b, a)


class ObjectMap:
    """One object's mesh being refined, and the values baked on it."""

    def __init__(self, ob, sides, max_edge, albedo, tolerance, detail_edge):
        self.ob = ob
        self.tolerance = tolerance          # display levels a midpoint may differ by
        self.detail_edge = detail_edge      # metres: shorter edges need a sharper change to split
        self.sides = sides                  # (1,) or (1, -1): front, back
        self.albedo = albedo                # per material index, for the tone curve
        self.m = np.array(ob.matrix_world)
        self.normal_m = np.linalg.inv(self.m[:3, :3]).T
        self.rows = [tuple(float(x) for x in row) for row in self.m[:3, :3]]   # for world_length
        self.bm = bmesh.new()
        self.bm.from_mesh(ob.data)
        bmesh.ops.triangulate(self.bm, faces=self.bm.faces[:], quad_method='BEAUTY', ngon_method='BEAUTY')
        self.coarse_refine(max_edge)
        self.bm.normal_update()
        self.bm.verts.index_update()
        self.vk = [vkey(v) for v in self.bm.verts]   # vertex keys by index (a key costs a Vector)
        self.nks = {}                       # face -> nkey, until the next split
        self.known = {}                     # (side, vkey, nkey) -> entry(value, sigma)
        self.samples = {}                   # vertex key -> samples behind it, in --samples (1 if absent)
        self.centroids = {}                 # (side, face vkeys, nkey) -> entry(value, sigma)
        self.settled = set()                # edge keys judged smooth enough
        self.cand_edges = list(self.bm.edges)
        self.cand_faces = list(self.bm.faces)
        self.unbaked = set(self.bm.faces)   # faces that may have corners with no value yet
        self.probes_baked = 0
        self.direct = {}                    # (side, vkey, nkey) -> (value, sigma) of the direct light alone
        self.splits = 0
        self.lum = None                     # luminances(), until the mesh or its values change
        self.corners = None                 # compute_luminances' table of corners, until the next split

    def nk(self, f):
        """nkey(f), kept until the mesh is split (a split changes the faces, and
        bmesh may reuse a freed face's memory for a new one)."""
        k = self.nks.get(f)
        if k is None:
            k = self.nks[f] = nkey(f)
        return k

    def ekey(self, e):
        return ordered(self.vk[e.verts[0].index], self.vk[e.verts[1].index])

    def mid(self, e):
        return midpoint_key(self.vk[e.verts[0].index], self.vk[e.verts[1].index])

    def world_length(self, e):
        a, b = e.verts[0].co, e.verts[1].co
        dx, dy, dz = a.x - b.x, a.y - b.y, a.z - b.z
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self.rows
        x = r00 * dx + r01 * dy + r02 * dz
        y = r10 * dx + r11 * dy + r12 * dz
        z = r20 * dx + r21 * dy + r22 * dz
        return math.sqrt(x * x + y * y + z * z)

    def threshold(self, length):
        """Display levels an edge of this length must disagree by to be split:
        the tolerance down to detail_edge, then growing as (detail_edge /
        length)^2. A smooth change of light disagrees a quarter as much at each
        halving of the edge, so it stops near detail_edge; a sharp one (a spot's
        rim, a shadow's edge) keeps disagreeing and is followed down to min_edge."""
        return self.tolerance * max(1.0, (self.detail_edge / max(length, 1e-12)) ** 2)

    def coarse_refine(self, max_edge):
        for _ in range(64):
            long_edges = [e for e in self.bm.edges if self.world_length(e) > max_edge]
            if not long_edges:
                break
            bmesh.ops.subdivide_edges(self.bm, edges=long_edges, cuts=1, use_grid_fill=True)
            bmesh.ops.triangulate(self.bm, faces=[f for f in self.bm.faces if len(f.verts) > 3],
                                  quad_method='BEAUTY', ngon_method='BEAUTY')

    def request_missing(self, probes, tag):
        """Every corner value still missing, in the mesh's face order. Only the
        faces a split made can lack one, so the others are skipped (and a face
        whose corners all have values leaves the set)."""
        unbaked = self.unbaked
        done = []
        for f in self.bm.faces:
            if f not in unbaked:
                continue
            nk = self.nk(f)
            missing = False
            for v in f.verts:
                for s in self.sides:
                    key = (s, self.vk[v.index], nk)
                    if key not in self.known:
                        probes.add((tag, "v", key), tag, v.co, f, s)
                        missing = True
            if not missing:
                done.append(f)
        unbaked.difference_update(done)

    def ends_differ(self, tone, e, levels):
        """Whether the display levels at an edge's two ends differ by more than
        `levels` (and beyond the noise), on any face and side."""
        a, b = self.vk[e.verts[0].index], self.vk[e.verts[1].index]
        for f in e.link_faces:
            nk = self.nk(f)
            for s in self.sides:
                va, vb = self.known.get((s, a, nk)), self.known.get((s, b, nk))
                if va is not None and vb is not None and self.disagreement(tone, f, va, [vb], 1.0) > levels:
                    return True
        return False

    def request_candidates(self, probes, tag, min_edge, tone):
        for e in self.cand_edges:
            if not e.is_valid or self.ekey(e) in self.settled:
                continue
            length = self.world_length(e)
            # Shorter than detail_edge, an edge is worth a probe only across a
            # sharp change: where the light steps between its ends, the midpoint
            # misses the interpolation by half the step, so ends within twice the
            # threshold cannot split (and a smooth change's midpoint misses by less).
            if length < 2 * min_edge or (length < self.detail_edge and (
                    tone is None or not self.ends_differ(tone, e, 2.0 * self.threshold(length)))):
                self.settled.add(self.ekey(e))
                continue
            mk = self.mid(e)
            for f in e.link_faces:
                for s in self.sides:
                    key = (s, mk, self.nk(f))
                    if key not in self.known:
                        probes.add((tag, "v", key), tag, mk, f, s)
        for f in self.cand_faces:
            if not f.is_valid:
                continue
            c = [sum(v.co[j] for v in f.verts) / len(f.verts) for j in range(3)]
            ck = tuple(sorted(self.vk[v.index] for v in f.verts))
            for s in self.sides:
                key = (s, ck, self.nk(f))
                if key not in self.centroids:
                    probes.add((tag, "c", key), tag, c, f, s)

    def store(self, kind, key, value, sigma, y=None, sy=None):
        (self.known if kind == "v" else self.centroids)[key] = entry(value, sigma, y, sy)
        self.probes_baked += 1
        self.lum = None

    def used_keys(self):
        """The (side, vertex, normal) keys the refined mesh's corners use."""
        out = set()
        for f in self.bm.faces:
            nk = self.nk(f)
            for v in f.verts:
                for s in self.sides:
                    out.add((s, self.vk[v.index], nk))
        return out

    def key_points(self):
        """{(vertex, normal) key: (albedo / pi, a face, the vertex)}: where to put
        a probe for each value group of the refined mesh."""
        out = {}
        for f in self.bm.faces:
            nk = self.nk(f)
            for v in f.verts:
                out[(self.vk[v.index], nk)] = (self.face_albedo(f) / math.pi, f, v)
        return out

    def add_samples(self, key, value, sigma, weight):
        """Combines a vertex's value with `weight` times as many samples more."""
        v0, s0 = self.known[key][:2]
        n0 = self.samples.get(key, 1.0)
        w0 = n0 / (n0 + weight)
        w1 = weight / (n0 + weight)
        self.known[key] = entry(w0 * v0 + w1 * value, np.sqrt((w0 * s0) ** 2 + (w1 * sigma) ** 2))
        self.samples[key] = n0 + weight
        self.lum = None

    def pool(self, apply):
        """Every probe that still describes the final mesh counts: the midpoint of an
        edge that was not split estimates the mean of its ends, a centroid the mean
        of its triangle's corners. The vertex values are the least-squares fit of
        the piecewise-linear map to all of them (weights: samples), which is the
        map closest to the light there, not only at its vertices, and averages the
        neighbouring probes' noise in (the median vertex gains 2-2.25x its samples
        on the example rooms). A vertex whose value has no
        noise to speak of (standard error under 1e-3 of it: a direct light's
        shadow-free bake) keeps its own value. Returns {key: gain}, the factor by
        which the fit multiplies the samples behind each vertex; with `apply`,
        the values and standard errors (divided by sqrt(gain)) are replaced."""
        keys = sorted(self.used_keys())
        index = {k: i for i, k in enumerate(keys)}
        p = np.array([self.known[k][0] for k in keys], dtype=np.float64).reshape(-1, 3)
        sig = np.array([self.known[k][1] for k in keys], dtype=np.float64).reshape(-1, 3)
        n = np.array([self.samples.get(k, 1.0) for k in keys])
        free = (sig @ LUMA) > 1e-3 * (p @ LUMA)
        obs_idx, obs_val = [], []
        seen = set()
        for e in self.bm.edges:
            mk = self.mid(e)
            for f in e.link_faces:
                nk = self.nk(f)
                for s in self.sides:
                    m = self.known.get((s, mk, nk))
                    a = index.get((s, self.vk[e.verts[0].index], nk))
                    b = index.get((s, self.vk[e.verts[1].index], nk))
                    if m is None or a is None or b is None or (s, mk, nk) in seen:
                        continue
                    seen.add((s, mk, nk))
                    obs_idx.append((a, b, -1))
                    obs_val.append(m[0])
        for f in self.bm.faces:
            ck = tuple(sorted(self.vk[v.index] for v in f.verts))
            nk = self.nk(f)
            for s in self.sides:
                c = self.centroids.get((s, ck, nk))
                ids = [index.get((s, self.vk[v.index], nk)) for v in f.verts]
                if c is not None and None not in ids and len(ids) == 3:
                    obs_idx.append(tuple(ids))
                    obs_val.append(c[0])
        if not obs_idx:
            return {k: 1.0 for k in keys}
        idx = np.array(obs_idx)
        val = np.array(obs_val, dtype=np.float64).reshape(-1, 3)
        k = np.where(idx[:, 2] < 0, 2.0, 3.0)          # corners averaged by the observation
        c = 1.0 / k
        idx = np.where(idx < 0, idx[:, :1], idx)         # a midpoint's third slot repeats a, weight 0
        use = np.stack([np.ones(len(idx)), np.ones(len(idx)), (k == 3).astype(float)], axis=1)
        count = len(keys)

        def scatter(w):  # sum of w[:, j, ...] into the vertices idx[:, j], for j = 0, 1, 2
            flat = idx.ravel()
            if w.ndim == 2:
                return np.bincount(flat, weights=w.ravel(), minlength=count)
            return np.stack([np.bincount(flat, weights=w[:, :, ch].ravel(), minlength=count) for ch in range(3)],
                            axis=1)

        wc = use * c[:, None]                            # (obs, 3): each corner's weight times c
        diag = n + scatter(wc * c[:, None])
        gain = np.where(free, diag / n, 1.0)
        if not apply:
            return {key: float(gain[i]) for i, key in enumerate(keys)}
        x = p.copy()
        for _ in range(40):                              # Jacobi; diagonally dominant, so it converges
            pred = (x[idx] * use[:, :, None]).sum(axis=1) * c[:, None]   # each observation's prediction
            # For each corner: c x (m - the prediction without this corner).
            other = pred[:, None, :] - c[:, None, None] * x[idx]
            rhs = n[:, None] * p + scatter(wc[:, :, None] * (val[:, None, :] - other))
            x = np.where(free[:, None], rhs / diag[:, None], p)
        for i, key in enumerate(keys):
            self.known[key] = entry(np.maximum(x[i], 0.0), sig[i] / math.sqrt(gain[i]))
        self.lum = None
        return {key: float(gain[i]) for i, key in enumerate(keys)}

    def face_albedo(self, f):
        return self.albedo[f.material_index] if f.material_index < len(self.albedo) else 1.0

    def luminances(self):
        """(nits, area) of the front-side corners, for the tone curve's key."""
        if self.lum is None:
            self.lum = self.compute_luminances()
        return self.lum

    def compute_luminances(self):
        if self.corners is None:    # each front corner's key, a third of its face's area, its albedo
            keys, area, albedo = [], [], []
            for f in self.bm.faces:
                nk = self.nk(f)
                a = f.calc_area() / 3.0
                k = self.face_albedo(f)
                for v in f.verts:
                    keys.append((1, self.vk[v.index], nk))
                    area.append(a)
                    albedo.append(k)
            self.corners = (keys, np.asarray(area), np.asarray(albedo))
        keys, area, albedo = self.corners
        known = self.known
        have, ys = [], []
        for n, key in enumerate(keys):
            got = known.get(key)
            if got is not None:
                have.append(n)
                ys.append(got[2])  # the value's luminance, kept with it (entry)
        if not ys:
            return np.zeros(0), np.zeros(0)
        have = np.asarray(have, dtype=np.int64)
        return albedo[have] * np.asarray(ys) / math.pi, area[have]

    def disagreement(self, tone, f, measured, corners, weight):
        """The display levels by which a baked value differs from the value
        interpolated from `corners` (a list of entries); 0 within the noise."""
        y = measured[2]
        yi = sum(c[2] for c in corners) * weight
        var = measured[3] ** 2 + sum(c[3] ** 2 for c in corners) * weight * weight
        if abs(y - yi) <= NOISE_SIGMAS * math.sqrt(var):
            return 0.0
        k = self.face_albedo(f) / math.pi
        return abs(tone.level(k * y) - tone.level(k * yi))

    def decide(self, tone, min_edge):
        """Marks the candidate edges to split; returns them (in a fixed order)."""
        to_split = {}
        for e in self.cand_edges:
            if not e.is_valid or self.ekey(e) in self.settled:
                continue
            mk = self.mid(e)
            delta = 0.0
            for f in e.link_faces:
                nk = self.nk(f)
                for s in self.sides:
                    m = self.known.get((s, mk, nk))
                    a = self.known.get((s, self.vk[e.verts[0].index], nk))
                    b = self.known.get((s, self.vk[e.verts[1].index], nk))
                    if m is not None and a is not None and b is not None:
                        delta = max(delta, self.disagreement(tone, f, m, [a, b], 0.5))
            if delta > self.threshold(self.world_length(e)):
                to_split[e] = None
            else:
                self.settled.add(self.ekey(e))
        for f in self.cand_faces:
            if not f.is_valid:
                continue
            ck = tuple(sorted(self.vk[v.index] for v in f.verts))
            nk = self.nk(f)
            for s in self.sides:
                c = self.centroids.get((s, ck, nk))
                corners = [self.known.get((s, self.vk[v.index], nk)) for v in f.verts]
                if c is None or any(x is None for x in corners):
                    continue
                delta = self.disagreement(tone, f, c, corners, 1.0 / len(corners))
                if delta > self.threshold(max(self.world_length(e) for e in f.edges)):
                    for e in f.edges:
                        if self.world_length(e) >= 2 * min_edge:
                            to_split[e] = None
                    break
        return list(to_split)

    def longest_edge_closure(self, edges):
        """The edges to split so every triangle that loses an edge loses its longest
        one too (Rivara's longest-edge bisection): halving a short edge alone would
        leave ever thinner triangles, and a thin triangle's gradient is steep for
        no reason in the light (lumitex's density rule would buy texels for it).
        The new vertices on these extra edges are baked in the next pass."""
        marked = dict.fromkeys(edges)      # ordered, so every run splits alike
        stack = list(edges)
        while stack:
            e = stack.pop()
            for f in e.link_faces:
                longest = max(f.edges, key=self.world_length)
                if longest not in marked:
                    marked[longest] = None
                    stack.append(longest)
        return list(marked)

    def split(self, edges):
        edges = self.longest_edge_closure(edges)
        self.nks = {}
        before = len(self.bm.verts)
        bmesh.ops.subdivide_edges(self.bm, edges=edges, cuts=1, use_grid_fill=True)
        bmesh.ops.triangulate(self.bm, faces=[f for f in self.bm.faces if len(f.verts) > 3],
                              quad_method='BEAUTY', ngon_method='BEAUTY')
        self.bm.normal_update()
        self.bm.verts.ensure_lookup_table()
        self.bm.verts.index_update()
        new_verts = self.bm.verts[before:]
        self.vk.extend(vkey(v) for v in new_verts)
        # Every face a split made or changed has a new vertex; freed faces leave
        # the set (bmesh may reuse their memory for new ones).
        self.unbaked = {f for f in self.unbaked if f.is_valid}
        self.unbaked.update(f for v in new_verts for f in v.link_faces)
        self.lum = None
        self.corners = None
        edges_next = {}     # insertion-ordered: the same probes in the same order every run
        for v in new_verts:
            for f in v.link_faces:
                for e in f.edges:
                    if self.ekey(e) not in self.settled:
                        edges_next[e] = True
        # Centroids only in the first pass: a light feature can hide inside a
        # coarse triangle, but once the mesh is refined around it the new
        # triangles' edges find it (and a centroid costs as much as a midpoint).
        self.cand_faces = []
        self.cand_edges = list(edges_next)
        self.splits += len(edges)
        return len(new_verts)


_IMAGE_ALBEDO = {}     # image name -> image_albedo, once a run


def image_albedo(image):
    """The mean linear luminance of an image's pixels (Blender gives a byte
    image's pixels as stored, sRGB-encoded; a float image's as linear)."""
    cache = _IMAGE_ALBEDO
    if image.name not in cache:
        w, h = image.size[0], image.size[1]
        if w * h == 0 or image.channels < 3:
            cache[image.name] = 1.0
        else:
            px = np.empty(w * h * image.channels, dtype=np.float32)
            image.pixels.foreach_get(px)
            rgb = px.reshape(-1, image.channels)[:, :3].astype(np.float64)
            if not image.is_float and image.colorspace_settings.name == 'sRGB':
                rgb = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
            cache[image.name] = float((rgb @ LUMA).mean())
    return cache[image.name]


def material_albedo(ob):
    """Per material slot, what scales the illuminance into luminance for the
    tone curve: the base colour's luminance (an image's mean linear luminance
    where an Image Texture drives it, 1 where anything else does) times the
    larger of kd and ktd (a side's illuminance shows through either). The
    tolerance is in display levels, so an albedo too high judges a textured
    floor's spot in the tone curve's flat top and leaves it coarse."""
    out = []
    for slot in ob.material_slots:
        node = lb.principled_node(slot.material)
        kd, ktd = lb.material_kd_ktd(slot.material)
        if node is None:
            out.append(1.0)
            continue
        base = node.inputs["Base Color"]
        if not base.is_linked:
            c = float(LUMA @ np.array(base.default_value[:3]))
        else:
            src = base.links[0].from_node
            c = image_albedo(src.image) if src.type == 'TEX_IMAGE' and src.image is not None else 1.0
        out.append(c * max(kd, ktd))
    return out or [1.0]


def scene_tone_curve(maps):
    """The tone curve of the map so far: every object's front-side corners."""
    parts = [om.luminances() for om in maps]
    return ToneCurve(np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))


def build(objects, back_names, opts):
    """Refines and bakes every object; returns ({name: ObjectMap}, stats)."""
    t0 = time.time()
    probe_mat = bpy.data.materials.new("lumitex_probe")
    maps = []
    for ob in objects:
        om = ObjectMap(ob, (1, -1) if ob.name in back_names else (1,), opts["max_edge"], material_albedo(ob),
                       opts["tolerance"], opts["detail_edge"])
        maps.append(om)
    lb.log("coarse meshes: %d triangles (max edge %.3g m)" % (sum(len(om.bm.faces) for om in maps), opts["max_edge"]))
    passes = []
    total = 0
    refining = opts["max_passes"] > 0   # 0: the coarse mesh's values only
    tone = None                         # the tone curve of the map so far (none before the first bake)
    for pass_index in range(opts["max_passes"] + 2):
        probes = Probes()
        for i, om in enumerate(maps):
            om.request_missing(probes, i)
        missing = len(probes)
        if refining:
            for i, om in enumerate(maps):
                om.request_candidates(probes, i, opts["min_edge"], tone)
            if total + len(probes) > opts["max_points"]:
                lb.log("point budget (--max-points %d) reached: refinement stops" % opts["max_points"])
                refining = False
                probes = Probes()
                for i, om in enumerate(maps):
                    om.request_missing(probes, i)
        if len(probes) == 0:
            break
        t = time.time()
        value, sigma = bake_probes(*probes.world(maps), opts["samples"], 1 + pass_index + 1000 * opts["seed"],
                                   probe_mat)
        dt = time.time() - t
        ys, sys_ = (value @ LUMA).tolist(), (sigma @ LUMA).tolist()
        for (i, kind, key), v, s, y, sy in zip(probes.keys, value, sigma, ys, sys_):
            maps[i].store(kind, key, v, s, y, sy)
        total += len(probes)
        if not refining:
            passes.append({"points": len(probes), "missing": missing, "split": 0, "bake_s": round(dt, 2)})
            lb.log("pass %d: %d points baked in %.1f s (vertex values only)" % (pass_index, len(probes), dt))
            break
        tone = scene_tone_curve(maps)
        split = 0
        for om in maps:
            edges = om.decide(tone, opts["min_edge"])
            if edges:
                split += om.split(edges)
        passes.append({"points": len(probes), "missing": missing, "split": split, "bake_s": round(dt, 2)})
        lb.log("pass %d: %d points baked in %.1f s (%d vertex values, the rest midpoints and centroids); "
               "%d new vertices" % (pass_index, len(probes), dt, missing, split))
        if split == 0 or pass_index + 1 >= opts["max_passes"]:
            refining = False  # one more pass bakes the new vertices' missing values, if any
    noise = reduce_noise(maps, opts, probe_mat, len(passes) + 1 + 1000 * opts["seed"])
    total += noise["points"]
    gains = []
    for om in maps:
        gains += om.pool(apply=True).values()
    median_gain = float(np.median(gains)) if gains else 1.0
    lb.log("probes pooled: the median vertex now stands on %.2fx its own samples" % median_gain)
    direct = bake_direct(maps, opts, probe_mat, len(passes) + 2 + 1000 * opts["seed"])
    total += direct["points"]
    bpy.data.materials.remove(probe_mat)
    stats = {"passes": passes, "noise_passes": noise["passes"], "direct": direct, "points_baked": total,
             "median_pooling_gain": round(median_gain, 3),
             "seconds": round(time.time() - t0, 2),
             "objects": {om.ob.name: {"triangles": len(om.bm.faces), "points_baked": om.probes_baked,
                                      "sides": len(om.sides)} for om in maps}}
    return maps, stats


NOISE_FACTORS = (1, 2, 3, 5, 8, 15)   # extra samples, in multiples of --samples, a vertex may get


def reduce_noise(maps, opts, material, seed):
    """More samples where the measured noise shows: every vertex whose standard
    error, through the tone curve, exceeds --noise-target display levels is baked
    again with 1, 2, 3, 5, 8 or 15 times as many samples more (the fewest that bring
    it under the target by the 1/sqrt(samples) law; one bake call each), and the
    estimates are combined by their samples.
    Vertices are few where the light is smooth, so their noise is what shows there
    (an illumination map's vertex stands for a whole triangle fan), and this is
    where samples are cheapest. Returns what it baked."""
    target = opts["noise_target"]
    done = {"passes": [], "points": 0}
    if target <= 0:
        return done
    tone = scene_tone_curve(maps)
    wanted = {f: Probes() for f in NOISE_FACTORS}
    for i, om in enumerate(maps):
        gain = om.pool(apply=False)
        k_of = om.key_points()
        for key in sorted(om.used_keys()):
            _, _, y, sy = om.known[key]
            k, f, v = k_of[key[1:]]
            sy /= math.sqrt(gain[key])
            err = abs(tone.level(k * (y + sy)) - tone.level(k * y))
            if err <= target:
                continue
            need = ((err / target) ** 2 - 1.0) * gain[key]   # in the vertex's own samples
            factor = next((x for x in NOISE_FACTORS if x >= need), NOISE_FACTORS[-1])
            wanted[factor].add((i, key), i, v.co, f, key[0])
    for factor, probes in wanted.items():
        if len(probes) == 0:
            continue
        t = time.time()
        value, sigma = bake_probes(*probes.world(maps), opts["samples"] * factor,
                                   seed + factor, material)
        for (i, key), v, s in zip(probes.keys, value, sigma):
            maps[i].add_samples(key, v, s, float(factor))
            maps[i].probes_baked += 1
        dt = time.time() - t
        done["passes"].append({"points": len(probes), "samples": opts["samples"] * factor, "bake_s": round(dt, 2)})
        done["points"] += len(probes)
        lb.log("noise: %d vertices above %.3g levels baked again with %d samples in %.1f s"
               % (len(probes), target, opts["samples"] * factor, dt))
    return done


DIRECT_SAMPLES = 1.0        # the direct light's samples, in multiples of --samples
DIRECT_WHERE_NOISE = 0.10   # an object's side whose median relative standard error (luminance, after
                            # pooling) is above this gets the direct light baked apart


def bake_direct(maps, opts, material, seed):
    """The direct light alone (Cycles with no bounce: the lights and emitters
    seen from the point) at every value group of the objects' sides whose map
    is still noisy, so that export_scene.py filters the indirect light, where
    the noise is, apart from the direct light, where the sharp features are
    (map_filter.filter_direct_and_indirect). On furnished_room at 128 samples
    the direct light's two seeds differ by 0.7 % at the median point where the
    whole bake's differ by 29 %, and a sample costs 0.3x the whole bake's.
    Measured there (image error over 11 x 11 pixels): 2.26 without, 2.02 with
    the direct light at 1x --samples, 1.93 at 2x and 4x, 2.41 at 0.25x (that
    one on every object).
    spot_room's map (4-8.5 % an object) would gain 1.28 -> 1.24 for a direct
    bake of all its values, so quiet objects are left out. Returns what it
    baked."""
    probes = Probes()
    names = []
    for i, om in enumerate(maps):
        k_of = om.key_points()
        keys = sorted(om.used_keys())
        for side in om.sides:
            rel = [om.known[k][3] / om.known[k][2] for k in keys if k[0] == side and om.known[k][2] > 0]
            median = float(np.median(rel)) if rel else 0.0
            if median <= DIRECT_WHERE_NOISE:
                continue
            names.append("%s%s (%.0f %%)" % (om.ob.name, "" if side == 1 else " back", 100 * median))
            for key in keys:
                if key[0] == side:
                    _, f, v = k_of[key[1:]]
                    probes.add((i, key), i, v.co, f, side)
    if len(probes) == 0:
        lb.log("direct light: not baked apart (no object's map has a median standard error above %g %%)"
               % (100 * DIRECT_WHERE_NOISE))
        return {"points": 0, "samples": 0, "bake_s": 0.0}
    samples = max(3, int(round(opts["samples"] * DIRECT_SAMPLES)))
    t = time.time()
    value, sigma = bake_probes(*probes.world(maps), samples, seed, material, max_bounces=0)
    dt = time.time() - t
    for (i, key), v, s in zip(probes.keys, value, sigma):
        maps[i].direct[key] = (v, s)
    lb.log("direct light: %d vertex values baked with no bounce, %d samples, in %.1f s, on the noisiest maps "
           "(median standard error): %s" % (len(probes), samples, dt, ", ".join(names)))
    return {"points": len(probes), "samples": samples, "bake_s": round(dt, 2), "objects": names}


def finish(om):
    """Writes the refined mesh into the object (flat faces: a corner's
    illuminance belongs to the face it is on) and returns, per corner, its key
    (position, face normal) and, per side, {key: (value, sigma)}."""
    for f in om.bm.faces:
        f.smooth = False
    key_of = []
    for f in om.bm.faces:             # to_mesh keeps this order of faces and corners
        nk = om.nk(f)
        for v in f.verts:
            key_of.append((om.vk[v.index], nk))
    per_side, direct = {}, {}
    for s in om.sides:
        got, d = {}, {}
        for k in key_of:
            if k not in got:
                x = om.known.get((s,) + k)
                if x is None:
                    lb.fail("internal error: object %s has a corner with no baked value" % om.ob.name)
                got[k] = x
                d[k] = om.direct.get((s,) + k)
        per_side[s] = got
        direct[s] = d
    om.bm.to_mesh(om.ob.data)
    om.ob.data.update()
    om.bm.free()
    return key_of, per_side, direct
