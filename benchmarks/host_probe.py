"""What a host's CPU side costs, in the units an edit spends (not part of the suite): pure Python, numpy
passes over arrays it keeps and over arrays it allocates each time, fresh pages touched, system calls.
Run it on two hosts to tell a slower CPU from dearer page faults or system calls (a sandboxed kernel).

Usage: python benchmarks/host_probe.py [--reps 5]
"""
import argparse
import mmap
import os
import platform
import time

import numpy as np


def best(f, reps):
    """The least wall time of ``reps`` calls of f, in ms."""
    out = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return 1e3 * min(out)


def python_loop():
    s = 0
    for i in range(1_000_000):
        s += i * i
    return s


A = np.random.default_rng(0).random(1 << 20)   # 8 MB
KEEP = np.empty_like(A)
SMALL = np.random.default_rng(1).random(4096)


def numpy_kept():
    for _ in range(20):
        np.multiply(A, 1.0001, out=KEEP)


def numpy_fresh():
    for _ in range(20):
        _ = A * 1.0001


def numpy_small():
    for _ in range(20000):
        _ = SMALL * 1.0001


def faults():
    """64 MB of fresh anonymous pages, one byte written in each 4 KiB page."""
    m = mmap.mmap(-1, 64 << 20)
    v = np.frombuffer(m, np.uint8)
    v[::4096] = 1
    del v
    m.close()


def syscalls():
    for _ in range(10000):
        os.stat("/")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    print("host:", platform.node(), platform.release(), platform.machine(), "cpus", os.cpu_count())
    try:
        with open("/proc/cpuinfo") as f:
            print(next((line.strip() for line in f if line.startswith("model name")), "model name: ?"))
        with open("/proc/version") as f:
            print("kernel:", f.read().strip())
    except OSError as e:
        print("no /proc:", e)
    rows = [("python loop of 1e6 multiply-adds", python_loop),
            ("numpy: 20 passes over 8 MB into a kept array", numpy_kept),
            ("numpy: 20 passes over 8 MB, a new array each", numpy_fresh),
            ("numpy: 20000 passes over 32 KB", numpy_small),
            ("16384 fresh pages touched (64 MB)", faults), ("10000 os.stat calls", syscalls)]
    for name, f in rows:
        print(f"{name}: {best(f, a.reps):.2f} ms")


if __name__ == "__main__":
    main()
