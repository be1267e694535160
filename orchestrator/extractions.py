"""Where FMUs are unpacked: once per FMU content, into a cache that outlives the process.

fmpy loads an FMU from an unpacked folder, and the folder must outlive the FMU's instances
(pythonfmu FMUs import their Python packages from it into the host's interpreter once, and
a later instance imports further modules from it). Unpacking into a new temporary folder
in every process costs the unpacking (~10 ms per FMU) and, more, the removal at the end:
40-60 ms per FMU on this machine's disk, where removing files the kernel has already
written out trims their blocks (ext4 mounted with `discard`), 0.2 s of the paper run's
2.4 s. So, as for the compiled kernels (components/common/jit.py):

* an FMU file's folder is named by the SHA-256 of its bytes, in `$HHT_FMU_CACHE_DIR`, else
  `$XDG_CACHE_HOME/hht-cosim/fmus`, else `~/.cache/hht-cosim/fmus`;
* it is unpacked once, into a temporary sibling that is then renamed into place (no process
  sees a half-unpacked folder; of two unpacking at once, the first rename wins), and reused
  by every later process; a use touches it, and when a new one is made all but the KEPT
  most recently used are removed (the cache can be removed at any time between runs);
* when the cache cannot be written, a process unpacks into temporary folders of its own,
  removed at its end (`remove_extractions`, run at exit, by multiprocessing workers and by
  `hht` itself).
"""
from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
from multiprocessing import util as multiprocessing_util
from pathlib import Path

from fmpy import extract

CACHE_VARIABLE = "HHT_FMU_CACHE_DIR"
KEPT = 32                     # unpacked FMUs kept (~1.6 MB each for the shoulder's)

_extractions: dict[tuple, str] = {}      # (path, size, mtime) -> the folder this process uses
_temporary: list[str] = []               # folders of this process's own, removed at its end


def cache_root() -> Path:
    """Where unpacked FMUs are kept (see the module docstring)."""
    explicit = os.environ.get(CACHE_VARIABLE)
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hht-cosim" / "fmus"


def content_digest(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def unpack(path: str, folder: str) -> None:
    """fmpy's extract into `folder`, which is removed again if that fails."""
    try:
        extract(path, unzipdir=folder)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise


def cached_folder(path: str) -> str | None:
    """The cache's folder of the FMU at `path` (unpacked first if new), or None if the cache
    cannot be written."""
    root = cache_root()
    folder = root / content_digest(path)
    if folder.is_dir():
        try:
            os.utime(folder)
        except OSError:
            pass
        return str(folder)
    try:
        root.mkdir(parents=True, exist_ok=True)
        partial = tempfile.mkdtemp(prefix=f".{folder.name}-", dir=root)
    except OSError:
        return None
    unpack(path, partial)
    try:
        os.rename(partial, folder)
    except OSError:                      # another process renamed its copy first
        shutil.rmtree(partial, ignore_errors=True)
        if not folder.is_dir():
            return None
    prune(root, keep=folder)
    return str(folder)


def prune(root: Path, keep: Path) -> None:
    """Remove all but the KEPT most recently used folders of the cache (never `keep`, nor
    a partial one of another process)."""
    try:
        folders = [entry for entry in root.iterdir()
                   if entry.is_dir() and not entry.name.startswith(".")]
        folders.sort(key=lambda entry: entry.stat().st_mtime, reverse=True)
    except OSError:
        return
    for entry in folders[KEPT:]:
        if entry != keep:
            shutil.rmtree(entry, ignore_errors=True)


def in_cache(folder) -> bool:
    """Is `folder` one of the cache's (not a temporary one)?"""
    return Path(folder).parent == cache_root()


def extraction_folder(path: str) -> str:
    """The folder the FMU at `path` is unpacked in for this process (unpacked first if
    need be)."""
    status = os.stat(path)
    key = (os.path.abspath(path), status.st_size, status.st_mtime_ns)
    folder = _extractions.get(key)
    if folder is None or not os.path.isdir(folder):
        folder = cached_folder(path)
        if folder is None:
            folder = tempfile.mkdtemp(prefix="hht_fmu_")
            unpack(path, folder)
            _temporary.append(folder)
        _extractions[key] = folder
    return folder


def remove_extractions():
    """Remove this process's temporary folders (at its end); the cache's stay."""
    _extractions.clear()
    while _temporary:
        shutil.rmtree(_temporary.pop(), ignore_errors=True)


atexit.register(remove_extractions)
multiprocessing_util.Finalize(None, remove_extractions, exitpriority=10)
