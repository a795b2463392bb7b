#!/usr/bin/env python3
"""The OpenMP variants as patch series over base/sbvh (patches/, docs/variants.md).

  variants.py list [--names] [--openmp]
                                       variants (from patches/series.*) and their patches
  variants.py cmake --out DIR [--extra NAME=SERIES ...]
                                       prepare every variant and print them for CMake as
                                       NAME|SOURCE_DIR|openmp-or-serial, ';'-separated
  variants.py prepare --out DIR [V ...] [NAME=SERIES ...]
                                       DIR/V/base/sbvh = base/sbvh with series.V applied by
                                       quilt (redone only when base/sbvh or the patches changed)
  variants.py check                    every patch has its DEP-3 header, touches only
                                       base/sbvh and adds only OpenMP lines (the future
                                       series' too); every series has its header and applies
                                       cleanly with quilt and with `git apply --check` on a
                                       pristine copy of base/sbvh
  variants.py refresh                  after an edit of base/sbvh: re-anchor every patch on
                                       the edited base (GNU patch, fuzz allowed), rewrite its
                                       diff with fresh context, keep its header, then check

SBVH_PATCHES and SBVH_BUILDER override the patches folder and base/sbvh (for the tests)."""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sbvhlib import paths  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib.tally import Tally  # noqa: E402

if os.environ.get("SBVH_BUILDER"):
    paths.BUILDER = Path(os.environ["SBVH_BUILDER"]).resolve()

# Lines a patch of the paper's series may add: OpenMP directives, the OpenMP header, blank lines.
ALLOWED_ADDED = re.compile(r"^\s*(#\s*pragma\s+omp\b.*|#\s*include\s*<omp\.h>\s*|)$")
REQUIRED_FIELDS = ("Description:", "Author:", "Forwarded:")
BUILDER_PREFIX = "base/sbvh/"


def split_patch(text: str) -> tuple[str, str]:
    header, sep, body = text.partition("\n---\n")
    return (header + sep, body) if sep else ("", text)


def patched_files(body: str) -> list[str]:
    return [line[len("+++ b/"):].split("\t")[0] for line in body.splitlines() if line.startswith("+++ b/")]


def check_patch(path: Path) -> list[str]:
    """What is wrong with one patch: no line removed and none added but OpenMP directives,
    for the paper's series and the future ones alike (an idea a pragma cannot express goes
    into the base, whose serial form stays the reference: docs/variants.md)."""
    problems = []
    text = path.read_text(encoding="utf-8")
    header, body = split_patch(text)
    if not header:
        problems.append("no '---' line between the DEP-3 header and the diff")
    for f in REQUIRED_FIELDS:
        if not re.search(rf"^{f}", header, re.M):
            problems.append(f"header lacks {f}")
    for lineno, line in enumerate(body.split("\n"), start=header.count("\n") + 1):
        if line.startswith(("+++", "---")):
            if not re.match(rf"^(\+\+\+ b|--- a)/{re.escape(BUILDER_PREFIX)}", line):
                problems.append(f"line {lineno}: touches a file outside {BUILDER_PREFIX}: {line}")
            continue
        if line.startswith("-"):
            problems.append(f"line {lineno}: removes a line: {line}")
        elif line.startswith("+") and not ALLOWED_ADDED.match(line[1:]):
            problems.append(f"line {lineno}: adds a line that is not an OpenMP directive: {line}")
    return problems


def check_series(v: registry.Variant, patches_dir: Path) -> list[str]:
    problems = [f"{n} missing" for n in v.patches if not (patches_dir / n).exists()]
    if problems:
        return problems
    with tempfile.TemporaryDirectory() as tmp:
        q, g = Path(tmp) / "quilt", Path(tmp) / "git"
        registry.copy_builder(q)
        r = registry.quilt_push(q, v, patches_dir)
        if r.returncode != 0:
            problems.append("quilt push -a --fuzz=0 failed: " + (r.stdout + r.stderr).strip())
        registry.copy_builder(g)
        subprocess.run(["git", "init", "-q"], cwd=g, check=True)
        for n in v.patches:
            r = subprocess.run(["git", "apply", "--check", str(patches_dir / n)], cwd=g, capture_output=True, text=True)
            if r.returncode != 0:
                problems.append(f"git apply --check {n}: {r.stderr.strip()}")
                break
            subprocess.run(["git", "apply", str(patches_dir / n)], cwd=g, check=True)
        if not problems:
            for f in sorted((q / "base" / "sbvh").iterdir()):
                if f.read_bytes() != (g / "base" / "sbvh" / f.name).read_bytes():
                    problems.append(f"quilt and git apply disagree on {f.name}")
    return problems


def cmd_check(patches_dir: Path) -> int:
    tally = Tally()
    try:
        variants = registry.load(patches_dir)
    except registry.RegistryError as e:
        tally.fail("registry", str(e))
        return tally.finish()
    patches = sorted(patches_dir.glob("*.patch"))
    for p in patches:
        tally.record(p.name, check_patch(p))
    used = set()
    for v in variants[1:]:
        used.update(v.patches)
        tally.record(f"{v.series.name} ({len(v.patches)} patches)", check_series(v, patches_dir))
    for p in patches:
        if p.name not in used:
            tally.fail(p.name, "in no series")
    return tally.finish()


