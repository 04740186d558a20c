"""Render pipelines specialised to a scene's structure: the fold unrolled, every parameter from the buffers.

The interpreter (``wgsl/scene.wgsl``) pays, at every step, for loads of codes, a loop, box tests and a fold
that serves every kind of instruction. Straight-line code for one structure does not, and on a small scene
that is most of a step's cost. So for the structure of the flat encoding (the kind of each instruction,
its op, whether it is hard or smooth, and the nesting that PUSH and POP give it) this module generates
``wgsl/unrolled.wgsl``'s functions and builds ``render.wgsl`` around them instead of the interpreter.

What stays data
    Transforms, sizes, colours, k, ids and the selection are read from the same instruction buffer as
    the interpreter's, so a move, a resize or a recolour keeps the pipeline; only a change of structure
    (add, delete, regroup, a new op, hard to smooth) needs another, and the interpreter draws until it is
    built. Kinds the generator does not know (a code outside the primitives' table) keep the interpreter;
    mesh nodes, profile solids and nodes with modifiers are drawn by the kinds pipeline (see Specialiser)
    but never unrolled.

The narrowed kinds pipeline
    Scenes of any size whose whole list is a flat union of primitives (hard, none stretched nor modified:
    a row, a cloud of shapes) or whose primitives are all moved only (no rotation, no scale) get the kinds
    pipeline with ``scene.wgsl``'s UNIONS (a cell's fold is a minimum: no stack, no box test, no
    operator) or TRANSLATED (p + t: no 3x3 map, no distance scale) set (``narrowing``). On lavapipe the
    row of 200 with the floor draws 1.6 to 1.8 times as fast (docs/performance.md). Its key is the kinds
    key with those two facts, so a move or an add keeps it; an edit that ends them (a smooth k, a rotation)
    draws with the plain kinds pipeline, built after it, until the next is built.

When a pipeline is built
    Once a structure has been the current one for STABLE_S (so a run of edits builds nothing), on a worker
    thread: the renderer never waits for a compile. Pipelines are kept by the structure's key, so undo and
    redo find theirs. Beyond MAX_INSTRUCTIONS none is built: the unrolled code evaluates every node at
    every step, and its compile time grows with the scene, while the interpreter's world grid keeps a
    step's cost near what is close to it.

Which one draws
    Measured, not guessed: when a pipeline is ready, the renderer times both on the scene at a small size,
    interleaved (``Renderer._race``), and keeps the faster for that structure.
"""

from __future__ import annotations

import hashlib
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import wgpu

from ..sdf.primitives import SPECS
from . import modifier_records, shaders
from .layout import MATERIAL_BINDINGS
from .program import (
    CODE,
    CODE_HINT,
    CODE_POP,
    CODE_PUSH,
    COLOR_K,
    FLAG_BOXED,
    FLAG_MODIFIED,
    FLAG_SELECTED,
    JUMP_SHIFT,
    M0,
    MISC,
    OP_CODES,
    SCENE_BINDINGS,
    Program,
)

KINDS, NARROW, UNROLLED, STRAIGHT = "kinds", "narrow", "unrolled", "straight"  # the kinds of specialised pipeline
UNROLLED_KINDS = (UNROLLED, STRAIGHT)  # (the two that unroll the structure: in the phases' loop, in loops of their own)
STABLE_S = 0.3  # seconds a structure stays the current one before its pipeline is built
MAX_INSTRUCTIONS = 64  # larger structures are never specialised (docs/performance.md: where it stops paying)
# structures of at most this many instructions also get the straight pipeline (each part of a sample in a loop of
# its own; render.wgsl's ``straight``): on an H200 it drew the rows of 1 and 5 in 0.57 to 0.62 of the unrolled
# pipeline's time and the row of 20 in 1.4 times it; on lavapipe the rows of 1 and 5 in 1.2 to 1.5 times
# (docs/performance.md, ninth session). The race decides, per device.
STRAIGHT_INSTRUCTIONS = 8
UNIFORM_BYTES = 1 << 16  # WebGPU's default maxUniformBufferBindingSize
CACHE = 48  # pipelines kept, least recently used dropped first (about 12 small structures of four)

_OP_NAMES = {code: f"OP_{name.upper()}" for name, code in OP_CODES.items()}
_HARD = {OP_CODES["union"]: "min({a}, {d})", OP_CODES["subtract"]: "max({a}, -({d}))",
         OP_CODES["intersect"]: "max({a}, {d})"}
