"""The variant registry: the one list of builder variants, read from patches/series.*.

A variant is base/sbvh with the patches its series file names applied in order; NoOpenMP is
base/sbvh itself. Each series file starts with comment lines that describe the variant:

    # Summary: one line saying what the variant changes
    # Group: tasking | axis-only | future
    # Paper: where the paper defines it (e.g. "section 4.2"), or "no"
    # Order: its position in the paper's list of section 4.2 (sorts tables and figures)
    # Tunable: option (optional: the `sbvh build` option, added by the variant's top patch,
    #          that the sweep's spec "V@VALUE" sets; its default lives in that patch)

A tunable variant is run as the spec "V@VALUE" (V's binary with --option VALUE), which the
sweep treats as a variant of its own (parse_spec, spec_args). The header is followed by
patch file names, one per line (quilt reads the same file and skips comments). A patch
named future-*.patch belongs to the variants beyond the paper and may carry code; the
paper's patches add only OpenMP lines (scripts/variants.py check).
CMake (through `variants.py cmake`), the Makefile (`variants.py list --names`), every script
and the figures read the variants from here, so adding a series file adds a variant
everywhere."""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from . import paths

BASE_VARIANT = "NoOpenMP"
# Builders measured beside the variants that are no variant of base/sbvh (no series file,
# their own binary): external baselines, whose cells the results keep apart from every
# verdict on the paper's claims. Embree: tools/embree (docs/beyond-the-paper.md, "The Embree row").
EMBREE = "Embree"
BASELINES = (EMBREE,)
GROUPS = ("serial", "tasking", "axis-only", "future", "test")
FIELDS = ("Summary", "Group", "Paper", "Order")
OPTIONAL_FIELDS = ("Tunable",)
_FIELD_RE = re.compile(r"^#\s*([A-Z][A-Za-z-]*):\s*(.*?)\s*$")
_OPTION = r"[a-z][a-z0-9]*(-[a-z0-9]+)*"  # a Tunable: an option name without its "--"
# The patch whose chunked searches follow the thread count (Builder::search_chunks), so that
# a variant with it has another task graph at P threads than at one.
THREAD_DEPENDENT_GRAPH_PATCH = "future-parallel-top.patch"


def is_future_patch(name: str) -> bool:
    """A patch of the variants beyond the paper: it may carry code, not only OpenMP lines."""
    return name.startswith("future-")


class RegistryError(Exception):
    pass


@dataclass(frozen=True)
class Variant:
    name: str
    summary: str
    group: str                      # serial (the base), tasking, axis-only, future, test
    paper: str                      # where the paper defines it, or "no"
    order: int
    patches: tuple[str, ...] = ()   # in stacking order
    series: Path | None = None      # None for the base
    tunable: str | None = None      # the option "V@VALUE" sets (without its "--")

    @property
    def graph_depends_on_threads(self) -> bool:
        """Its split searches run in chunks whose number and reach follow the thread count
        (Builder::search_chunks), so its task graph at P threads is not that of one thread."""
        return THREAD_DEPENDENT_GRAPH_PATCH in self.patches

    @property
    def is_base(self) -> bool:
        return self.series is None

    @property
    def uses_openmp(self) -> bool:
        return bool(self.patches)

    @property
    def parallel_recursion(self) -> bool:
        """The recursion runs as tasks, so node numbering depends on scheduling."""
        return self.group in ("tasking", "future")

    @property
    def deterministic_order(self) -> bool:
        """The node order is the base's, whatever the thread count (serial recursion)."""
        return self.group in ("serial", "axis-only")

    def source_dir(self, variant_root: Path | str) -> Path:
        """Where this variant's builder sources are: base/sbvh itself for the base, else
        the patched copy that prepare() makes under variant_root."""
        return paths.BUILDER if self.is_base else Path(variant_root) / self.name / "base" / "sbvh"


BASE = Variant(BASE_VARIANT, "the serial builder, no OpenMP", "serial", "section 4.2", 0)


