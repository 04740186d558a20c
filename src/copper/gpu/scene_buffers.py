"""The scene on the GPU: the instruction buffer and its header, rewritten on every edit."""

from __future__ import annotations

import numpy as np
import wgpu

from ..scene import Node, Scene
from ..scene.fields import revision
from .program import INST_FLOATS, Program, encode


class SceneBuffers:
    """Bindings 0 (instructions) and 1 (their count) of every shader that includes ``scene.wgsl``."""

    def __init__(self, device: wgpu.GPUDevice, cull: bool = True):
        self.device = device
        self.cull = cull  # False: evaluate every node at every point (the brute-force reference)
        self.info = device.create_buffer(size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        self.insts: wgpu.GPUBuffer | None = None
        self.generation = 0  # bumped when the instruction buffer is replaced, so bind groups are rebuilt
        self.program: Program | None = None
        self._key = None
        self._reserve(64)

    def _reserve(self, count: int) -> None:
        size = max(count, 1) * INST_FLOATS * 4
        if self.insts is not None and self.insts.size >= size:
            return
        capacity = 1 << (max(count, 64) - 1).bit_length()  # grow by powers of two
        self.insts = self.device.create_buffer(
            size=capacity * INST_FLOATS * 4, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST)
        self.generation += 1

    def update(self, scene: Scene | Node, selected=frozenset()) -> Program:
        """Encode ``scene`` and upload it; a scene that has not changed since the last call (same object,
        same model revision, same selection) is not encoded again."""
        key = (id(scene), revision(), frozenset(selected))
        if self.program is not None and key == self._key:
            return self.program
        program = encode(scene, selected)
        self._key = key
        self._reserve(program.count)
        if program.count:
            self.device.queue.write_buffer(self.insts, 0, program.data)
        self.device.queue.write_buffer(self.info, 0, np.array([program.count, int(self.cull), 0, 0], dtype=np.uint32))
        self.program = program
        return program

    def entries(self) -> list[dict]:
        return [
            {"binding": 0, "resource": {"buffer": self.insts, "offset": 0, "size": self.insts.size}},
            {"binding": 1, "resource": {"buffer": self.info, "offset": 0, "size": 16}},
        ]
