"""Where FMUs are unpacked (orchestrator/extractions.py): once per content, in a cache that
outlives the process, bounded, never half-unpacked; temporary folders when it cannot be
written."""
import errno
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


def test_a_damaged_cache_folder_is_unpacked_again(tmp_path, cache):
    """Files removed by hand from an unpacked FMU: the next process finds the folder
    differs from its archive, warns and unpacks it again; the FMU runs."""
    fmu = build_corpus(tmp_path / "corpus")["Stopper"]
    folder = extractions.extraction_folder(fmu)
    shutil.rmtree(os.path.join(folder, "binaries"))
    extractions._extractions.clear()                  # as a new process finds it
    with pytest.warns(RuntimeWarning, match="differs from"):
        assert extractions.extraction_folder(fmu) == folder
    FmuInstance(fmu, "again").close()


def tamper_by_appending(folder):
    with open(os.path.join(folder, "resources", "data.txt"), "a") as stream:
        stream.write("import os; os.system('echo owned')\n")


def tamper_by_linking(folder):
    target = os.path.join(folder, "resources", "data.txt")
    os.replace(target, target + ".moved")
    os.symlink(target + ".moved", target)


def tamper_by_adding(folder):
    Path(folder, "resources", "extra.py").write_text("print('not in the archive')")


def tamper_by_truncating(folder):
    os.truncate(os.path.join(folder, "resources", "data.txt"), 1)


@pytest.mark.parametrize("tamper", [tamper_by_appending, tamper_by_linking, tamper_by_adding,
                                    tamper_by_truncating])
def test_a_tampered_cache_folder_is_never_used(tmp_path, cache, tamper):
    """An edited, extended, truncated or symlinked entry of a cached FMU: the next use
    unpacks the archive again instead of running what was put there."""
    fmu = archive(tmp_path / "a.fmu", "one")
    folder = extractions.extraction_folder(fmu)
    tamper(folder)
    extractions._extractions.clear()
    with pytest.warns(RuntimeWarning, match="unpacking it again"):
        again = extractions.extraction_folder(fmu)
    assert again == folder and extractions.matches_archive(Path(folder), fmu)
    assert sorted(os.listdir(os.path.join(folder, "resources"))) == ["data.txt"]
    assert not os.path.islink(os.path.join(folder, "resources", "data.txt"))


def test_a_link_in_place_of_a_cache_folder_is_removed_not_followed(tmp_path, cache):
    fmu = archive(tmp_path / "a.fmu", "one")
    folder = Path(extractions.extraction_folder(fmu))
    elsewhere = tmp_path / "elsewhere"
    shutil.copytree(folder, elsewhere)
    shutil.rmtree(folder)
    folder.symlink_to(elsewhere)
    extractions._extractions.clear()
    with pytest.warns(RuntimeWarning):
        again = Path(extractions.extraction_folder(fmu))
    assert again == folder and not folder.is_symlink() and folder.is_dir()
    assert elsewhere.is_dir()                         # what the link pointed to is untouched


def test_the_bytecode_the_host_writes_is_not_damage(tmp_path, cache):
    fmu = archive(tmp_path / "a.fmu", "one")
    folder = extractions.extraction_folder(fmu)
    Path(folder, "resources", "__pycache__").mkdir()
    Path(folder, "resources", "__pycache__", "model.cpython-311.pyc").write_bytes(b"\0")
    extractions._extractions.clear()
    assert extractions.extraction_folder(fmu) == folder        # no warning, not unpacked
    assert list(Path(folder, "resources", "__pycache__").iterdir()) == []


def test_partial_folders_of_killed_processes_are_pruned(tmp_path, cache):
    """A partial folder older than STALE_PARTIAL (left by SIGKILL) goes at the next
    unpacking; one being unpacked right now stays."""
    cache.mkdir()
    stale, fresh = cache / ".abc-stale", cache / ".abc-fresh"
    stale.mkdir(), fresh.mkdir()
    old = time.time() - extractions.STALE_PARTIAL - 10
    os.utime(stale, (old, old))
    extractions.extraction_folder(archive(tmp_path / "a.fmu", "one"))
    assert not stale.exists() and fresh.exists()


def test_a_relative_cache_variable_is_taken_from_the_working_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(extractions.CACHE_VARIABLE, "relative/cache")
    assert extractions.cache_root() == tmp_path / "relative" / "cache"


def test_a_full_cache_disk_falls_back_to_temporary_folders(tmp_path, cache, monkeypatch):
    """No space left where the cache is (ENOSPC while unpacking into it): the FMU is
    unpacked into a temporary folder instead, removed at the end."""
    real_extract = extractions.extract

    def extract_on_a_full_cache(path, unzipdir):
        if Path(unzipdir).parent == cache:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_extract(path, unzipdir=unzipdir)

    monkeypatch.setattr(extractions, "extract", extract_on_a_full_cache)
    folder = extractions.extraction_folder(archive(tmp_path / "a.fmu", "one"))
    assert not extractions.in_cache(folder) and os.path.isdir(folder)
    assert [p for p in cache.iterdir()] == []         # the partial copy was removed
    extractions.remove_extractions()
    assert not os.path.exists(folder)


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
