"""Files that appear whole or not at all, and reading JSON that may be absent.

The temporary a write uses is ".<name>.<pid>-<n>.tmp<ext>" beside the target, as in
base/util/atomic_file.h, so one scheme covers every file the project writes, and listings
that skip hidden files (results.load) never see a half-written one."""
from __future__ import annotations

import functools
import hashlib
import itertools
import json
import os
import re
import shutil
from pathlib import Path
from typing import Any

_counter = itertools.count()


def temporary_path_for(path: Path | str) -> Path:
    p = Path(path)
    return p.with_name(f".{p.name}.{os.getpid()}-{next(_counter)}.tmp{p.suffix}")


def write_bytes_atomic(path: Path | str, data: bytes) -> None:
    """Write `data` to a temporary beside `path`, fsync it, then rename it over `path`: a
    reader (or a resumed sweep) sees either the old file or the whole new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path_for(path)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def copy_file_atomic(src: Path | str, dst: Path | str) -> None:
    """Copy src to dst so that dst appears whole or not at all (same scheme as above)."""
    dst = Path(dst)
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path_for(dst)
    try:
        shutil.copyfile(src, tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, dst)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path | str, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path: Path | str, data: Any) -> None:
    """write_text_atomic of `data` as indented, key-sorted JSON. Serialising happens before
    anything is written, so data that cannot be serialised leaves the old file untouched."""
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=True) + "\n")


def read_json(path: Path | str, default: Any = None) -> Any:
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return default


def slug(text: str) -> str:
    """Lower-case letters, digits and single dashes: a name safe for folders."""
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "x"


def sha256_of(path: Path | str) -> str:
    """The hex SHA-256 of a file's bytes, read in blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@functools.lru_cache(maxsize=64)
def _sha256_as_stated(path: str, size: int, mtime_ns: int) -> str:
    return sha256_of(path)


def sha256_now(path: Path | str) -> str | None:
    """sha256_of, remembered while the file keeps its size and modification time (the sweep
    asks for a scene's once per cell); None where the file cannot be read."""
    try:
        st = os.stat(path)
        return _sha256_as_stated(os.path.abspath(path), st.st_size, st.st_mtime_ns)
    except OSError:
        return None