_builder = ThreadPoolExecutor(max_workers=1, thread_name_prefix="copper-specialise")


def _columns(program: Program) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per instruction: its code, its op, whether its fold is smooth, and whether its world-to-local map
    is a translation alone (an identity 3x3 part and a distance scale of 1, exactly)."""
    ints = program.data.view(np.int32)
    code = ints[:, CODE]
    m = program.data[:, M0:M0 + 12].reshape(-1, 3, 4)[:, :, :3]
    identity = (m == np.eye(3, dtype=np.float32)).all(axis=(1, 2))
    unboxed = (ints[:, CODE + 3] & FLAG_BOXED) == 0
    translated = (code < CODE_PUSH) & identity & (program.data[:, MISC] == 1.0) & unboxed
    return code, ints[:, CODE + 1], program.data[:, COLOR_K + 3] > 0.0, translated


# The bindings a kind's WGSL reads besides the instructions: a mesh node's grids (the atlas texture and its
# headers), a profile solid's profile. The kinds pipeline binds them where its scene has such a kind; the
# unrolled shader binds none.
DATA_BINDINGS = {"mesh": ("mesh_atlas", "mesh_grids"), "extrude": ("profiles",), "revolve": ("profiles",)}


def _kinds(data: bool = False) -> dict:
    """The primitive kinds the generator knows, by code: those whose field is a function of their sizes
    alone, and with ``data`` also those whose field reads a buffer of its own (DATA_BINDINGS)."""
    return {s.code: s for s in SPECS.values() if s.node_distance is None or (data and s.kind in DATA_BINDINGS)}


def data_bindings(program: Program) -> set[int]:
    """The binding numbers of the data buffers ``program``'s kinds read (DATA_BINDINGS)."""
    used = codes_used(program)
    return {SCENE_BINDINGS.numbers[name] for s in SPECS.values() if s.kind in DATA_BINDINGS and s.code in used
            for name in DATA_BINDINGS[s.kind]}


def codes_used(program: Program) -> frozenset[int]:
    """The instruction codes ``program`` holds (Program.code_counts)."""
    return frozenset(np.flatnonzero(program.code_counts()).tolist())


def _known_flags(program: Program, modified: bool = False) -> bool:
    """Whether every instruction's flags are ones the generated code knows (the selection's, and a
    stretched primitive's box bound, which boxed.wgsl applies; ``modified``: a node's modifiers, which the
    kinds pipeline runs as the interpreter does and the unrolled one does not)."""
    odd = program.__dict__.get("_odd_flags")  # (every flag but those two that some instruction holds)
    if odd is None:
        flags = program.data.view(np.int32)[:, CODE + 3] & ((1 << JUMP_SHIFT) - 1) & ~(FLAG_SELECTED | FLAG_BOXED)
        odd = program.__dict__["_odd_flags"] = int(np.bitwise_or.reduce(flags)) if len(flags) else 0
    return not odd & ~(FLAG_MODIFIED if modified else 0)


# What the keys of a program's kinds read and keep on it, which a patch keeps: it rewrites the instructions
# of the same nodes (the same codes, and of the flags only the selection's and the box bound's change) and
# splices in or out primitives without modifiers, whose codes it counts (Program.code_counts);
# SceneBuffers carries them over
KEPT = ("_code_counts", "_odd_flags")


def structure(program: Program) -> bytes | None:
    """The key of ``program``'s structure (a flat encoding): its codes, ops, which folds are smooth and
    which maps are translations alone, in order, with the distance function of each kind it uses; None
    where it holds a code the generator does not know, or a node with modifiers (the interpreter's passes
    over repetitions are not unrolled)."""
    code, op, smooth, translated = _columns(program)
    kinds = _kinds()
    used = set(np.unique(code).tolist())
    if (not used <= set(kinds) | {CODE_PUSH, CODE_POP} or not np.isin(op, list(_OP_NAMES)).all()
            or not _known_flags(program)):
        return None
    h = hashlib.blake2b(np.stack([code, op, smooth, translated]).astype(np.int32).tobytes(), digest_size=16)
    h.update(repr(sorted((c, kinds[c].call()) for c in used if c in kinds)).encode())
    return h.digest()


