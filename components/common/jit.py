"""The project's JIT route: numba `njit` with an on-disk cache that survives FMU extraction.

Every compiled kernel is declared with `@njit` from this module. numba's own cache is keyed
by the path of the source file; fmpy extracts each FMU into a new temporary folder, so with
it every run would recompile (~20 s). Here the cache is keyed by content instead:

* the folder of a kernel's cache entries is named by a SHA-256 over the numba and Python
  versions and the bytes of every .py file of the kernel's top-level package (the FMU's
  `hht_<ModelIdentifier>` folder, or `components/` in the repository). A kernel inlines
  the kernels it calls from other modules, so a change anywhere in the package invalidates
  the package's entries, never leaving a stale callee compiled in;
* the cache lives in `$HHT_NUMBA_CACHE_DIR`, else `$XDG_CACHE_HOME/hht-cosim/numba`, else
  `~/.cache/hht-cosim/numba`, one folder per package and content (2-7 MB); of each
  package's folders the KEPT most recently used stay, older ones are removed when a new one
  is made (the folder can also be removed at any time);
* the cache is trusted only as far as it is private: its root is made with mode 0700 and
  used only while it belongs to this user and no one else can write it; every index and
  data file is sealed (`SealedCacheFile`: a SHA-256 of its bytes written before them) and
  checked before numba unpickles it. A damaged or foreign entry is removed and its kernel
  compiled again, with a warning;
* when that folder cannot be created or written, or is not private, the kernels are
  compiled in memory (`cache=False`): every process then pays the compilation, but runs.

Start-up of a warm process (~0.15 s less than numba's own route): a cached kernel is
loaded without numba's registry refresh (`_load_without_refresh`) and scipy's BLAS and
LAPACK modules are loaded without the rest of scipy.linalg (`preload_blas_and_lapack`);
the machine code and the function pointers are the same, so are the results.

`HHT_NO_JIT=1` turns `njit` into the identity: the kernels run as plain Python (slow;
for debugging and coverage). `kernel.py_func` is the plain-Python kernel in both cases.

This uses numba's internals (numba.core.caching: the cache locators and
`Cache.load_overload`; numba.core.runtime.rtsys); pyproject pins numba's version range
accordingly.
"""
from __future__ import annotations

import functools
import hashlib
import os
import pickle
import shutil
import stat
import sys
import tempfile
import warnings
from pathlib import Path

DISABLE_VARIABLE = "HHT_NO_JIT"
CACHE_VARIABLE = "HHT_NUMBA_CACHE_DIR"
MARK = "_hht_content_cache"           # set on the functions this module's locator serves
KEPT = 8                              # cache folders kept per package (checkouts share it)
SEAL = b"hht-sealed-1\n"               # a sealed cache file: SEAL, SHA-256, then numba's bytes


def jit_disabled() -> bool:
    return os.environ.get(DISABLE_VARIABLE, "") not in ("", "0")


def cache_root() -> Path:
    """Where the compiled kernels are kept (see the module docstring)."""
    explicit = os.environ.get(CACHE_VARIABLE)
    if explicit:
        return Path(os.path.abspath(explicit))
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(os.path.abspath(base)) / "hht-cosim" / "numba"


