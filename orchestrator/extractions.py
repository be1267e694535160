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
* a cached folder is checked against its archive before every use (`matches_archive`:
  the same entries, regular files only, each of the archive's size and CRC-32; no symlink,
  no file the archive lacks); one that differs (edited, truncated, a file swapped for a
  link) is replaced by a fresh unpacking, with a warning. Partial folders that a killed
  process left (older than STALE_PARTIAL) are pruned;
* when the cache cannot be written (read-only, full), a process unpacks into temporary
  folders of its own, removed at its end (`remove_extractions`, run at exit, by
  multiprocessing workers and by `hht` itself).
"""
from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import stat
import tempfile
import time
import warnings
import zipfile
import zlib
from multiprocessing import util as multiprocessing_util
from pathlib import Path

from fmpy import extract

CACHE_VARIABLE = "HHT_FMU_CACHE_DIR"
KEPT = 32                     # unpacked FMUs kept (~1.6 MB each for the shoulder's)
STALE_PARTIAL = 3600.0        # s: a partial folder this old was left by a killed process
BYTECODE = "__pycache__"      # written beside the FMU's modules by the host's Python

_extractions: dict[tuple, str] = {}      # (path, size, mtime) -> the folder this process uses
_temporary: list[str] = []               # folders of this process's own, removed at its end


def cache_root() -> Path:
    """Where unpacked FMUs are kept (see the module docstring)."""
    explicit = os.environ.get(CACHE_VARIABLE)
    if explicit:
        return Path(os.path.abspath(explicit))
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(os.path.abspath(base)) / "hht-cosim" / "fmus"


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


def file_crc(path: str) -> int:
    with open(path, "rb") as stream:
        return zlib.crc32(stream.read())


def entries(folder: str, prefix: str = ""):
    """(relative path, DirEntry) of every file below `folder`; a symbolic link anywhere
    raises LinkFound."""
    with os.scandir(folder) as listing:
        for entry in listing:
            if entry.is_symlink():
                raise LinkFound(entry.path)
            relative = prefix + entry.name
            if entry.is_dir():
                yield from entries(entry.path, relative + "/")      # zip names
            else:
                yield relative, entry


class LinkFound(OSError):
    pass


def matches_archive(folder: Path, path: str) -> bool:
    """Is `folder` exactly the FMU archive at `path` unpacked: every file of the archive
    present as a regular file of its size and CRC-32, nothing else but folders (bytecode
    that the host's Python wrote into a __pycache__ is removed here), no symbolic link?"""
    try:
        with zipfile.ZipFile(path) as archive:
            expected = {entry.filename: entry for entry in archive.infolist()
                        if not entry.is_dir()}
        found = 0
        for relative, file in entries(str(folder)):
            entry = expected.get(relative)
            if entry is None and os.path.basename(os.path.dirname(relative)) == BYTECODE:
                os.unlink(file.path)
                continue
            status = file.stat(follow_symlinks=False)
            if (entry is None or not stat.S_ISREG(status.st_mode)
                    or status.st_size != entry.file_size
                    or file_crc(file.path) != entry.CRC):
                return False
            found += 1
        return found == len(expected)
    except (OSError, zipfile.BadZipFile):
        return False


def cached_folder(path: str) -> str | None:
    """The cache's folder of the FMU at `path` (unpacked first if new, unpacked again if it
    no longer matches the archive), or None if the cache cannot be written."""
    root = cache_root()
    folder = root / content_digest(path)
    if folder.is_dir() or folder.is_symlink():
        if not folder.is_symlink() and matches_archive(folder, path):
            try:
                os.utime(folder)
            except OSError:
                pass
            return str(folder)
        warnings.warn(f"the unpacked FMU {folder} differs from {path}: unpacking it again",
                      RuntimeWarning, stacklevel=2)
        discard(folder)
    try:
        root.mkdir(parents=True, exist_ok=True)
        partial = tempfile.mkdtemp(prefix=f".{folder.name}-", dir=root)
        unpack(path, partial)
    except OSError:                      # read-only or full: temporary folders instead
        return None
    try:
        os.rename(partial, folder)
    except OSError:                      # another process renamed its copy first
        shutil.rmtree(partial, ignore_errors=True)
        if not folder.is_dir():
            return None
    prune(root, keep=folder)
    return str(folder)


def discard(folder: Path) -> None:
    """Remove a cache entry, be it a folder or a link put in its place."""
    if folder.is_symlink() or not folder.is_dir():
        folder.unlink(missing_ok=True)
    else:
        shutil.rmtree(folder, ignore_errors=True)


def prune(root: Path, keep: Path) -> None:
    """Remove all but the KEPT most recently used folders of the cache (never `keep`, nor
    a partial one of another process still unpacking: partial folders go once
    STALE_PARTIAL old)."""
    try:
        entries = [(entry, entry.lstat().st_mtime) for entry in root.iterdir()]
    except OSError:
        return
    now = time.time()
    complete = sorted(((entry, mtime) for entry, mtime in entries
                       if not entry.name.startswith(".")), key=lambda pair: -pair[1])
    stale = [entry for entry, mtime in entries
             if entry.name.startswith(".") and now - mtime > STALE_PARTIAL]
    for entry in [entry for entry, _ in complete[KEPT:]] + stale:
        if entry != keep:
            discard(entry)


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
            _temporary.append(folder)
            unpack(path, folder)
        _extractions[key] = folder
    return folder


def remove_extractions():
    """Remove this process's temporary folders (at its end); the cache's stay."""
    _extractions.clear()
    while _temporary:
        shutil.rmtree(_temporary.pop(), ignore_errors=True)


atexit.register(remove_extractions)
multiprocessing_util.Finalize(None, remove_extractions, exitpriority=10)
