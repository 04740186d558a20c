"""What a queue.write_buffer costs the CPU on this device: an edit's grid patch as many small writes (40
of 192 bytes, 32 KB apart, about what a move in clustered 10000 writes: incremental._word_ranges) against
one span holding them all, and larger single writes. Milliseconds an edit, the CPU's (the writes and a
submit), the least of --rounds rounds of 20 edits each (docs/performance.md, seventh session: 8 us a
write on an H100's host as on lavapipe, so merging the ranges saves nothing)."""
import argparse
import time

import numpy as np
import wgpu

from copper.gpu.device import describe
from copper.gpu.device import device as default_device

ap = argparse.ArgumentParser()
ap.add_argument("--rounds", type=int, default=5)
a = ap.parse_args()
dev = default_device()
usage = wgpu.BufferUsage
buf = dev.create_buffer(size=8 << 20, usage=usage.STORAGE | usage.COPY_DST | usage.COPY_SRC)
data = np.zeros(2 << 20, np.uint32)
cases = ((40, 192, 32768), (1, 40 * 32768, 0), (4, 192, 32768), (1, 1 << 20, 0), (1, 4 << 20, 0))
best = {c: float("inf") for c in cases}
for _ in range(a.rounds):
    for calls, nbytes, stride in cases:
        dev.queue.read_buffer(buf, 0, 4)  # (the GPU idle: the writes before are done)
        t0 = time.perf_counter()
        for _ in range(20):
            for i in range(calls):
                dev.queue.write_buffer(buf, i * stride, data[i * stride // 4:(i * stride + nbytes) // 4])
            dev.queue.submit([])
        best[(calls, nbytes, stride)] = min(best[(calls, nbytes, stride)], (time.perf_counter() - t0) / 20 * 1e3)
print(describe())
for (calls, nbytes, stride), ms in best.items():
    print(f"{calls:3d} write(s) of {nbytes:8d} B{f', {stride} B apart' if calls > 1 else '':16s}: {ms:7.3f} ms an edit")
