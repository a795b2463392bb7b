#!/usr/bin/env python3
"""Fetch the paper's six scenes (scenes/fetch.json) from their publishers and convert each
to a geometry-only GLB at its 'out' path (scenes/fetched/NAME.glb), which the sweep's
`paper` scale then uses.

For each scene: download the archive into a temporary folder (or take it from --downloads
DIR, where a browser download can be put by hand: the file name is the URL's last part),
check its size and sha256 where scenes/fetch.json knows them, extract the member(s), convert
OBJ or PLY to GLB (other formats with `assimp export` when it is on PATH), and only then move
the GLB into place, with a NAME.glb.json stamp beside it. A scene whose download, check or
conversion fails changes nothing on disk; the others go on. Exit status 1 when any failed.

Usage: fetch_scenes.py [--only NAME ...] [--list] [--downloads DIR] [--force]
                       [--config scenes/fetch.json] [--out-root .] [--timeout 60]"""
import argparse
import datetime
import fnmatch
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
import zipfile
from collections.abc import Callable, Sequence

from sbvhlib.files import copy_file_atomic, read_json, sha256_of, write_json_atomic
from sbvhlib.paths import FETCH_CONFIG, ROOT


class FetchError(Exception):
    pass


def archive_name(entry: dict) -> str:
    return os.path.basename(urllib.parse.urlparse(entry["url"]).path) or f"{entry['name']}.{entry.get('archive', 'zip')}"


