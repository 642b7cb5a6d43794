"""What lumitex's Blender scripts share: units, Cycles set-up, argument parsing.

Units. Cycles works in radiometric "Blender watts": a point light of power P
has radiant intensity P / (4 pi) W/sr, a surface's radiance is in W/(m2 sr).
lumitex works in lux and nits. The conversion uses 683 lm/W, the convention of
Blender's own glTF exporter (PBR_WATTS_TO_LUMENS, point lights exported as
P / (4 pi) * 683 candela), so a Blender scene and its glTF lights agree:

    nits = 683 * radiance           (a render's pixel, an emission strength)
    lux  = 683 * pi * V             (V: Cycles' DIFFUSE bake, DIRECT + INDIRECT,
                                     no COLOR, i.e. the radiance a white
                                     Lambertian surface would have there)

tests/blender/test_calibration.py checks the second line against a point light
of known power over a plane.
"""
import math
import os
import sys

WATTS_TO_LUMENS = 683.0
NITS_PER_RADIANCE = WATTS_TO_LUMENS
LUX_PER_DIFFUSE_BAKE = WATTS_TO_LUMENS * math.pi


def script_args(argv=None):
    """The arguments after Blender's '--'."""
    argv = sys.argv if argv is None else argv
    return argv[argv.index("--") + 1:] if "--" in argv else []


def fail(message, code=1):
    """A clear error and a non-zero exit, which `blender -b` passes on."""
    sys.stderr.write("lumitex-blender: error: %s\n" % message)
    sys.stderr.flush()
    os._exit(code)


def log(message):
    sys.stdout.write("lumitex-blender: %s\n" % message)
    sys.stdout.flush()


def setup_cycles(scene, samples, threads=0):
    """CPU Cycles, deterministic seed, no denoising (Debian's Blender has no
    OpenImageDenoise), Standard view transform (no filmic curve)."""
    scene.render.engine = 'CYCLES'
    c = scene.cycles
    c.device = 'CPU'
    c.samples = samples
    c.use_denoising = False
    if hasattr(c, "use_adaptive_sampling"):
        c.use_adaptive_sampling = False
    c.seed = 1
    if threads > 0:
        scene.render.threads_mode = 'FIXED'
        scene.render.threads = threads
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = 'sRGB'


def patch_numpy_for_blender_importer():
    """Blender 3.4's glTF importer uses numpy.bool, which numpy 1.24 (Debian 12)
    removed; restore the alias so the importer runs."""
    import numpy
    if not hasattr(numpy, "bool") or numpy.bool is not bool:
        try:
            numpy.bool = bool
        except Exception:
            pass