def writable(folder: Path) -> bool:
    """Can `folder` be created (mode 0700) and written to?"""
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def private(folder: Path) -> bool:
    """Is `folder` a real folder of this user's that no one else can write to?"""
    status = os.lstat(folder)
    return (stat.S_ISDIR(status.st_mode) and status.st_uid == os.getuid()
            and not status.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def unseal(path: str) -> bytes | None:
    """The bytes numba wrote to a sealed cache file, None if it is missing; a file that is
    not sealed or whose digest differs is removed (with a warning) and taken as missing."""
    try:
        with open(path, "rb") as stream:
            content = stream.read()
    except FileNotFoundError:
        return None
    start = len(SEAL) + hashlib.sha256().digest_size
    payload = content[start:]
    if content[:len(SEAL)] != SEAL or hashlib.sha256(payload).digest() != content[len(SEAL):start]:
        warnings.warn(f"damaged numba cache entry {path} removed: compiling again",
                      RuntimeWarning, stacklevel=2)
        try:
            os.unlink(path)
        except OSError:
            pass
        return None
    return payload


def seal(payload: bytes) -> bytes:
    return SEAL + hashlib.sha256(payload).digest() + payload


def package_root(source: Path) -> Path:
    """The outermost folder above `source` that is still a package (has __init__.py)."""
    folder = source.parent
    while (folder.parent / "__init__.py").exists() and folder.parent != folder:
        folder = folder.parent
    return folder


@functools.lru_cache(maxsize=None)
def package_digest(root: Path) -> str:
    """SHA-256 over numba's and Python's versions and every .py file under `root`."""
    import numba
    digest = hashlib.sha256(f"numba {numba.__version__} python {sys.version}\n".encode())
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" not in path.parts:
            digest.update(str(path.relative_to(root)).encode() + b"\0")
            digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def use_folder(folder: Path) -> None:
    """Mark `folder` (a package's entries) as used now and remove all but the KEPT most
    recently used folders of the same package (once per process)."""
    folder.mkdir(parents=True, exist_ok=True)
    os.utime(folder)
    package = folder.name.rsplit("-", 1)[0]
    siblings = sorted((path for path in folder.parent.glob(f"{package}-*")
                       if path.is_dir() and path.name.rsplit("-", 1)[0] == package),
                      key=lambda path: path.stat().st_mtime, reverse=True)
    for old in siblings[KEPT:]:
        shutil.rmtree(old, ignore_errors=True)


@functools.lru_cache(maxsize=None)
def _content_locator_class():
    """numba cache locator keyed by `package_digest` (registered first, serves marked
    functions only)."""
    from numba.core import caching

    class ContentCacheLocator(caching._CacheLocator):
        def __init__(self, py_func, py_file):
            root = package_root(Path(py_file).resolve())
            self._digest = package_digest(root)
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(cache_root() / f"{root.name}-{self._digest[:24]}")

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return self._digest

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            if not getattr(py_func, MARK, False) or not os.path.exists(py_file):
                return None
            locator = cls(py_func, py_file)
            try:
                locator.ensure_cache_path()
                use_folder(Path(locator.get_cache_path()))
            except OSError:
                return None
            return locator

    implementation = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")
    implementation._locator_classes.insert(0, ContentCacheLocator)
    _load_without_refresh(caching.Cache)
    _seal_marked_files(caching)
    return ContentCacheLocator


@functools.lru_cache(maxsize=None)
def _sealed_file_class(caching):
    """numba's IndexDataCacheFile with every file sealed (`seal`) and checked before it
    is unpickled (`unseal`)."""

    class SealedCacheFile(caching.IndexDataCacheFile):
        def _load_index(self):
            payload = unseal(self._index_path)
            if payload is None:
                return {}
            try:
                version, body = _split_version(payload)
                if version != self._version:
                    return {}
                stamp, overloads = pickle.loads(body)
            except Exception:  # noqa: BLE001 - sealed by us, yet unreadable: recompile
                return {}
            return overloads if stamp == self._source_stamp else {}

        def _save_index(self, overloads):
            payload = pickle.dumps(self._version, protocol=-1) + self._dump(
                (self._source_stamp, overloads))
            with self._open_for_write(self._index_path) as stream:
                stream.write(seal(payload))

        def _load_data(self, name):
            payload = unseal(self._data_path(name))
            if payload is None:
                raise OSError(f"no cache entry {name}")       # numba: a miss
            return pickle.loads(payload)

        def _save_data(self, name, data):
            with self._open_for_write(self._data_path(name)) as stream:
                stream.write(seal(self._dump(data)))

    return SealedCacheFile


def _split_version(payload: bytes) -> tuple:
    """(numba's version, the rest) of an index file's bytes."""
    import io
    stream = io.BytesIO(payload)
    version = pickle.load(stream)
    return version, stream.read()


def _seal_marked_files(caching):
    """Give the caches of marked functions sealed files (`_sealed_file_class`)."""
    initialise = caching.Cache.__init__

    def __init__(self, py_func):
        initialise(self, py_func)
        if getattr(py_func, MARK, False):
            self._cache_file.__class__ = _sealed_file_class(caching)

    caching.Cache.__init__ = __init__


def _load_without_refresh(cache_class):
    """Load a marked function's cached machine code without numba's `refresh()` first.

    numba refreshes its target context before every cache load: on the first one it
    imports and installs every typing and lowering registry (~0.15 s, with scipy.linalg),
    which only compiling needs; running loaded code needs the NRT (its symbols and atomic
    functions), which is initialised here. A compilation (a cache miss) refreshes the
    context itself (numba's compiler pipeline), so nothing is skipped for it."""
    from numba.core.runtime import rtsys
    full_load = cache_class.load_overload

    def load_overload(self, sig, target_context):
        if not getattr(self._py_func, MARK, False):
            return full_load(self, sig, target_context)
        rtsys.initialize(target_context)
        try:
            return self._load_overload(sig, target_context)
        except Exception as error:  # noqa: BLE001 - an entry numba cannot rebuild: recompile
            warnings.warn(f"numba cache entry of {self._name} unusable ({error}): compiling "
                          "again", RuntimeWarning, stacklevel=2)
            return None

    cache_class.load_overload = load_overload


@functools.lru_cache(maxsize=None)
def preload_blas_and_lapack() -> None:
    """Load scipy's `cython_blas` and `cython_lapack` extension modules by themselves.

    Compiled matrix products and solves call BLAS and LAPACK through the function pointers
    these two modules export; numba imports them by name at the first call, and importing
    `scipy.linalg.cython_blas` first runs all of `scipy.linalg/__init__` (~0.1 s: scipy's
    array-API layer imports numpy.f2py and pydoc). Loaded here from their files under the
    same module names, the later import finds them in sys.modules: the same modules, the
    same pointers. Anything unexpected leaves it to numba's own import."""
    import importlib.machinery
    import importlib.util
    try:
        scipy = importlib.util.find_spec("scipy")
        folder = Path(scipy.origin).parent / "linalg"
        for name in ("cython_blas", "cython_lapack"):
            full_name = f"scipy.linalg.{name}"
            if full_name in sys.modules:
                continue
            path = next(folder / f"{name}{suffix}" for suffix in
                        importlib.machinery.EXTENSION_SUFFIXES
                        if (folder / f"{name}{suffix}").exists())
            spec = importlib.util.spec_from_file_location(full_name, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[full_name] = module
            try:
                spec.loader.exec_module(module)
            except BaseException:
                del sys.modules[full_name]
                raise
    except Exception:  # noqa: BLE001 - numba imports them itself then
        pass


@functools.lru_cache(maxsize=None)
def caching_possible() -> bool:
    """Can the cache root be written, and is it private (`private`)? A shared one is
    refused with a warning: its entries could run anyone's code."""
    root = cache_root()
    if not writable(root):
        return False
    if not private(root):
        warnings.warn(f"numba cache folder {root} is writable by others or not this user's: "
                      "compiling in memory", RuntimeWarning, stacklevel=2)
        return False
    return True


def njit(function=None, **options):
    """numba.njit with the content-keyed cache (fastmath stays off: results must match the
    numpy reference to rounding). Use as `@njit` or `@njit(inline="always")`."""
    def decorate(python_function):
        if jit_disabled():
            python_function.py_func = python_function
            return python_function
        import numba
        register_jitables()
        preload_blas_and_lapack()
        cache = caching_possible()
        if cache:
            _content_locator_class()
            setattr(python_function, MARK, True)
        return numba.njit(cache=cache, **options)(python_function)

    return decorate if function is None else decorate(function)


_UNREGISTERED = []                    # jitable functions defined before numba was imported


def jitable(function):
    """A kernel's building block: plain Python when called from Python (no compilation),
    compiled into the calling kernel when called from an `njit` one (numba's
    register_jitable, done when the first kernel is declared, so that a process that runs
    no kernel does not import numba); one definition serves both. Unchanged when
    HHT_NO_JIT=1."""
    if not jit_disabled():
        _UNREGISTERED.append(function)
        if "numba" in sys.modules:
            register_jitables()
    return function


def register_jitables() -> None:
    from numba.extending import register_jitable
    while _UNREGISTERED:
        register_jitable(_UNREGISTERED.pop())