def human(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024.0


def download(url: str, dest: str, timeout: float, log: Callable[[str], None]) -> None:
    """Stream url to dest; FetchError with the reason on any failure (dest is then partial
    and lies in a temporary folder that the caller removes)."""
    req = urllib.request.Request(url, headers={"User-Agent": "sbvh-reproduction-fetch/1"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r, open(dest, "wb") as out:
            total = r.headers.get("Content-Length")
            total = int(total) if total and total.isdigit() else None
            done, last = 0, time.monotonic()
            while True:
                block = r.read(1 << 20)
                if not block:
                    break
                out.write(block)
                done += len(block)
                if time.monotonic() - last > 5:
                    last = time.monotonic()
                    log(f"    {human(done)}" + (f" of {human(total)}" if total else ""))
            if total is not None and done != total:
                raise FetchError(f"download ended after {done} of {total} bytes")
    except urllib.error.HTTPError as e:
        raise FetchError(f"HTTP {e.code} {e.reason}") from None
    except urllib.error.URLError as e:
        raise FetchError(f"cannot reach the server ({e.reason})") from None
    except (OSError, ValueError) as e:  # timeouts, resets, bad URLs
        raise FetchError(f"{type(e).__name__}: {e}") from None


def members(archive: str, kind: str, patterns: Sequence[str]) -> list[str]:
    """Names inside the archive matching any glob (case-insensitive), largest first."""
    if kind == "zip":
        with zipfile.ZipFile(archive) as z:
            names = [(i.filename, i.file_size) for i in z.infolist() if not i.is_dir()]
    elif kind in ("tar.gz", "tgz", "tar", "tar.bz2", "tar.xz"):
        with tarfile.open(archive) as t:
            names = [(m.name, m.size) for m in t.getmembers() if m.isfile()]
    else:
        return [os.path.basename(archive)]
    names = [(n, s) for n, s in names if "__MACOSX" not in n]
    chosen = [(n, s) for n, s in names if any(fnmatch.fnmatch(n.lower(), p.lower()) for p in patterns)]
    if not chosen:
        listing = ", ".join(n for n, _ in sorted(names, key=lambda x: -x[1])[:12])
        raise FetchError(f"no member matches {patterns}; the archive holds: {listing}")
    return [n for n, _ in sorted(chosen, key=lambda x: -x[1])]


def extract(archive: str, kind: str, name: str, dest_dir: str) -> str:
    safe = os.path.normpath(name).lstrip(os.sep)
    if safe.startswith(".."):
        raise FetchError(f"unsafe member path {name}")
    out = os.path.join(dest_dir, safe)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    if kind == "zip":
        with zipfile.ZipFile(archive) as z, z.open(name) as src, open(out, "wb") as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
    elif kind in ("tar.gz", "tgz", "tar", "tar.bz2", "tar.xz"):
        with tarfile.open(archive) as t:
            src = t.extractfile(name)
            if src is None:
                raise FetchError(f"{name} is not a regular file")
            with src, open(out, "wb") as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
    else:
        shutil.copyfile(archive, out)
    return out


def convert_files(paths: list[str], fmt: str | None, tmp: str, log: Callable[[str], None]) -> tuple[str, dict | None]:
    from sbvhlib import meshconv
    parts = []
    for p in paths:
        ext = (fmt or os.path.splitext(p)[1].lstrip(".")).lower()
        log(f"  converting {os.path.basename(p)} ({human(os.path.getsize(p))}, {ext})")
        if ext in ("obj", "ply"):
            try:
                parts.append(meshconv.convert(p, ext, progress=lambda d, s: log(f"    read {human(d)} of {human(s)}")))
            except meshconv.MeshError as e:
                raise FetchError(f"conversion of {os.path.basename(p)} failed: {e}") from None
            continue
        assimp = shutil.which("assimp")
        if not assimp:
            raise FetchError(f".{ext} needs a converter: install Debian's assimp-utils (`assimp export IN OUT.glb`) "
                             f"or convert it to OBJ/GLB by hand (e.g. in Blender) and put it at the scene's 'out' path")
        out = os.path.join(tmp, "assimp.glb")
        r = subprocess.run([assimp, "export", p, out, "-fglb2"], capture_output=True, text=True)
        if r.returncode != 0 or not os.path.exists(out):
            raise FetchError(f"assimp could not convert {os.path.basename(p)}: {(r.stdout + r.stderr)[-500:]}")
        return out, None
    pos, tri, groups = meshconv.merge(parts)
    out = os.path.join(tmp, "scene.glb")
    meshconv.write_glb(out, pos, tri)
    return out, {"vertices": int(len(pos)), "triangles": int(len(tri)), "groups": groups}


def fetch_one(entry: dict, args: argparse.Namespace, log: Callable[[str], None]) -> str:
    out = os.path.normpath(os.path.join(args.out_root, entry["out"]))
    stamp = out + ".json"
    if os.path.exists(out) and not args.force:
        log(f"{entry['name']}: already fetched ({os.path.relpath(out, args.out_root)}); --force to fetch again")
        return "present"
    kind = entry.get("archive", "zip")
    with tempfile.TemporaryDirectory(prefix=f"fetch-{entry['name']}-") as tmp:
        name = archive_name(entry)
        local = os.path.join(args.downloads, name) if args.downloads else None
        if local and os.path.isfile(local):
            archive = local
            log(f"{entry['name']}: using {local}")
        else:
            if not entry.get("url"):
                raise FetchError("no URL known; download it by hand into --downloads DIR")
            archive = os.path.join(tmp, name)
            log(f"{entry['name']}: downloading {entry['url']}")
            download(entry["url"], archive, args.timeout, log)
        size = os.path.getsize(archive)
        if entry.get("archive_bytes") and size != entry["archive_bytes"]:
            raise FetchError(f"{name} is {size} bytes, scenes/fetch.json expects {entry['archive_bytes']}")
        digest = sha256_of(archive)
        if entry.get("sha256"):
            if digest != entry["sha256"].lower():
                raise FetchError(f"{name}: sha256 {digest} differs from the expected {entry['sha256']}")
            log(f"  sha256 ok ({digest[:16]}...)")
        else:
            log(f"  sha256 {digest} ({human(size)}): not pinned in scenes/fetch.json, nothing to compare with")
        names = members(archive, kind, entry.get("member") or ["*"])
        files = [extract(archive, kind, n, os.path.join(tmp, "x")) for n in names]
        glb, info = convert_files(files, entry.get("format"), tmp, log)
        if info and entry.get("paper_triangles") and info["triangles"] != entry["paper_triangles"]:
            log(f"  note: {info['triangles']:,} triangles, the paper reports {entry['paper_triangles']:,}")
        if args.downloads and archive != local:
            copy_file_atomic(archive, os.path.join(args.downloads, name))
        # Only now is anything written at the destination.
        copy_file_atomic(glb, out)
        write_json_atomic(stamp, {
            "name": entry["name"], "url": entry.get("url"), "archive": name, "archive_bytes": size,
            "archive_sha256": digest, "members": names, "converted": info,
            "fetched": datetime.datetime.now().astimezone().isoformat(timespec="seconds")})
        log(f"{entry['name']}: wrote {os.path.relpath(out, args.out_root)}"
            + (f" ({info['triangles']:,} triangles)" if info else ""))
    return "fetched"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(FETCH_CONFIG))
    ap.add_argument("--out-root", default=str(ROOT), help="paths in the config are relative to this (default: the repo)")
    ap.add_argument("--only", nargs="+", metavar="NAME")
    ap.add_argument("--downloads", help="folder for archives: used instead of downloading when the file is "
                                        "there, and where fresh downloads are kept")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds without data before a download fails")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--list", action="store_true")
    args = ap.parse_args(argv)
    cfg = read_json(args.config)
    if cfg is None:
        print(f"fetch_scenes.py: cannot read {args.config}", file=sys.stderr)
        return 2
    scenes = cfg.get("scenes", [])
    if args.only:
        unknown = sorted(set(args.only) - {s["name"] for s in scenes})
        if unknown:
            print(f"fetch_scenes.py: unknown scenes {unknown}; known: {[s['name'] for s in scenes]}", file=sys.stderr)
            return 2
        scenes = [s for s in scenes if s["name"] in args.only]
    if args.list:
        for s in scenes:
            out = os.path.join(args.out_root, s["out"])
            state = "fetched" if os.path.exists(out) else "not fetched"
            print(f"{s['name']:16s} {state:12s} {s.get('paper_triangles') or 0:>11,} tris  {s.get('url')}")
        return 0

    def log(msg):
        print(msg, flush=True)

    failed = []
    for entry in scenes:
        try:
            fetch_one(entry, args, log)
        except FetchError as e:
            failed.append(entry["name"])
            print(f"{entry['name']}: FAILED: {e}. Nothing was changed for this scene.", file=sys.stderr, flush=True)
        except (OSError, zipfile.BadZipFile, tarfile.TarError) as e:
            failed.append(entry["name"])
            print(f"{entry['name']}: FAILED: {type(e).__name__}: {e}. Nothing was changed for this scene.",
                  file=sys.stderr, flush=True)
    if failed:
        print(f"fetch_scenes.py: {len(failed)} of {len(scenes)} scene(s) not fetched: {', '.join(failed)}.\n"
              f"  Without internet, download each archive elsewhere (URLs: `{os.path.basename(sys.argv[0])} --list`), "
              f"put the files in one folder and run again with --downloads FOLDER.", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