def parse_series(path: Path | str, name: str | None = None, require_fields: bool = True) -> Variant:
    path = Path(path)
    name = name or path.name.split(".", 1)[1]
    meta: dict[str, str] = {}
    patches: list[str] = []
    for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        text = line.strip()
        if not text:
            continue
        if text.startswith("#"):
            m = _FIELD_RE.match(text)
            if m and m.group(1) not in FIELDS + OPTIONAL_FIELDS:
                raise RegistryError(f"{path}:{lineno}: '# {m.group(1)}:' is not a field of a series header "
                                    f"(fields: {', '.join(FIELDS + OPTIONAL_FIELDS)}; a variant is its patches, "
                                    f"and a setting is an option of the patch that adds its code)")
            if m:
                meta[m.group(1)] = m.group(2)
            continue
        patches.append(text.split()[0])
    missing = [f for f in FIELDS if f not in meta]
    if require_fields and missing:
        raise RegistryError(f"{path}: the header lacks {', '.join('# ' + f + ':' for f in missing)}")
    group = meta.get("Group", "test")
    if group not in GROUPS:
        raise RegistryError(f"{path}: Group '{group}' is not one of {', '.join(GROUPS)}")
    try:
        order = int(meta.get("Order", "1000"))
    except ValueError:
        raise RegistryError(f"{path}: Order '{meta['Order']}' is not an integer") from None
    if not patches:
        raise RegistryError(f"{path}: names no patch")
    tunable = meta.get("Tunable")
    if tunable is not None and not re.fullmatch(_OPTION, tunable):
        raise RegistryError(f"{path}: Tunable '{tunable}' is not an option name (such as task-cutoff)")
    return Variant(name, meta.get("Summary", ""), group, meta.get("Paper", "no"), order, tuple(patches), path, tunable)


# load()'s parsed registries, by folder and the name, time and size of every series file, so
# that the scripts, which ask for the registry at every cell and sample, parse it once and an
# edited series file is read again.
_LOADED: dict[tuple, tuple[Variant, ...]] = {}


def load(patches_dir: Path | str | None = None) -> list[Variant]:
    """Every variant, the base first, then by Order and name."""
    d = Path(patches_dir or paths.PATCHES)
    files = [p for p in sorted(d.glob("series.*")) if not p.name.endswith("~")]
    stamps = []
    for p in files:
        st = p.stat()
        stamps.append((p.name, st.st_mtime_ns, st.st_size))
    key = (str(d.resolve()), tuple(stamps))
    if key not in _LOADED:
        _LOADED[key] = tuple(_parse_registry(d, files))
    return list(_LOADED[key])


def _parse_registry(d: Path, files: list[Path]) -> list[Variant]:
    out = [BASE]
    for series in files:
        out.append(parse_series(series))
    names = [v.name for v in out]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise RegistryError(f"{d}: variants defined twice: {', '.join(dupes)}")
    return sorted(out, key=lambda v: (not v.is_base, v.order, v.name))


def names(patches_dir: Path | str | None = None) -> list[str]:
    return [v.name for v in load(patches_dir)]


def parse_spec(spec: str) -> tuple[str, int | None]:
    """"V" -> (V, None); "V@VALUE" -> (V, VALUE), VALUE a non-negative integer."""
    name, at, value = spec.partition("@")
    if not at:
        return name, None
    if not value.isdigit():
        raise RegistryError(f"variant spec '{spec}': the value after @ must be a non-negative integer")
    return name, int(value)


def check_spec(spec: str, variants: dict[str, Variant]) -> Variant:
    """The variant a spec runs; raises RegistryError for an unknown name, or a value given
    to a variant with no Tunable."""
    name, value = parse_spec(spec)
    if name not in variants:
        raise RegistryError(f"unknown variant '{name}'; known: {', '.join(variants)}")
    v = variants[name]
    if value is not None and not v.tunable:
        raise RegistryError(f"variant spec '{spec}': {name} has no Tunable parameter")
    return v


def spec_args(spec: str, variants: dict[str, Variant]) -> list[str]:
    """The options a spec's runs add: ["--TUNABLE", "VALUE"] for "V@VALUE", else none."""
    v, (_, value) = check_spec(spec, variants), parse_spec(spec)
    return [f"--{v.tunable}", str(value)] if value is not None else []


def by_name(patches_dir: Path | str | None = None) -> dict[str, Variant]:
    return {v.name: v for v in load(patches_dir)}


def group(name: str, patches_dir: Path | str | None = None) -> list[str]:
    """Names of the variants of one group, in registry order."""
    return [v.name for v in load(patches_dir) if v.group == name]


# ---------------------------------------------------------------- the generated Markdown

# The lines around the generated text in README.md and docs/ (tests/test_docs.py compares
# what lies between them with markdown()).
MARKDOWN_BEGIN = "<!-- variants:begin (generated by `python3 scripts/variants.py markdown`; edit patches/series.*) -->"
MARKDOWN_END = "<!-- variants:end -->"


