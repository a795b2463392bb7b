#!/usr/bin/env python3
"""Write the fuzz targets' seed corpus, fuzz/corpus/<target>/ (sbvhlib/fuzz_corpus.py says what
goes in), from the generated scenes and the scene loader tests' files. Rewrites those folders.

Usage: fuzz_corpus.py --scenes scenes/generated --loader-files build/gcc/tests/tmp/scene_loader"""
from __future__ import annotations

import argparse
import pathlib

from sbvhlib import fuzz_corpus


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=pathlib.Path, required=True, help="folder of generated .glb scenes")
    ap.add_argument("--loader-files", type=pathlib.Path, required=True,
                    help="the loader tests' files (build/<c>/tests/tmp/scene_loader)")
    args = ap.parse_args()
    fuzz_corpus.write(args.scenes, args.loader_files)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
