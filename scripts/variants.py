#!/usr/bin/env python3
"""The OpenMP variants as patch series over base/sbvh (patches/, docs/variants.md).

  variants.py list [--names] [--openmp]
                                       variants (from patches/series.*) and their patches
  variants.py markdown                 the variant table (variant, group, patches in order,
                                       Tunable) with the counts of variants and binaries, as the
                                       Markdown that README.md and docs/variants.md hold
  variants.py cmake --out DIR [--extra NAME=SERIES ...]
                                       prepare every variant and print them for CMake as
                                       NAME|SOURCE_DIR|openmp-or-serial|GROUP, ';'-separated
  variants.py prepare --out DIR [V ...] [NAME=SERIES ...]
                                       DIR/V/base/sbvh = base/sbvh with series.V applied by
                                       quilt (redone only when base/sbvh or the patches changed)
  variants.py check                    the rules of docs/variants.md: every patch has its DEP-3
                                       header and touches only base/sbvh; a patch of the paper's
                                       series adds only OpenMP lines; every series has its header
                                       and applies with quilt and with `git apply` on a pristine
                                       copy of base/sbvh, each future patch with no offset or
                                       fuzz; no two series make the same patched tree; the base
                                       names no future patch and declares nothing that only a
                                       future patch uses, and core/build.h names no variant
  variants.py refresh                  after an edit of base/sbvh: re-anchor every patch on
                                       the edited base (GNU patch, fuzz allowed), rewrite its
                                       diff with fresh context, keep its header, then check

SBVH_PATCHES and SBVH_BUILDER override the patches folder and base/sbvh (for the tests)."""
from __future__ import annotations

import argparse
import concurrent.futures
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from sbvhlib import paths, registry
from sbvhlib.tally import Tally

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


def check_patch(path: Path, paper: bool) -> list[str]:
    """What is wrong with one patch: a missing DEP-3 field, a file outside base/sbvh, and for
    a patch of the paper's series (`paper`) a removed line or an added one that is not an
    OpenMP directive. A future patch may carry code (docs/variants.md)."""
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
            new_file = line.startswith("--- /dev/null") and not paper
            if not new_file and not re.match(rf"^(\+\+\+ b|--- a)/{re.escape(BUILDER_PREFIX)}", line):
                problems.append(f"line {lineno}: touches a file outside {BUILDER_PREFIX}: {line}")
            continue
        if not paper:
            continue
        if line.startswith("-"):
            problems.append(f"line {lineno}: removes a line: {line}")
        elif line.startswith("+") and not ALLOWED_ADDED.match(line[1:]):
            problems.append(f"line {lineno}: adds a line that is not an OpenMP directive: {line}")
    return problems


def apply_notes(output: str) -> list[str]:
    """GNU patch's words for a hunk it placed elsewhere than its header says, or with fuzz."""
    return [line.strip() for line in output.splitlines() if re.search(r"\b(offset|fuzz)\b", line)]


def patched_tree(v: registry.Variant, patches_dir: Path, work: Path) -> tuple[Path, list[str]]:
    """work/base/sbvh = base/sbvh with the series applied by GNU patch, patch by patch with no
    fuzz; the problems, among them each future patch placed at an offset."""
    problems = []
    registry.copy_builder(work)
    for n in v.patches:
        body = split_patch((patches_dir / n).read_text(encoding="utf-8"))[1]
        r = subprocess.run(["patch", "-p1", "--fuzz=0", "--no-backup-if-mismatch", "--reject-file=-"], cwd=work,
                           input=body, capture_output=True, text=True)
        if r.returncode != 0:
            problems.append(f"patch {n} failed: {(r.stdout + r.stderr).strip()}")
            break
        if registry.is_future_patch(n) and apply_notes(r.stdout + r.stderr):
            below = " + ".join(v.patches[:v.patches.index(n)]) or "base/sbvh"
            problems.append(f"{n} does not apply exactly on {below}: {'; '.join(apply_notes(r.stdout + r.stderr))}")
    return work / "base" / "sbvh", problems