def refresh_patch(path: Path, below: list[Path] = ()) -> str:
    """Re-anchors one patch on the current base/sbvh with the patches `below` it (those its
    first series stacks under it, already refreshed) applied; returns what happened. Raises
    RuntimeError when a hunk cannot be placed (the patch then needs a hand edit)."""
    text = path.read_text(encoding="utf-8")
    header, body = split_patch(text)
    with tempfile.TemporaryDirectory() as tmp:
        work, under = Path(tmp) / "work", Path(tmp) / "under"
        registry.copy_builder(under)
        for lower in below:
            subprocess.run(["patch", "-p1", "--fuzz=0", "--no-backup-if-mismatch", "-s"], cwd=under,
                           input=split_patch(lower.read_text(encoding="utf-8"))[1], text=True, check=True)
        shutil.copytree(under, work)
        r = subprocess.run(["patch", "-p1", "--fuzz=3", "--no-backup-if-mismatch", "--reject-file=-", "-s"],
                           cwd=work, input=body, capture_output=True, text=True)
        if r.returncode != 0:
            on = "base/sbvh" + "".join(f" + {b.name}" for b in below)
            raise RuntimeError(f"{path.name} no longer applies to {on}:\n{r.stdout}{r.stderr}")
        new_body = ""
        for rel in patched_files(body):
            d = subprocess.run(["diff", "-U3", "--label", f"a/{rel}", "--label", f"b/{rel}",
                                str(under / rel), str(work / rel)], capture_output=True, text=True)
            if d.returncode not in (0, 1):
                raise RuntimeError(f"diff failed for {rel}: {d.stderr}")
            new_body += d.stdout
    if new_body == body:
        return "up to date"
    path.write_text(header + new_body, encoding="utf-8")
    notes = [line.strip() for line in (r.stdout + r.stderr).splitlines() if "fuzz" in line or "offset" in line]
    return "rewritten" + (f" ({'; '.join(notes)})" if notes else "")


def cmd_refresh(patches_dir: Path) -> int:
    """Each patch is refreshed on what its first series (fewest patches first) stacks under
    it, the lower patches before the upper ones."""
    failed = False
    below: dict[str, list[Path]] = {}
    for v in sorted(registry.load(patches_dir)[1:], key=lambda v: len(v.patches)):
        for i, name in enumerate(v.patches):
            below.setdefault(name, [patches_dir / n for n in v.patches[:i]])
    for name in sorted(below, key=lambda n: len(below[n])):
        p = patches_dir / name
        try:
            print(f"{p.name}: {refresh_patch(p, below[name])}")
        except (RuntimeError, subprocess.CalledProcessError) as e:
            failed = True
            print(f"FAIL {e}")
    if failed:
        print("refresh: edit the failing patches by hand (their hunks lost their context), then run again")
        return 1
    print("refresh: review `git diff patches/` (fuzzy placements are listed above), then the check:")
    return cmd_check(patches_dir)


def parse_extras(items: list[str]) -> tuple[list[str], dict[str, registry.Variant]]:
    """Variant names, and NAME=SERIES items (series files outside patches/) as variants."""
    names, extras = [], {}
    for item in items:
        name, _, series = item.partition("=")
        if series:
            extras[name] = registry.parse_series(Path(series), name, require_fields=False)
        names.append(name)
    return names, extras


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    lp = sub.add_parser("list")
    lp.add_argument("--names", action="store_true", help="names only, one line, space-separated")
    lp.add_argument("--openmp", action="store_true", help="only the variants that use OpenMP")
    cp = sub.add_parser("cmake")
    cp.add_argument("--out", required=True)
    cp.add_argument("--extra", nargs="*", default=[], metavar="NAME=SERIES")
    cp.add_argument("--only", nargs="*", default=[], metavar="NAME")
    pp = sub.add_parser("prepare")
    pp.add_argument("--out", required=True)
    pp.add_argument("variants", nargs="*", metavar="V|NAME=SERIES")
    sub.add_parser("check")
    sub.add_parser("refresh")
    args = ap.parse_args(argv)
    patches_dir = paths.PATCHES

    if args.cmd == "check":
        return cmd_check(patches_dir)
    if args.cmd == "refresh":
        return cmd_refresh(patches_dir)
    try:
        known = registry.by_name(patches_dir)
        if args.cmd == "list":
            shown = [v for v in known.values() if v.uses_openmp or not args.openmp]
            if args.names:
                print(" ".join(v.name for v in shown))
            else:
                for v in shown:
                    print(f"{v.name:18} {v.group:9} {' + '.join(v.patches) or '(base/sbvh itself)'}")
            return 0
        if args.cmd == "cmake":
            _, extras = parse_extras(args.extra)
            chosen = [known[n] for n in args.only] if args.only else list(known.values())
            chosen += extras.values()
            out = []
            for v in chosen:
                prepared = registry.prepare(v, args.out, patches_dir)
                default = " ".join(v.declared_defaults)
                out.append(f"{v.name}|{prepared.source_dir}|{'openmp' if v.uses_openmp else 'serial'}|{default}")
            print(";".join(out))
            return 0
        names, extras = parse_extras(args.variants)
        for n in names or list(known):
            v = extras.get(n) or known.get(n)
            if v is None:
                sys.exit(f"variants.py: unknown variant {n}; known: {', '.join(known)}")
            if registry.prepare(v, args.out, patches_dir).redone:
                print(f"variants: prepared {v.name} ({len(v.patches)} patches)")
        return 0
    except (registry.RegistryError, KeyError) as e:
        print(f"variants.py: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