def scene_code(program: Program) -> dict[str, str]:
    """The bodies of ``scene_distance`` and ``scene_sample`` for ``program``'s structure, as template values
    of ``unrolled.wgsl``: one statement per instruction, a local variable per open group."""
    kinds = _kinds()
    dist, samp = ["    var a0 = FAR;"], ["    var s0 = empty_sample();"]
    stack, groups, prims = [0], 0, 0
    for i, (code, op, smooth, translated) in enumerate(zip(*(c.tolist() for c in _columns(program)))):
        k = f"insts[{i}u].color_k.w"
        if code == CODE_PUSH:
            groups += 1
            stack.append(groups)
            dist.append(f"    var a{groups} = FAR;")
            samp.append(f"    var s{groups} = empty_sample();")
            continue
        if code == CODE_POP:
            child = stack.pop()
            d, s = f"a{child}", f"s{child}"
        else:
            prims += 1
            spec = kinds[code]
            at = np.cumsum((0, *spec.widths())).tolist()
            args = [f"insts[{i}u].p0.{'xyzw'[a:b]}" for a, b in pairwise(at)]
            if translated:  # p + t: no 3x3 map, no distance scale (and never boxed: no stretch)
                d = spec.call(f"translated_point({i}u, p)", args)
            else:
                d = f"boxed_distance({i}u, {spec.call(f'local_point({i}u, p)', args)} * insts[{i}u].misc.x, p)"
            s = f"inst_sample({i}u, {d})"
        top = stack[-1]
        fold = f"fold_distance(a{top}, {d}, {_OP_NAMES[op]}, {k})" if smooth else _HARD[op].format(a=f"a{top}", d=d)
        dist.append(f"    a{top} = {fold};")
        samp.append(f"    s{top} = fold(s{top}, {s}, {_OP_NAMES[op]}, {k});")
    return {"distance_body": "\n".join([f"    evaluations += {prims}u;", *dist, "    return a0;"]),
            "sample_body": "\n".join([f"    evaluations += {prims}u;", *samp, "    return s0;"]),
            "insts_binding": str(SCENE_BINDINGS.numbers["insts"]), "insts_count": str(program.count)}


def bind_entries(scene_entries: list[dict]) -> list[dict]:
    """The scene's bind group entries (``SceneBuffers.entries``) as a specialised pipeline binds them: the
    instructions as a uniform (the buffer never shrinks, so it holds at least the pipeline's structure,
    and MAX_INSTRUCTIONS of them fit a uniform binding), their materials, and nothing else of the scene's."""
    insts = SCENE_BINDINGS.numbers["insts"]
    return [{**e, "resource": {**e["resource"], "size": min(e["resource"]["size"], UNIFORM_BYTES)}}
            for e in scene_entries if e["binding"] == insts] + [
        e for e in scene_entries if e["binding"] == MATERIAL_BINDINGS.numbers["materials"]]


_IDENTITY = np.eye(3, 4, dtype=np.float32).ravel()  # a map's 12 floats (m0, m1, m2) that translate alone, but t


def _narrowing(data: np.ndarray) -> tuple[bool, bool]:
    """(UNIONS, TRANSLATED) of instructions ``data`` (rows of a program whose kinds the generator knows)."""
    ints = data.view(np.int32)
    code, flags = ints[:, CODE], ints[:, CODE + 3]
    prims = code < CODE_PUSH
    boxed = (flags & FLAG_BOXED) != 0
    hard = (ints[:, CODE + 1] == OP_CODES["union"]).all() and (data[:, COLOR_K + 3] <= 0.0).all()
    union = bool(prims.all() and hard and not (flags & (FLAG_BOXED | FLAG_MODIFIED)).any())
    off = data[:, M0:M0 + 12] != _IDENTITY
    off[:, 3::4] = False  # (the translation)
    words = off.view(np.uint32)  # each row's 12 flags as 3 words: faster than .any(axis=1)
    moved = ((words[:, 0] | words[:, 1] | words[:, 2]) == 0) & (data[:, MISC] == 1.0) & ~boxed
    return union, bool((moved | ~prims).all())


