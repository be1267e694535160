"""Where a run may write its MCAP log (checked when the scenario is loaded).

- `--out PATH` (or `--set logging.output=PATH`) on the command line: where the user asked,
  relative to the current folder.
- `logging.output` in a scenario file: relative to the scenario file's folder, ending in
  .mcap, and inside the scenario's log folders: the scenario's own folder (or below) or the
  `logs/` folder beside it (`<scenario folder>/../logs`, where scenarios/ logs to logs/).
- Without either: `<scenario folder>/../logs/<name>.mcap` if that logs/ folder exists,
  else `<scenario folder>/<name>.mcap`.

In every case an existing file is overwritten only if it is an MCAP log written by this
project (MCAP magic and `hht-cosim` as the header's library), never the scenario itself;
a directory, a path under a file or a folder without write permission is refused.
"""
from __future__ import annotations

import os
import stat
import struct
from pathlib import Path

from .errors import ScenarioError

MCAP_MAGIC = b"\x89MCAP0\r\n"
LIBRARY = "hht-cosim"


def is_our_log(path: Path) -> bool:
    """Does `path` start like an MCAP file written by our logger (magic, Header record
    with library 'hht-cosim...')?"""
    try:
        with open(path, "rb") as stream:
            head = stream.read(4096)
    except OSError:
        return False
    if not head.startswith(MCAP_MAGIC) or len(head) < 17 or head[8] != 0x01:
        return False
    try:
        offset = 17
        (profile_length,) = struct.unpack_from("<I", head, offset)
        offset += 4 + profile_length
        (library_length,) = struct.unpack_from("<I", head, offset)
        library = head[offset + 4:offset + 4 + library_length].decode("utf-8")
    except (struct.error, UnicodeDecodeError):
        return False
    return library.startswith(LIBRARY)


def _writable_folder(folder: Path) -> bool:
    mode = folder.stat().st_mode
    return os.access(folder, os.W_OK | os.X_OK) and bool(stat.S_IMODE(mode) & 0o222)


def check_output_path(path, scenario_path, replaceable=is_our_log,
                      kind="an MCAP log of hht-cosim") -> Path:
    """The absolute output path, or ScenarioError (one line) if writing it could destroy
    something or cannot work: the scenario file itself, a directory, an existing file that
    is not `kind` (`replaceable(path)` False), a path under a file, a folder without write
    permission."""
    target = Path(os.path.abspath(path))
    scenario = Path(os.path.abspath(scenario_path)) if scenario_path else None
    if scenario is not None and (target == scenario or (
            target.exists() and scenario.exists() and target.samefile(scenario))):
        raise ScenarioError(f"{target}: is the scenario file itself; the log goes elsewhere")
    if target.is_dir():
        raise ScenarioError(f"{target}: is a directory; give the log's file name")
    if target.exists() or target.is_symlink():
        if not target.is_file() or not replaceable(target):
            raise ScenarioError(f"{target}: exists and is not {kind}; not overwritten "
                                "(remove it or choose another path)")
    folder = target.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise ScenarioError(f"{target}: {folder} is a file, not a folder")
    if not _writable_folder(folder):
        raise ScenarioError(f"{target}: the folder {folder} is read-only")
    return target


def log_folders(scenario_path: Path) -> list[Path]:
    """The folders a scenario file's own logging.output may write into."""
    home = Path(os.path.abspath(scenario_path)).parent
    return [home, home.parent / "logs"]


def default_log_path(scenario_path, name: str) -> Path:
    home, logs = log_folders(scenario_path)
    return (logs if logs.is_dir() else home) / f"{name}.mcap"


def scenario_log_path(output: str, scenario_path) -> Path:
    """A scenario file's logging.output, resolved against its folder and kept inside its
    log folders (symbolic links followed); ValueError saying why not."""
    folders = log_folders(scenario_path)
    target = Path(os.path.normpath(folders[0] / Path(output).expanduser()))
    if target.suffix != ".mcap":
        raise ValueError(f"must end in .mcap, got {output!r}"[:120])
    if not any(target.resolve().is_relative_to(folder.resolve()) for folder in folders):
        raise ValueError(f"{output!r} is outside the scenario's log folders ({folders[0]}, "
                         f"{folders[1]}); use --out for a log elsewhere"[:300])
    return target
