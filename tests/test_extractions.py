"""Where FMUs are unpacked (orchestrator/extractions.py): once per content, in a cache that
outlives the process, bounded, never half-unpacked; temporary folders when it cannot be
written."""
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from orchestrator import extractions
from orchestrator.instance import FmuInstance
from tests.corpus_fmus import build_corpus


def archive(path, text):
    with zipfile.ZipFile(path, "w") as zipped:
        zipped.writestr("modelDescription.xml", text)
        zipped.writestr("resources/data.txt", text * 3)
    return str(path)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv(extractions.CACHE_VARIABLE, str(folder))
    monkeypatch.setattr(extractions, "_extractions", {})
    monkeypatch.setattr(extractions, "_temporary", [])
    return folder


def test_one_folder_per_content_reused_across_paths_and_processes(tmp_path, cache):
    first = extractions.extraction_folder(archive(tmp_path / "a.fmu", "one"))
    assert os.path.dirname(first) == str(cache)
    assert open(os.path.join(first, "resources", "data.txt")).read() == "oneoneone"
    same = extractions.extraction_folder(archive(tmp_path / "copy.fmu", "one"))
    other = extractions.extraction_folder(archive(tmp_path / "b.fmu", "two"))
    assert same == first and other != first
    extractions._extractions.clear()                  # as a new process finds it
    assert extractions.extraction_folder(str(tmp_path / "a.fmu")) == first
    extractions.remove_extractions()                  # the end of a process: the cache stays
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        os.path.basename(f) for f in (first, other))


def test_a_rebuilt_fmu_at_the_same_path_gets_its_own_folder(tmp_path, cache):
    path = tmp_path / "m.fmu"
    before = extractions.extraction_folder(archive(path, "old"))
    time.sleep(0.01)
    after = extractions.extraction_folder(archive(path, "new build"))
    assert before != after
    assert open(os.path.join(after, "modelDescription.xml")).read() == "new build"


def test_the_least_recently_used_folders_go_beyond_kept(tmp_path, cache, monkeypatch):
    monkeypatch.setattr(extractions, "KEPT", 3)
    folders = []
    for k in range(3):
        folders.append(extractions.extraction_folder(archive(tmp_path / f"{k}.fmu", f"v{k}")))
        past = time.time() - 100 + 10 * k
        os.utime(folders[-1], (past, past))
    extractions._extractions.clear()
    assert extractions.extraction_folder(str(tmp_path / "0.fmu")) == folders[0]   # touched
    newest = extractions.extraction_folder(archive(tmp_path / "3.fmu", "v3"))
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        os.path.basename(f) for f in (folders[0], folders[2], newest))      # 1: least recent


def test_a_broken_archive_leaves_no_partial_folder(tmp_path, cache):
    broken = tmp_path / "broken.fmu"
    broken.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(zipfile.BadZipFile):
        extractions.extraction_folder(str(broken))
    assert list(cache.iterdir()) == []


def test_an_unwritable_cache_unpacks_into_temporary_folders_removed_at_the_end(
        tmp_path, cache, monkeypatch):
    cache.write_text("a file where the cache folder would be")
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(extractions.tempfile, "tempdir", str(scratch))
    folder = extractions.extraction_folder(archive(tmp_path / "a.fmu", "one"))
    assert os.path.dirname(folder) == str(scratch)
    assert extractions.extraction_folder(str(tmp_path / "a.fmu")) == folder
    extractions.remove_extractions()
    assert list(scratch.iterdir()) == []


def test_a_damaged_cache_folder_is_named_in_the_error(tmp_path, cache):
    """Files removed by hand from an unpacked FMU: the instantiation error says which cache
    folder to remove (it is then unpacked again)."""
    fmu = build_corpus(tmp_path / "corpus")["Stopper"]
    folder = extractions.extraction_folder(fmu)
    shutil.rmtree(os.path.join(folder, "binaries"))
    with pytest.raises(RuntimeError, match=f"remove {folder} to unpack it again"):
        FmuInstance(fmu, "damaged")
    shutil.rmtree(folder)
    extractions._extractions.clear()
    FmuInstance(fmu, "again").close()


UNPACK = """
import sys
from orchestrator import extractions
print(extractions.extraction_folder(sys.argv[1]))
"""


def test_processes_unpacking_at_once_share_one_complete_folder(tmp_path, cache):
    """Sweep workers starting together: each gets the same complete folder, none is left
    half-unpacked (the partial copies are renamed into place or removed)."""
    fmu = archive(tmp_path / "a.fmu", "x" * 200_000)
    environment = {**os.environ, extractions.CACHE_VARIABLE: str(cache)}
    workers = [subprocess.Popen([sys.executable, "-c", UNPACK, fmu], stdout=subprocess.PIPE,
                                text=True, env=environment) for _ in range(4)]
    folders = {worker.communicate(timeout=60)[0].strip() for worker in workers}
    assert all(worker.returncode == 0 for worker in workers)
    assert len(folders) == 1 and [p.name for p in cache.iterdir()] == [Path(*folders).name]
    assert open(os.path.join(*folders, "modelDescription.xml")).read() == "x" * 200_000