def narrowing(program: Program) -> dict[str, float]:
    """The override constants of ``scene.wgsl`` that narrow the kinds pipeline to ``program`` (whose kinds
    the generator knows: ``kinds_key``): UNIONS where every instruction is a primitive folded in by a hard
    union, none of them boxed or modified (the fold of a cell is then a minimum alone), and TRANSLATED
    where every primitive's map is a translation alone (p + t: no 3x3 map, no distance scale, never
    boxed). The first rows are looked at first: most scenes that do not narrow show it there. Kept on the
    program (``carry_narrowing``: a patch reads only the rows it wrote)."""
    found = program.__dict__.get("_narrowing")
    if found is None:
        head = 256
        union, moved = _narrowing(program.data[:head]) if program.count else (False, False)
        if (union or moved) and program.count > head:
            rest = _narrowing(program.data[head:])
            union, moved = union and rest[0], moved and rest[1]
        found = program.__dict__["_narrowing"] = (union, moved)
    return {"UNIONS": float(found[0]), "TRANSLATED": float(found[1])}


def carry_narrowing(old: Program, new: Program, rows) -> None:
    """``narrowing`` of ``new``, a patch of ``old`` that wrote only instructions ``rows`` (half-open ranges
    of ``new``'s), from ``old``'s where that narrowed both ways: the rows written are read, not the whole
    list (2.8 ms a patch at 100000 instructions on lavapipe). Where ``old``'s did not (a row that said no
    may be gone), ``new``'s is made again when asked."""
    found = old.__dict__.get("_narrowing")
    if found != (True, True):
        return
    union = moved = True
    for a, b in rows:
        if b > a:
            u, m = _narrowing(new.data[a:b])
            union, moved = union and u, moved and m
    new.__dict__["_narrowing"] = (union, moved)


def kinds_key(program: Program) -> bytes | None:
    """The key of the kinds ``program`` (any encoding) uses: their codes with each one's distance
    function; None where it holds a code that is neither a kind the generator knows nor PUSH, POP or HINT,
    or flags it does not know."""
    kinds = _kinds(data=True)
    used = codes_used(program)
    if (not used <= set(kinds) | {CODE_PUSH, CODE_POP, CODE_HINT} or not used & set(kinds)
            or not _known_flags(program, modified=True)):
        return None
    return repr((sorted((c, kinds[c].call()) for c in used if c in kinds),
                 modifier_records.kinds_mask(program.modifiers))).encode()


def narrow_key(program: Program) -> bytes | None:
    """The key of ``program``'s narrowed kinds pipeline: its kinds key with ``narrowing``'s constants;
    None where it has no kinds key or nothing narrows (a scene of smooth or cutting ops and rotations)."""
    key = kinds_key(program)
    narrow = narrowing(program) if key is not None else {}
    return key + repr(sorted(narrow.items())).encode() if any(narrow.values()) else None


def kinds_source(program: Program) -> str:
    """``render.wgsl`` with the interpreter whose switch of primitives holds only ``program``'s kinds: on a
    driver that runs every case of a switch with lanes masked off (lavapipe), each step then pays for the
    kinds of this scene instead of all of them."""
    codes = codes_used(program)
    used = [s for c, s in sorted(_kinds(data=True).items()) if c in codes]
    *cases, last = used
    switch = [f"        case PRIM_{s.kind.upper()}: {{ return {s.call()}; }}" for s in cases]
    switch.append(f"        default: {{ return {last.call()}; }}")
    prims = "\n".join(["fn primitive_distance(kind: i32, q: vec3f, p0: vec4f) -> f32 {", "    switch kind {",
                       *switch, "    }", "}"])
    return shaders.source("render.wgsl", values={"primitive_distance": prims})


def source(program: Program, straight: bool = False) -> str:
    """``render.wgsl`` with ``program``'s structure unrolled in place of the interpreter; ``straight``: each
    part of a sample (the march, the normal, the shadow, the occlusion) in a loop of its own rather than
    the phases' one loop."""
    return shaders.source("render.wgsl", values={**scene_code(program), "straight": str(straight).lower()},
                          swap={"scene.wgsl": "unrolled.wgsl"})


@dataclass
class _Entry:
    future: Future
    faster: bool | None = None  # measured against `against`; None until then
    against: wgpu.GPUComputePipeline | None = None  # the base it was raced with (None: the interpreter)
    build: tuple = ()  # what _build built it from
    twin: Future | None = None  # the same code's ``fused`` entry point (render.wgsl), once asked for


