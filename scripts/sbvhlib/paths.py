"""Where things are. Every script finds the repository, the patches, the scenes and the build
through here instead of deriving them itself; environment variables override the defaults
for tests and for machines that keep things elsewhere."""
from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
BASE = ROOT / "base"
BUILDER = BASE / "sbvh"                       # the folder the patches change
PATCHES = Path(os.environ.get("SBVH_PATCHES", ROOT / "patches"))
MANIFEST = ROOT / "scenes" / "manifest.json"
FETCH_CONFIG = ROOT / "scenes" / "fetch.json"
GENERATED_SCENES = ROOT / "scenes" / "generated"
SHARED_SCENES = Path(os.environ.get("SBVH_SHARED_SCENES", ROOT.parent / "shared" / "scenes"))
BUILD = Path(os.environ.get("SBVH_BUILD", ROOT / "build"))
RESULTS = ROOT / "results"
COMPILERS = ("gcc", "clang")
CXX = {"gcc": "g++", "clang": "clang++"}     # each compiler's C++ driver, as the Makefile names it


def sbvh_binary(build: Path | str, compiler: str, variant: str) -> Path:
    """The sbvh command of one variant, as CMake lays it out: BUILD/<compiler>/base/sbvh-<V>.
    A tuned spec "V@VALUE" runs V's binary (variants.parse_spec)."""
    return Path(build) / compiler / "base" / f"sbvh-{variant.partition('@')[0]}"


def embree_binary(build: Path | str, compiler: str) -> Path:
    """The Embree driver (tools/embree), which CMake builds only where Embree is installed:
    BUILD/<compiler>/tools/embree/sbvh-embree."""
    return Path(build) / compiler / "tools" / "embree" / "sbvh-embree"


def relative_to_root(path: Path | str) -> str:
    """`path` relative to the repository when it lies inside it, else as given."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)
