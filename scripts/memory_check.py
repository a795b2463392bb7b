#!/usr/bin/env python3
"""The memory and undefined-behaviour check of `make test`: the C++ tests and the sbvh command,
built by clang with AddressSanitizer + UndefinedBehaviorSanitizer (`make memory-check`,
build/asan: the serial base builder, the loader with tinygltf compiled in, the renderer), on
the stiff and the small generated scenes. Any sanitizer report (a memory error, a leak, UB)
fails it.

Usage: memory_check.py [--build build/asan] [--max-triangles 10000] [--jobs N]"""
from __future__ import annotations

import argparse

from sbvhlib import memory_check


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build/asan", help="the sanitized build folder (make memory-check)")
    ap.add_argument("--max-triangles", type=int, default=10_000,
                    help="generated scenes up to this size are built, verified and rendered")
    ap.add_argument("--jobs", type=int, default=0, help="ctest's parallel jobs (0: the CPU count)")
    args = ap.parse_args()
    return memory_check.run(args.build, args.max_triangles, args.jobs)


if __name__ == "__main__":
    raise SystemExit(main())