class Specialiser:
    """One renderer's specialised pipelines by structure, and the choice for the current one.

    Three kinds of pipeline, built on the worker thread in this order once a structure is still:
    ``narrow``, the kinds pipeline narrowed to the scene's fold and maps (``narrowing``; only where they
    narrow it), then ``kinds``, the interpreter with its switch of primitives cut to the kinds the scene
    uses (any size: its key is that set of kinds, so adding a node of a kind already there keeps it), which
    then stand in for the interpreter (the narrowed one where it is built); and, for at most
    MAX_INSTRUCTIONS, ``unrolled``, the fold as straight-line code (its key the whole structure), drawn
    where the race says it beats the (narrowed) kinds pipeline (or, until that is built, the interpreter);
    and, for at most STRAIGHT_INSTRUCTIONS, ``straight``, the same code with each part of a sample in a
    loop of its own, drawn where the race says it beats the winner of that race.

    ``constants``: the render pipeline's override constants (those of ``scene.wgsl`` left out) and
    ``interpreter``: the interpreter's (all of them); ``warm`` draws a pixel with a new pipeline on the
    builder's thread (a driver may compile only then); ``race(special, base)`` times a ready pipeline
    against ``base`` (None: the interpreter) on the current scene and says whether it is faster.
    """

    def __init__(self, device: wgpu.GPUDevice, constants: dict[str, float],
                 warm: Callable[[wgpu.GPUComputePipeline], None],
                 race: Callable[[wgpu.GPUComputePipeline, wgpu.GPUComputePipeline | None], bool],
                 interpreter: dict[str, float] | None = None):
        self.device, self.constants, self.warm, self.race = device, constants, warm, race
        self.interpreter = constants if interpreter is None else interpreter
        self.entries: OrderedDict[tuple[str, bytes], _Entry] = OrderedDict()
        self._lock = threading.Lock()
        self._program: Program | None = None
        self._keys: dict[str, bytes | None] = {KINDS: None, NARROW: None, UNROLLED: None, STRAIGHT: None}
        self._since = 0.0
        self.narrow = True  # False: no narrowed kinds pipeline is built (the benchmark's copper:generic)
        # id of each pipeline built: (its kind, the data bindings it reads, whether it is a fused
        # twin): what it binds
        self._built: dict[int, tuple[str, set[int], bool]] = {}

    def offer(self, program: Program) -> None:
        """Note the program the renderer now draws (each update); a structure new to it starts its clock."""
        if program is self._program:
            return
        keys = {KINDS: kinds_key(program) if program.count else None,
                NARROW: narrow_key(program) if program.count and self.narrow else None,
                UNROLLED: structure(program) if 0 < program.count <= MAX_INSTRUCTIONS else None}
        keys[STRAIGHT] = keys[UNROLLED] if program.count <= STRAIGHT_INSTRUCTIONS else None
        if keys != self._keys or self._program is None:
            self._since = time.perf_counter()
        self._program, self._keys = program, keys

    def pipeline(self) -> wgpu.GPUComputePipeline | None:
        """The pipeline to draw the current program with, or None for the interpreter; starts the builds
        once the structure has been stable for STABLE_S."""
        build = time.perf_counter() - self._since >= STABLE_S
        # the narrowed pipeline is built first; the kinds one after it, so that an edit which ends the
        # narrowing (a rotation, a smooth k) keeps a pipeline of these kinds while the next is built
        narrow = self._ready(self._entry(NARROW, build))
        base = self._ready(self._entry(KINDS, build))
        base = narrow or base
        entry = self._entry(UNROLLED, build)
        loops = self._entry(STRAIGHT, build)  # (built beside it: raced against the winner of its race)
        special = self._ready(entry)
        if special is None:
            return base
        if entry.faster is None or entry.against is not base:
            entry.faster, entry.against = bool(self.race(special, base)), base
        best = special if entry.faster else base
        straight = self._ready(loops)
        if straight is None:
            return best
        if loops.faster is None or loops.against is not best:
            loops.faster, loops.against = bool(self.race(straight, best)), best
        return straight if loops.faster else best

    def settle(self, timeout: float | None = None) -> wgpu.GPUComputePipeline | None:
        """Build (now, whatever the clock) and measure the current structure's pipelines, waiting for them."""
        for variant in (NARROW, KINDS, UNROLLED, STRAIGHT):
            entry = self._entry(variant, True)
            for future in () if entry is None else (entry.future, entry.twin or entry.future):
                try:
                    future.result(timeout)
                except (wgpu.GPUError, TimeoutError):  # a shader the driver refuses keeps what there is
                    pass
        return self.pipeline()

    def twin(self, pipeline: wgpu.GPUComputePipeline, build: bool = False,
             timeout: float | None = 0.0) -> wgpu.GPUComputePipeline | None:
        """The fused pipeline (render.wgsl's ``fused``: every pixel in one pass) of a pipeline this
        specialiser built, once it is built (``build``: its build starts on the worker thread if it has
        not; ``timeout``: seconds to wait for it, None for ever); else None."""
        with self._lock:
            entry = next((e for e in self.entries.values() if self._ready(e) is pipeline), None)
            if entry is None:
                return None
            if entry.twin is None and build:
                entry.twin = _builder.submit(self._build, *entry.build, "fused")
        if entry.twin is not None and timeout != 0.0:
            try:
                entry.twin.result(timeout)
            except (wgpu.GPUError, TimeoutError):
                pass
        return self._ready(_Entry(entry.twin)) if entry.twin is not None else None

    def variant(self, pipeline: wgpu.GPUComputePipeline | None) -> str | None:
        """KINDS, NARROW, UNROLLED or STRAIGHT for a pipeline this specialiser built, else None (the
        interpreter)."""
        return self._built.get(id(pipeline), (None,))[0]

    def is_fused(self, pipeline: wgpu.GPUComputePipeline) -> bool:
        """Whether ``pipeline`` is a fused twin this specialiser built."""
        return self._built.get(id(pipeline), (None, None, False))[2]

    def bind_entries(self, pipeline: wgpu.GPUComputePipeline, scene_entries: list[dict]) -> list[dict]:
        """The scene's bind group entries (``SceneBuffers.entries``) as ``pipeline`` binds them."""
        variant = self.variant(pipeline)
        if variant in UNROLLED_KINDS:
            return bind_entries(scene_entries)
        if variant in (KINDS, NARROW):  # the interpreter's own buffers, and the data buffers of the scene's kinds
            core = {SCENE_BINDINGS.numbers[n] for n in ("insts", "scene_info", "cells", "mods")}
            keep = core | self._built[id(pipeline)][1] | {MATERIAL_BINDINGS.numbers["materials"]}
            return [e for e in scene_entries if e["binding"] in keep]
        return scene_entries

    @staticmethod
    def _ready(entry: _Entry | None) -> wgpu.GPUComputePipeline | None:
        if entry is None or not entry.future.done() or entry.future.exception() is not None:
            return None
        return entry.future.result()

    def _entry(self, variant: str, build: bool) -> _Entry | None:
        key, program = self._keys[variant], self._program
        if key is None:
            return None
        with self._lock:
            entry = self.entries.get((variant, key))
            if entry is not None:
                self.entries.move_to_end((variant, key))
            elif build:
                # generated here: the worker then only compiles
                code = source(program, variant == STRAIGHT) if variant in UNROLLED_KINDS else kinds_source(program)
                # the kinds pipeline keeps the code of the modifier kinds the scene uses, and only theirs
                mods = modifier_records.kinds_mask(program.modifiers)
                overrides = {} if variant in UNROLLED_KINDS else {
                    "MODIFIERS": float(mods != 0), "MOD_KINDS": float(mods),
                    **(narrowing(program) if variant == NARROW else {})}
                data = set() if variant in UNROLLED_KINDS else data_bindings(program)
                build = code, variant, overrides, data
                entry = self.entries[variant, key] = _Entry(_builder.submit(self._build, *build), build=build)
                while len(self.entries) > CACHE:
                    self.entries.popitem(last=False)
        return entry

    def _build(self, code: str, variant: str, overrides: dict[str, float], data: set[int],
               entry_point: str = "render") -> wgpu.GPUComputePipeline:
        # wgpu-py 0.32's create_compute_pipeline_async creates the pipeline synchronously on wgpu-native,
        # so the worker thread is what keeps the compile off the frame
        module = self.device.create_shader_module(label=f"render-{variant}", code=code)
        constants = self.constants if variant in UNROLLED_KINDS else {**self.interpreter, **overrides}
        pipeline = self.device.create_compute_pipeline(layout="auto", compute={
            "module": module, "entry_point": entry_point, "constants": constants})
        self._built[id(pipeline)] = variant, data, entry_point == "fused"  # (before the warm-up draw, which binds it)
        self.warm(pipeline)
        return pipeline
