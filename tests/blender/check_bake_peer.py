#!/usr/bin/python3
"""Checks Blender's bake of lumitex's atlases against lumitex's own, both
measured by `lumitex measure` against the exact display value:
    check_bake_peer.py MEASURE_LUMITEX.json MEASURE_BLENDER.json
A wrong formula, side, uv flip or tone mapping in the peer shows as tens of
levels; the two bakes differ only where a texel centre meets a chart edge."""
import json
import sys

lt, bl = (json.load(open(p))["outputs"]["gltf"] for p in sys.argv[1:3])
print("lumitex: mean %.2f p99 %.2f spot mean %.2f | Blender: mean %.2f p99 %.2f spot mean %.2f"
      % (lt["all"]["mean"], lt["all"]["p99"], lt["spot"]["mean"], bl["all"]["mean"], bl["all"]["p99"], bl["spot"]["mean"]))
failures = []
if lt["all"]["mean"] > 1.0:
    failures.append("lumitex's own mean error %.2f levels > 1" % lt["all"]["mean"])
if bl["all"]["mean"] > 1.0:
    failures.append("Blender's bake: mean error %.2f levels > 1" % bl["all"]["mean"])
if bl["all"]["mean"] > lt["all"]["mean"] + 0.3:
    failures.append("Blender's bake: mean error %.2f more than 0.3 above lumitex's %.2f" % (bl["all"]["mean"], lt["all"]["mean"]))
if bl["spot"]["points"] and bl["spot"]["mean"] > 2.0:
    failures.append("Blender's bake: spot mean error %.2f levels > 2" % bl["spot"]["mean"])
if bl["unmatched_points"] or lt["unmatched_points"]:
    failures.append("points not on any output triangle: %d / %d" % (lt["unmatched_points"], bl["unmatched_points"]))
for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
