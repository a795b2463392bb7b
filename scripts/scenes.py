#!/usr/bin/env python3
"""Scenes of scenes/manifest.json: generate the procedural ones, list all of them.

  python3 scripts/scenes.py generate --sbvh build/gcc/base/sbvh-NoOpenMP [--only NAME ...] [--force]
  python3 scripts/scenes.py list

Without --only it makes every generated scene but those marked "on_demand" (interior-12.8m, 12.8
million triangles, for the large preset), which only --only makes. A generated scene is up to
date when its .glb exists and the stamp written next to it (NAME.glb.stamp) records the same
generator entry as the manifest. Standard library only.
"""

import argparse
import os
import re
import sys
from pathlib import Path
from typing import Any

from sbvhlib import paths, runner
from sbvhlib import scenes as scenelib
from sbvhlib.files import read_json, write_json_atomic

ROOT = str(paths.ROOT)
DEFAULT_MANIFEST = str(paths.MANIFEST)


def load_manifest(path: str | Path) -> dict[str, Any]:
    try:
        return scenelib.load_manifest(path)
    except scenelib.ManifestError as e:
        sys.exit(f"scenes.py: {e}")


def absolute(relative: str) -> str:
    return os.path.normpath(os.path.join(ROOT, relative))


def stamp_of(scene: dict) -> dict:
    # Everything that decides the file's bytes or the count the manifest promises.
    return {"generator": scene["generator"], "path": scene["path"], "triangles": scene["triangles"]}


def stamp_path(scene: dict) -> str:
    return absolute(scene["path"]) + ".stamp"


def read_stamp(scene: dict) -> dict | None:
    return read_json(stamp_path(scene))


def generated_state(scene: dict) -> str:
    if not os.path.isfile(absolute(scene["path"])):
        return "missing"
    return "ok" if read_stamp(scene) == stamp_of(scene) else "stale"


def write_stamp(scene: dict) -> None:
    write_json_atomic(stamp_path(scene), stamp_of(scene))


def cmd_generate(args: argparse.Namespace) -> None:
    manifest = load_manifest(args.manifest)
    generated = [s for s in manifest["scenes"] if s["source"] == "generated"]
    if args.only:
        known = {s["name"] for s in generated}
        unknown = [n for n in args.only if n not in known]
        if unknown:
            sys.exit("scenes.py: not generated scenes in the manifest: %s (generated: %s)"
                     % (", ".join(unknown), ", ".join(sorted(known))))
        generated = [s for s in generated if s["name"] in args.only]
    else:
        skipped = [s["name"] for s in generated if s.get("on_demand")]
        if skipped:
            print("on demand only, not generated: %s (name them with --only)" % ", ".join(skipped), flush=True)
        generated = [s for s in generated if not s.get("on_demand")]
    sbvh = os.path.abspath(args.sbvh)
    if not (os.path.isfile(sbvh) and os.access(sbvh, os.X_OK)):
        sys.exit("scenes.py: %s is not an executable sbvh binary" % args.sbvh)

    failed = []
    for i, scene in enumerate(generated, 1):
        name, gen = scene["name"], scene["generator"]
        prefix = "[%d/%d] %s" % (i, len(generated), name)
        state = generated_state(scene)
        if state == "ok" and not args.force:
            print("%s: up to date" % prefix, flush=True)
            continue
        out = absolute(scene["path"])
        os.makedirs(os.path.dirname(out), exist_ok=True)
        # The old stamp goes first: if this run fails, nothing claims the file is current.
        if os.path.exists(stamp_path(scene)):
            os.remove(stamp_path(scene))
        cmd = [sbvh, "generate", gen["kind"], "--out", out,
               "--seed", str(gen["seed"]), "--triangles", str(gen["triangles"])]
        print("%s: %s, generating %s seed %d, %d triangles ..."
              % (prefix, state, gen["kind"], gen["seed"], gen["triangles"]), flush=True)
        run = runner.run(cmd)
        seconds = run.seconds
        if run.returncode != 0:
            print("%s: FAILED (exit %d): %s" % (prefix, run.returncode, run.output.strip()), flush=True)
            failed.append(name)
            continue
        match = re.search(r"wrote (\d+) triangles", run.stdout)
        written = int(match.group(1)) if match else None
        if written != scene["triangles"]:
            # The generator changed under the manifest: leave no stamp so that the next run
            # retries, and say which number to fix.
            print("%s: FAILED: wrote %s triangles but the manifest says %d; update scenes/manifest.json"
                  % (prefix, written, scene["triangles"]), flush=True)
            failed.append(name)
            continue
        write_stamp(scene)
        print("%s: wrote %d triangles in %.1f s" % (prefix, written, seconds), flush=True)
    if failed:
        sys.exit("scenes.py: %d scene(s) failed: %s" % (len(failed), ", ".join(failed)))


def availability(scene: dict) -> str:
    source = scene["source"]
    if source == "generated":
        return {"ok": "generated", "missing": "missing (scenes.py generate)",
                "stale": "stale (scenes.py generate)"}[generated_state(scene)]
    if source == "shared":
        return "available" if os.path.isfile(absolute(scene["path"])) else "missing"
    if source == "fetch":
        path = scene.get("path")
        if path and os.path.isfile(absolute(path)):
            return "available"
        return "not fetched (later issue)"
    return "unknown source"


def cmd_list(args: argparse.Namespace) -> None:
    manifest = load_manifest(args.manifest)
    rows = [("name", "source", "triangles", "availability")]
    for s in manifest["scenes"]:
        tris = s.get("triangles")
        rows.append((s["name"], s["source"], "{:,}".format(tris) if tris is not None else "-", availability(s)))
    widths = [max(len(r[c]) for r in rows) for c in range(4)]
    for r in rows:
        print("  ".join([r[0].ljust(widths[0]), r[1].ljust(widths[1]), r[2].rjust(widths[2]), r[3]]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--manifest", default=DEFAULT_MANIFEST, help="manifest path (default: scenes/manifest.json)")
    sub = parser.add_subparsers(dest="command", required=True)
    gen = sub.add_parser("generate", help="generate missing or changed generated scenes")
    gen.add_argument("--sbvh", required=True, help="path to an sbvh binary")
    gen.add_argument("--only", nargs="+", metavar="NAME", help="only these scenes")
    gen.add_argument("--force", action="store_true", help="regenerate even when up to date")
    gen.set_defaults(func=cmd_generate)
    lst = sub.add_parser("list", help="name, source, triangles and availability of every scene")
    lst.set_defaults(func=cmd_list)
    args = parser.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