def tree_digest(tree: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in tree.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(tree)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def check_series(v: registry.Variant, patches_dir: Path) -> tuple[list[str], str | None]:
    """What is wrong with one series, and the digest of the tree it makes."""
    problems = [f"{n} missing" for n in v.patches if not (patches_dir / n).exists()]
    if problems:
        return problems, None
    with tempfile.TemporaryDirectory() as tmp:
        q, g = Path(tmp) / "quilt", Path(tmp) / "git"
        tree, problems = patched_tree(v, patches_dir, Path(tmp) / "patch")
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
            for other in (q, g):
                if tree_digest(other / "base" / "sbvh") != tree_digest(tree):
                    problems.append("quilt, git apply and GNU patch disagree on the patched tree")
                    break
        return problems, None if problems else tree_digest(tree)


# An identifier of C++ source, outside comments and string literals.
_IDENT = re.compile(r"\b[A-Za-z_]\w*\b")
# What may stand before a name where a line declares or defines it: a type, perhaps with
# specifiers, attributes and a class qualifier ("[[gnu::cold]] uint32_t Builder::"), or a
# class-key. A call or any other use has nothing, an operator or a keyword before it.
_DECLARATION = re.compile(r"^(template\s*<[^;]*>\s*)?(\[\[[^\]]*\]\]\s*)*"
                          r"((static|inline|constexpr|const|thread_local|explicit|virtual|unsigned|signed)\s+)*"
                          r"(struct|class|namespace|enum(\s+class)?|[\w:]*\w(<[^;=()]*>)?\s*[*&]*)\s+(\w+::\s*)*$")
_NOT_A_TYPE = {"return", "case", "else", "new", "delete", "throw", "goto", "do", "sizeof", "co_return"}


def code_lines(text: str) -> list[str]:
    """The lines of C++ source with comments and string literals blanked."""
    text = re.sub(r"/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group()), text, flags=re.S)
    text = re.sub(r'"(\\.|[^"\\])*"', '""', text)
    return [line.split("//")[0] for line in text.splitlines()]


def declared_only(name: str, lines: list[str]) -> bool:
    """Whether `name` occurs in `lines` and every occurrence declares or defines it."""
    found = False
    for line in lines:
        for m in re.finditer(rf"\b{re.escape(name)}\b", line):
            found = True
            prefix = line[:m.start()].strip()
            first = prefix.split()[0] if prefix else ""
            bare = re.sub(r"\b(static|inline|constexpr|const|thread_local|explicit|virtual)\b", "", prefix).strip()
            if not bare or first in _NOT_A_TYPE or not _DECLARATION.match(prefix + " "):
                return False
    return found


def check_base(patches_dir: Path, variants: list[registry.Variant]) -> list[str]:
    """The base is the paper's builder: base/sbvh names no future patch or future variant, and
    declares nothing that only a future patch's added lines use; core/build.h names no variant."""
    problems = []
    future = [v for v in variants if v.group == "future"]
    future_patches = sorted({n for v in future for n in v.patches if registry.is_future_patch(n)})
    names = [n.removesuffix(".patch") for n in future_patches] + [v.name for v in future]
    base_files = sorted(p for p in paths.BUILDER.rglob("*") if p.is_file())
    base_lines = {p: code_lines(p.read_text(encoding="utf-8")) for p in base_files}
    for p in base_files:
        text = p.read_text(encoding="utf-8")
        for n in names:
            if re.search(rf"\b{re.escape(n)}\b", text):
                problems.append(f"base/sbvh/{p.relative_to(paths.BUILDER)} names {n}, which is beyond the paper")
    interface = paths.ROOT / "base" / "core" / "build.h"
    if interface.exists():
        text = interface.read_text(encoding="utf-8")
        for v in variants[1:]:
            if re.search(rf"\b{re.escape(v.name)}\b", text):
                problems.append(f"base/core/build.h names the variant {v.name}")
    every_base_line = [line for lines in base_lines.values() for line in lines]
    for n in future_patches:
        body = split_patch((patches_dir / n).read_text(encoding="utf-8"))[1]
        added = code_lines("\n".join(line[1:] for line in body.splitlines()
                                      if line.startswith("+") and not line.startswith("+++")))
        used = {m.group() for line in added for m in _IDENT.finditer(re.sub(r"\bnamespace\s+\w+", "", line))}
        for name in sorted(used):
            if declared_only(name, every_base_line):
                problems.append(f"base/sbvh declares {name} but only {n} uses it")
    return problems


def cmd_check(patches_dir: Path) -> int:
    tally = Tally()
    try:
        variants = registry.load(patches_dir)
    except registry.RegistryError as e:
        tally.fail("registry", str(e))
        return tally.finish()
    paper_patches = {n for v in variants[1:] if v.group != "future" for n in v.patches}
    patches = sorted(patches_dir.glob("*.patch"))
    for p in patches:
        problems = check_patch(p, paper=p.name in paper_patches)
        if p.name in paper_patches and registry.is_future_patch(p.name):
            problems.append("a future-*.patch is in a series of the paper")
        tally.record(p.name, problems)
    used = set()
    digests: dict[str, str] = {registry.BASE_VARIANT: tree_digest(paths.BUILDER)}
    # The series apply in temporary folders of their own: at once, one per core.
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        checked = list(pool.map(lambda v: check_series(v, patches_dir), variants[1:]))
    for v, (problems, digest) in zip(variants[1:], checked):
        used.update(v.patches)
        same = [name for name, d in digests.items() if d == digest]
        if same:
            problems.append(f"makes the same patched base/sbvh as {same[0]}: a variant is a set of patches")
        if digest:
            digests[v.name] = digest
        tally.record(f"{v.series.name} ({len(v.patches)} patches)", problems)
    for p in patches:
        if p.name not in used:
            tally.fail(p.name, "in no series")
    tally.record("the base (base/sbvh, core/build.h)", check_base(patches_dir, variants))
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
            created = not (under / rel).exists()  # a file the patch adds
            d = subprocess.run(["diff", "-U3", "--label", "/dev/null" if created else f"a/{rel}", "--label", f"b/{rel}",
                                os.devnull if created else str(under / rel), str(work / rel)],
                               capture_output=True, text=True)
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
    sub.add_parser("markdown")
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
        if args.cmd == "markdown":
            print(registry.markdown(list(known.values())), end="")
            return 0
        if args.cmd == "cmake":
            _, extras = parse_extras(args.extra)
            chosen = [known[n] for n in args.only] if args.only else list(known.values())
            chosen += extras.values()
            out = []
            for v in chosen:
                prepared = registry.prepare(v, args.out, patches_dir)
                out.append(f"{v.name}|{prepared.source_dir}|{'openmp' if v.uses_openmp else 'serial'}|{v.group}")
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
