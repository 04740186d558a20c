"""Experiment (not part of the suite): what the parts of a small frame cost, issue 18's row of 1 against
seed-compute. Runs benchmarks/fixed_cost.py in this process with render.wgsl edited (``--variant``):

- ``no-id``, ``no-depth-id``, ``no-mean``, ``colour-only``: the first sample's stores of the node id, of
  depth and id, of the running mean, of all three, kept behind a test that never passes (the bindings stay);
- ``const``: every pixel stores one colour at once (the kernel's floor: the dispatch, the stores, sRGB);
- ``no-srgb``: the colour stored linear;
- ``no-shadow``, ``no-ao``: hit points take no shadow ray, no occlusion taps.

The images are then wrong where those parts show or are read: the variants only time what each costs.

    python benchmarks/frame_cost.py --variant no-id -- --sizes 1920x1080 --cases row:1:off --modes copper,seed-compute
"""
import os
import runpy
import sys

from copper.gpu import shaders

NEVER = "if (params.size.x == 0u) {"
DEPTH = ("        textureStore(out_depth, pix, vec4f(select(depth, f32(evaluations), COUNT_EVALUATIONS), 0.0, 0.0, "
         "0.0));\n")
ID = "        textureStore(out_id, pix, vec4i(id, 0, 0, 0));\n"
MEAN = "    textureStore(sum_next, pix, vec4u(pack_mean(mean), 0u, 0u));\n"
PLAIN = "fn plain_pixel(gid: vec2u) -> bool {\n"
SRGB = "    let x = clamp(c, vec3f(0.0), vec3f(1.0));\n"
SHADOW = "    return SHADE && flag(FLAG_SHADOWS) && dot(n, params.light_pos.xyz - p) > 0.0;\n"
AO = "    return flag(FLAG_AO) && !(CULL_AO && on_floor && occlusion_free(p));\n"


def never(line):
    return line, NEVER + line.rstrip() + "}\n"


VARIANTS = {"current": [], "no-id": [never(ID)], "no-depth-id": [never(DEPTH), never(ID)], "no-mean": [never(MEAN)],
            "colour-only": [never(DEPTH), never(ID), never(MEAN)],
            "const": [(PLAIN, PLAIN + "    store_sample(gid, vec3f(0.5), 0.0, 1e30, -1);\n    return true;\n")],
            "no-srgb": [(SRGB, SRGB + "    return x;\n")],
            "no-shadow": [(SHADOW, "    return false;\n")],
            "no-ao": [(AO, "    return false;\n")]}

args = sys.argv[1:]
variant = args[args.index("--variant") + 1] if "--variant" in args else "current"
rest = args[args.index("--") + 1:] if "--" in args else []
_read = shaders._read


def read(name):
    text = _read(name)
    if name == "render.wgsl":
        for old, new in VARIANTS[variant]:
            assert old in text, old
            text = text.replace(old, new)
    return text


read.cache_clear = _read.cache_clear
shaders._read = read
print("variant:", variant, flush=True)
sys.argv = [os.path.join(os.path.dirname(__file__), "fixed_cost.py")] + rest
runpy.run_path(sys.argv[0], run_name="__main__")
