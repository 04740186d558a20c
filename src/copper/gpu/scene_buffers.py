"""The scene on the GPU: the instruction buffer, its world grid and their header, patched where an edit
touched a few nodes (``copper.gpu.incremental``) and rewritten where it did more."""

from __future__ import annotations

import dataclasses
from itertools import chain
from operator import attrgetter

import numpy as np
import wgpu

from ..scene import Node, Primitive, Scene
from ..scene.model import check_tree
from ..sdf.mesh_field import SPEC
from ..sdf.profiles import EXTRUDE, REVOLVE
from . import grid as world_grid
from . import incremental, mesh_atlas, profile_buffer, shaders, specialise
from .layout import MATERIAL, MATERIAL_BINDINGS
from .program import CODE, CODE_PUSH, INST_FLOATS, P0, SCENE_BINDINGS, SCENE_INFO, Program, encode

INFO_BYTES = SCENE_INFO.nbytes
MAX_GROUPS = 65535  # workgroups a dispatch may have along an axis (WebGPU's default limit)
INSTS_USAGE = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.UNIFORM


class SceneBuffers:
    """The buffers behind ``program.SCENE_BINDINGS`` (instructions, their header, the world grid, the mesh
    grids) and ``layout.MATERIAL_BINDINGS`` (the instructions' materials, read by ``scene_sample`` only) of
    every shader that includes ``scene.wgsl``.

    ``cull``: skip what the bounding boxes prove cannot change the fold (exact); False evaluates every node
    at every point (the brute-force reference). ``grid``: also prune by the world grid of
    ``copper.gpu.grid``, exact within a cell of the surface and a lower bound beyond (what sphere tracing
    and meshing need; ``copper.distance`` keeps exact values everywhere), within at least ``exact_within``
    world units of the surface (an attribute: the next ``update`` builds the grid for its new value).
    """

    def __init__(self, device: wgpu.GPUDevice, cull: bool = True, grid: bool = False,
                 exact_within: float = 0.0):
        self.device = device
        self.cull = cull
        self.use_grid = grid and cull
        self.exact_within = exact_within
        # the BVH (and its HINTs) serves only culling without the grid: elsewhere the encoding is flat
        self.flat = self.use_grid or not cull
        self.info = device.create_buffer(size=INFO_BYTES, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        self.insts: wgpu.GPUBuffer | None = None
        self.grid: wgpu.GPUBuffer | None = None
        self.materials: wgpu.GPUBuffer | None = None
        self.generation = 0  # bumped when a buffer is replaced, so bind groups are rebuilt
        self.program: Program | None = None
        self.cells: world_grid.Grid | None = None
        self._key = None
        self.last_update = "none"  # how the last update went: "cached", "patched" or "built"
        self.last_grid = "none"  # how the grid went in the last update that was not cached
        self._scene: Scene | Node | None = None  # what was encoded last (held, so its id is not reused)
        # also UNIFORM: a pipeline specialised to the scene (copper.gpu.specialise) reads it as a uniform
        self.insts = self._reserve(self.insts, 64 * INST_FLOATS * 4, INSTS_USAGE)
        self.grid = self._reserve(self.grid, 256, wgpu.BufferUsage.STORAGE)
        self.atlas = mesh_atlas.Atlas(device)  # the mesh grids (none: a 1x1x1 texture)
        self.profiles = self._reserve(None, 256, wgpu.BufferUsage.STORAGE)
        self._profiles: list | None = None  # the profiles in that buffer (None: not written yet)
        self.materials = self._reserve(self.materials, 64 * MATERIAL.nbytes, wgpu.BufferUsage.STORAGE)
        self.mods = self._reserve(None, 256, wgpu.BufferUsage.STORAGE)  # the modifier records
        self._renumberer: tuple | None = None  # (grid_renumber.wgsl's pipeline and its parameters)
        self.uploaded = 0  # bytes of the grid that the last patch wrote (a renumbering stays on the GPU)
        # where the last update changed the scene's field (incremental.Patch.region): world boxes, [] for
        # nowhere, None for anywhere (a full build)
        self.last_region: list | None = None

    def _reserve(self, buffer, size: int, usage) -> wgpu.GPUBuffer:
        """``buffer``, or a new one of at least ``size`` bytes (grown by powers of two) if it is smaller."""
        if buffer is not None and buffer.size >= size:
            return buffer
        self.generation += 1
        # (COPY_SRC: so that what a patch uploaded can be read back and checked)
        return self.device.create_buffer(size=1 << (max(size, 256) - 1).bit_length(),
                                         usage=usage | wgpu.BufferUsage.COPY_DST | wgpu.BufferUsage.COPY_SRC)

    def update(self, scene: Scene | Node, selected=frozenset()) -> Program:
        """Encode ``scene`` and upload it; a scene whose node tree has not changed since the last call
        (same object, same ``Scene.revision``, same selection) is not encoded again: camera, light and
        render settings are uniforms of the passes, not part of this. After an edit of a few nodes only
        their instructions and the grid cells they touch are written and uploaded. A bare node is encoded
        every time."""
        if isinstance(scene, Scene):
            scene.validate()  # a tree edited in Python since it was checked (cheap while unchanged)
        else:
            check_tree(scene)
        selected = frozenset(selected)
        key = (scene.revision, selected, self.exact_within) if isinstance(scene, Scene) else None
        if self.program is not None and key is not None and self._scene is scene:
            if key == self._key:
                self.last_update, self.last_region = "cached", []
                return self.program
            if self._patch(scene, selected):
                self._key, self.last_update = key, "patched"
                return self.program
        program = encode(scene, selected, flat=self.flat)
        grids = mesh_atlas.assign(program)
        profiles = profile_buffer.assign(program)
        cells = world_grid.build(program, self.exact_within) if self.use_grid else world_grid.whole(program.count)
        if self.flat and isinstance(scene, Scene):
            incremental.prepare(program, cells)  # (for the patches to come)
        self._key, self._scene, self.last_update, self.last_grid = key, scene, "built", "built"
        self.last_region = None
        self._upload(program, cells, grids, profiles)
        return program

    def invalidate(self) -> None:
        """Forget the encoding, so that the next update builds it whole."""
        self.program = None

    def _patch(self, scene: Scene, selected: frozenset) -> bool:
        """Patch the last encoding with the edits since it (copper.gpu.incremental) and upload what they
        changed; False where that needs the full build."""
        changes = scene.changes_since(self._key[0])
        if changes is None or not self.flat or self._key[2] != self.exact_within:
            return False
        # (profile places: an edit of one profile moves others')
        slots = self.program.data[:, P0 + 1].copy() if self._profiles else None
        done = incremental.patch(self.program, self.cells, changes, self._key[1], selected, self.use_grid,
                                 self.exact_within, scene.children_window(self._key[0]))
        if done is None:
            return False
        program, cells, what = done
        if self.use_grid and world_grid.shadow_reach(program) != self._reach:
            return False  # the grid's margin follows the primitives' sizes: the edit changed it
        # a new Program over the same arrays: what keys on the program's identity (the specialiser, which
        # bakes ops in) sees a changed one
        count = self.program.count
        typical = program.__dict__.get("_typical_size")  # (grid.typical_size, just computed above)
        old = self.program
        program = dataclasses.replace(program)
        if typical is not None:
            program.__dict__["_typical_size"] = typical
        program.__dict__.update({k: old.__dict__[k] for k in specialise.KEPT if k in old.__dict__})
        specialise.carry_narrowing(old, program, what.rows)
        # the slots of rewritten mesh instructions and profile solids (none where there were none and the
        # patch wrote none)
        grids = mesh_atlas.assign(program) if self.atlas.grids or _holds(program, what.rows, MESH_CODES) else []
        profiles = profile_buffer.assign(program) if self._profiles or _holds(
            program, what.rows, PROFILE_CODES) else []
        self.last_grid = "patched" if what.words is not None else "built"
        self.last_region = what.region  # (None where the grid was built whole)
        # (a grid built or grown whole is uploaded whole; the instructions and materials still by rows)
        grid_whole = what.words is None or cells.words.nbytes > self.grid.size
        if (program.count * INST_FLOATS * 4 > self.insts.size
                or program.count * MATERIAL.nbytes > self.materials.size
                or [id(g) for g in grids] != [id(g) for g in self.atlas.grids]):
            self._upload(program, cells, grids, profiles)
            return True
        queue = self.device.queue
        rows = what.rows
        if profiles != self._profiles:  # a profile edited: its buffer is small, written whole
            self._write_profiles(profiles)
            if slots is not None:  # (where there were none, every one is among the rows written)
                kept = min(len(slots), program.count)  # (a splice uploads the rows it moved)
                moved = np.flatnonzero(program.data[:kept, P0 + 1] != slots[:kept])
                rows = [*rows, *((int(r), int(r) + 1) for r in moved)]
        if what.spliced is not None:  # the materials' rows move with the instructions
            at, out, put = what.spliced
            self._materials = incremental.spliced(self._materials, at, out, materials(program, at, at + put))
        fresh = (what.spliced[0], program.count) if what.spliced is not None else None
        for a, b in rows:
            if b > a:
                if (a, b) != fresh:
                    self._materials[a:b] = materials(program, a, b)
                fresh = None
                queue.write_buffer(self.insts, a * INST_FLOATS * 4, program.data[a:b])
                queue.write_buffer(self.materials, a * MATERIAL.nbytes, self._materials[a:b])
        if grid_whole:
            self.grid = self._reserve(self.grid, cells.words.nbytes, wgpu.BufferUsage.STORAGE)
            queue.write_buffer(self.grid, 0, cells.words)
            self.uploaded = cells.words.nbytes
        else:
            if what.renumber is not None:  # (first: the ranges hold what else changed)
                self._renumber_runs(what.renumber)
            self.uploaded = 0
            for a, b in what.words:
                if min(b, len(cells.words)) > a:
                    queue.write_buffer(self.grid, a * 4, cells.words[a:b])
                    self.uploaded += 4 * (min(b, len(cells.words)) - a)
        if program.count != count or grid_whole:  # (a splice: the header's count; a new grid: its cells)
            self._write_info(program, cells)
        self.program, self.cells = program, cells
        return True

    def _renumber_runs(self, renumber: incremental.Renumber) -> None:
        """``renumber`` made on the GPU, before the patch's ranges are written: the runs after a splice's place
        renumbered in place instead of uploading them (at 100000 primitives, up to 70 MB a splice inside
        the list)."""
        if renumber.end <= renumber.first:
            return
        if self._renumberer is None:  # (a pipeline and its parameters' buffer, made at the first)
            module = shaders.module(self.device, "grid_renumber.wgsl")
            pipeline = self.device.create_compute_pipeline(layout="auto", compute={"module": module,
                                                                                   "entry_point": "renumber_runs"})
            buffer = self.device.create_buffer(size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
            self._renumberer = (pipeline, buffer)
        pipeline, buffer = self._renumberer
        groups = -(-(renumber.end - renumber.first) // 256)
        rows = -(-groups // MAX_GROUPS)
        self.device.queue.write_buffer(buffer, 0, np.array(
            [renumber.first, renumber.end, renumber.add % (1 << 32), renumber.past], np.uint32))
        group = self.device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
            {"binding": 0, "resource": {"buffer": self.grid, "offset": 0, "size": self.grid.size}},
            {"binding": 1, "resource": {"buffer": buffer, "offset": 0, "size": 16}}])
        enc = self.device.create_command_encoder()
        cp = enc.begin_compute_pass()
        cp.set_pipeline(pipeline)
        cp.set_bind_group(0, group)
        cp.dispatch_workgroups(-(-groups // rows), rows, 1)
        cp.end()
        self.device.queue.submit([enc.finish()])

    def _upload(self, program: Program, cells: world_grid.Grid, grids: list, profiles: list) -> None:
        self.insts = self._reserve(self.insts, program.count * INST_FLOATS * 4, INSTS_USAGE)
        self.grid = self._reserve(self.grid, cells.words.nbytes, wgpu.BufferUsage.STORAGE)
        self.materials = self._reserve(self.materials, program.count * MATERIAL.nbytes, wgpu.BufferUsage.STORAGE)
        self.mods = self._reserve(self.mods, program.modifiers.nbytes, wgpu.BufferUsage.STORAGE)
        queue = self.device.queue
        self._materials = incremental.roomy(materials(program))  # (kept: a splice moves its rows in place)
        queue.write_buffer(self.mods, 0, program.modifiers)
        if program.count:
            queue.write_buffer(self.insts, 0, program.data)
            queue.write_buffer(self.materials, 0, self._materials)
        queue.write_buffer(self.grid, 0, cells.words)
        self.uploaded = cells.words.nbytes
        if [id(g) for g in grids] != [id(g) for g in self.atlas.grids]:  # an edit seldom changes the grids
            self.atlas.write(grids)
            self.generation += 1
        if profiles != self._profiles:
            self._write_profiles(profiles)
        self._write_info(program, cells)
        self.program, self.cells = program, cells
        self._reach = world_grid.shadow_reach(program)  # what the grid was built for

    def _write_info(self, program: Program, cells: world_grid.Grid) -> None:
        info = SCENE_INFO.zeros()
        info["count"], info["cull"], info["runs_at"] = program.count, int(self.cull), 4 * cells.cells
        info["modified"] = int(len(program.modifiers) > 1)
        info["dims"][:3], info["origin"][:3] = cells.dims, cells.origin
        info["inv_cell"][:3] = 1.0 / cells.cell
        self.device.queue.write_buffer(self.info, 0, info)

    def _write_profiles(self, profiles: list) -> None:
        data = profile_buffer.words(profiles)
        self.profiles = self._reserve(self.profiles, data.nbytes, wgpu.BufferUsage.STORAGE)
        self.device.queue.write_buffer(self.profiles, 0, data)
        self._profiles = profiles

    @property
    def constants(self) -> dict[str, float]:
        """The pipeline-overridable constants of ``scene.wgsl`` for this encoding (MODIFIERS left at its
        default, on: see ``modified``)."""
        return {"HINTS": 0.0 if self.flat else 1.0}

    @property
    def modified(self) -> bool:
        """Whether the encoded scene has a node with modifiers: a pipeline for it alone may set scene.wgsl's
        MODIFIERS (compiled out where off; the one that draws every scene keeps it on)."""
        return self.program is not None and len(self.program.modifiers) > 1

    def entries(self, sample: bool = True) -> list[dict]:
        """Bind group entries for the scene's bindings, numbered as ``SCENE_BINDINGS`` declares them;
        ``sample``: with the materials, for entry points that call ``scene_sample`` (an automatic layout
        holds only the bindings its entry point uses)."""
        buffers = {"insts": self.insts, "scene_info": self.info, "cells": self.grid, "mesh_grids": self.atlas.heads,
                   "profiles": self.profiles, "mods": self.mods}
        out = [{"binding": SCENE_BINDINGS.numbers[name], "resource": {"buffer": b, "offset": 0, "size": b.size}}
               for name, b in buffers.items()]
        out.append({"binding": SCENE_BINDINGS.numbers["mesh_atlas"], "resource": self.atlas.view})
        if sample:
            out.append({"binding": MATERIAL_BINDINGS.numbers["materials"],
                        "resource": {"buffer": self.materials, "offset": 0, "size": self.materials.size}})
        return out


MESH_CODES = [SPEC.code]
PROFILE_CODES = [EXTRUDE.code, REVOLVE.code]


def _holds(program: Program, rows: list[tuple[int, int]], codes: list[int]) -> bool:
    """Whether instructions ``rows`` (half-open ranges) of ``program`` hold one of ``codes``."""
    ints = program.data.view(np.int32)
    return any(np.isin(ints[a:b, CODE], codes).any() for a, b in rows if b > a)


HALF_MAX = 65504.0  # the largest half float: the stack keeps emission as one


def materials(program: Program, start: int = 0, end: int | None = None) -> np.ndarray:
    """The MATERIAL records of instructions ``start:end`` (zeros but for primitives), in instruction order."""
    end = program.count if end is None else end
    out = MATERIAL.zeros(end - start)
    prim = np.flatnonzero(program.data.view(np.int32)[start:end, CODE] < CODE_PUSH)
    nodes = list(map(program.nodes.__getitem__, (prim + start).tolist()))
    if nodes:  # (every field of a node in one pass over them: see copper.gpu.program._columns)
        values = chain.from_iterable(map(attrgetter(*Primitive.MATERIAL), nodes))
        values = np.fromiter(values, np.float64, len(nodes) * len(Primitive.MATERIAL)).reshape(len(nodes), -1)
        for j, name in enumerate(Primitive.MATERIAL):
            out[name][prim] = values[:, j]
        np.minimum(out["emission"], HALF_MAX, out=out["emission"])
    return out