def counts(variants: list[Variant], compilers: tuple[str, ...] | list[str] | None = None) -> dict[str, int]:
    """The numbers the text states: variants, of them those beyond the paper and those with
    OpenMP, compilers, and the sbvh binaries `make` builds (one per variant and compiler)."""
    compilers = tuple(compilers or paths.COMPILERS)
    return {"variants": len(variants),
            "future": sum(v.group == "future" for v in variants),
            "openmp": sum(v.uses_openmp for v in variants),
            "compilers": len(compilers),
            "binaries": len(variants) * len(compilers)}


def markdown(variants: list[Variant], compilers: tuple[str, ...] | list[str] | None = None) -> str:
    """The variant table, with a sentence of counts above it, as Markdown between the
    MARKDOWN_BEGIN and MARKDOWN_END lines: variant, group, its patches in stacking order
    (patches/<name>.patch) and its Tunable option, in registry order."""
    compilers = tuple(compilers or paths.COMPILERS)
    n = counts(variants, compilers)
    lines = [MARKDOWN_BEGIN,
             f"{n['variants']} variants: the base and one per series file, {n['future']} of them beyond "
             f"the paper. `make` builds each with {' and '.join(compilers)}: {n['binaries']} binaries, "
             f"`build/<compiler>/base/sbvh-<Variant>`.",
             "",
             "| variant | group | patches, in order (`patches/<name>.patch`) | tunable |",
             "|---|---|---|---|"]
    for v in variants:
        patches = ", ".join(p.removesuffix(".patch") for p in v.patches) or "none: `base/sbvh` itself"
        cells = [v.name, v.group, patches, f"`--{v.tunable}`" if v.tunable else ""]
        lines.append("| " + " | ".join(cells).rstrip() + " |")
    lines.append(MARKDOWN_END)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- patched copies

@dataclass
class Prepared:
    variant: Variant
    source_dir: Path
    redone: bool = False


def quilt_push(workdir: Path, variant: Variant, patches_dir: Path) -> subprocess.CompletedProcess:
    """Apply the variant's series in `workdir` (holding base/sbvh) with quilt, no fuzz."""
    env = {"QUILT_PATCHES": str(patches_dir), "QUILT_SERIES": str(Path(variant.series).resolve()), "QUILT_PC": ".pc"}
    return subprocess.run(["quilt", "push", "-a", "--fuzz=0", "-q"], cwd=workdir, env=dict(os.environ, **env),
                          capture_output=True, text=True)


def copy_builder(dest: Path, builder: Path | None = None) -> None:
    """dest/base/sbvh = a copy of the builder folder."""
    (dest / "base").mkdir(parents=True, exist_ok=True)
    shutil.copytree(builder or paths.BUILDER, dest / "base" / "sbvh")


def fingerprint(variant: Variant, patches_dir: Path, builder: Path | None = None) -> str:
    h = hashlib.sha256()
    b = Path(builder or paths.BUILDER)
    for f in sorted(b.iterdir()):
        h.update(f.name.encode() + f.read_bytes())
    h.update(Path(variant.series).read_bytes())
    for p in variant.patches:
        h.update(p.encode() + (patches_dir / p).read_bytes())
    return h.hexdigest()


def prepare(variant: Variant, out: Path | str, patches_dir: Path | str | None = None) -> Prepared:
    """OUT/<V>/base/sbvh = base/sbvh with the variant's series applied by quilt; redone only
    when base/sbvh, the series or one of its patches changed. The base needs no copy."""
    patches_dir = Path(patches_dir or paths.PATCHES)
    if variant.is_base:
        return Prepared(variant, paths.BUILDER)
    dest = Path(out) / variant.name
    stamp = dest / ".fingerprint"
    fp = fingerprint(variant, patches_dir)
    if stamp.exists() and stamp.read_text() == fp:
        return Prepared(variant, variant.source_dir(out))
    # A private temporary, renamed into place: two configures preparing at once (make -j)
    # cannot see each other's half-patched copies.
    tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    copy_builder(tmp)
    r = quilt_push(tmp, variant, patches_dir)
    if r.returncode != 0:
        shutil.rmtree(tmp, ignore_errors=True)
        raise RegistryError(f"{Path(variant.series).name} does not apply:\n{r.stdout}{r.stderr}")
    (tmp / ".fingerprint").write_text(fp)
    old = dest.with_name(f".{dest.name}.{os.getpid()}.old")
    if dest.exists():
        dest.rename(old)
    try:
        tmp.rename(dest)
    except OSError:  # another process put its copy there first; same inputs, same files
        shutil.rmtree(tmp, ignore_errors=True)
        if not (stamp.exists() and stamp.read_text() == fp):
            raise
    shutil.rmtree(old, ignore_errors=True)
    return Prepared(variant, variant.source_dir(out), redone=True)
