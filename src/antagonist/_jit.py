"""How physics functions are compiled.

Every equation of the model is written once, as a plain Python function of scalars, and
compiled with :func:`kernel` (``numba.njit``). Kernels call each other and are called from
compiled loops: the fast fixed-step engine, the batch runner, and the vectorised
evaluators behind the public numpy API. Structured parameters arrive as NamedTuples of
floats (see :mod:`antagonist.model.constants`), which numba passes by value at no cost.
:func:`elementwise` turns a kernel of scalar floats into a function of scalars or
broadcast arrays for the Python API.

IEEE semantics are kept (no ``fastmath``): results are reproducible bit for bit.

The compiled-code cache
-----------------------
Compiled machine code is kept on disk, so a second process loads it instead of spending
20-30 s compiling again. numba's own cache (``cache=True``) is not used, for two reasons:

* It stamps each function's entries with a hash of the one file that defines it. Our
  kernels call (and inline) kernels from other files, so after an edit to
  ``model/muscle.py`` the cached loop of ``engine/fixed_step.py`` would go on serving
  machine code built from the old muscle equations.
* Where neither ``__pycache__`` next to the sources nor numba's user cache folder is
  writable, numba refuses to compile a ``cache=True`` function at all ("cannot cache
  function ...: no locator available").

Instead, every dispatcher made here gets a cache whose locator (:class:`_PackageLocator`,
a numba ``_CacheLocator``) files the code under ``<root>/<digest[:16]>/<module>/`` and
stamps every entry with the whole digest, where the digest (:func:`package_digest`) is a
SHA-256 of the package version, the Python, numba and numpy versions and the text of every
``.py`` file of the package (sorted by relative path; computed once per process, ~1 ms).
Any edit anywhere in the package therefore moves to a fresh folder and recompiles
everything once; it can never load code built from other sources, and undoing the edit
finds the earlier folder again. The root is ``$NUMBA_CACHE_DIR`` if set (else
``numba.config.CACHE_DIR``, e.g. from ``.numba_config.yaml``), otherwise the platform user
cache folder, ``antagonist/numba`` in ``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux (found
the way numba finds its own). Each per-hash folder carries a ``CACHEDIR.TAG``; when a new
one is created, tagged folders beyond the :data:`KEEP_FOLDERS` most recently used are
deleted (a process marks its folder used when it starts), so edits do not fill the disk.
If the folder cannot be written, kernels are compiled in memory only and one
:class:`CompileCacheWarning` is printed; nothing is ever written next to the sources, so a
read-only install works.

Why a locator per dispatcher rather than setting ``numba.config.CACHE_DIR``: that setting
is global (it would move, and prune, the caches of the user's own numba functions too);
numba's compiler re-reads it from the environment whenever a ``NUMBA_*`` variable changes,
so a later import could find it reset; and numba's locator for it still stamps entries by
defining file only, so staleness would hang on the folder name alone. A dispatcher's cache
is the object numba's ``enable_caching()`` stores in its ``_cache`` attribute; we store
ours there instead, built on numba's ``FunctionCache`` with only the locator list
replaced (``CacheImpl._locator_classes``). ``NUMBA_CACHE_LOCATOR_CLASSES``, if a user sets
it, overrides every locator list, ours included. Functions defined outside this package
are compiled in memory: their sources are not part of the digest.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.resources
import importlib.util
import os
import re
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

import numba
import numpy as np
from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator
from numba.core.dispatcher import Dispatcher

from antagonist._version import __version__

__all__ = [
    "KEEP_FOLDERS",
    "CompileCacheWarning",
    "array_kernel",
    "cache_root",
    "compile_cache_folder",
    "elementwise",
    "inline_kernel",
    "kernel",
    "larger",
    "leaf_kernel",
    "loop_kernel",
    "package_digest",
    "parallel_kernel",
    "smaller",
    "source_digest",
    "usable_folder",
]

#: Per-hash cache folders kept under one root (the one in use included).
KEEP_FOLDERS = 8
_PACKAGE = __name__.rpartition(".")[0]
_FOLDER_NAME = re.compile(r"[0-9a-f]{16}")
_TAG_NAME = "CACHEDIR.TAG"
# https://bford.info/cachedir/ : backup tools skip folders carrying this tag.
_TAG_TEXT = "Signature: 8a477f597d28d172789f06886806bc55\n# antagonist: compiled numba kernels.\n"


class CompileCacheWarning(RuntimeWarning):
    """No writable cache folder: compiled code is kept in memory for this process only."""


# ----------------------------------------------------------------------------- start-up


def _import_arraymath_without_scipy_linalg():
    """Import ``numba.np.arraymath`` without its probe's import of ``scipy.linalg``.

    The first compilation or cache load of a process refreshes numba's CPU target
    (``BaseContext.refresh``, which calls ``CPUContext.load_additional_registries``), and
    that imports ``numba.np.arraymath``, whose module body probes for BLAS with
    ``_HAVE_BLAS = _check_blas()``: ``numba.np.linalg.ensure_blas()``, i.e. ``import
    scipy.linalg.cython_blas``, which runs the whole of ``scipy.linalg``'s ``__init__``
    (a quarter of a second, about a sixth of ``antagonist run``; no kernel here uses
    BLAS). ``_HAVE_BLAS`` only picks ``np.dot`` over a plain loop for the inner products
    of ``np.correlate`` and ``np.convolve``, and every kernel that does use BLAS or LAPACK
    still calls the real ``ensure_blas``/``ensure_lapack`` when it is compiled. So the
    module is imported here with ``ensure_blas`` replaced for that one call by a check that
    scipy is installed, which gives ``_HAVE_BLAS`` the same value without importing it.
    Nothing is done if the module is loaded already or numba's layout differs.
    """
    if "numba.np.arraymath" in sys.modules:
        return
    try:
        from numba.np import linalg
    except ImportError:
        return
    real = getattr(linalg, "ensure_blas", None)
    if real is None:
        return

    def scipy_installed():
        if importlib.util.find_spec("scipy") is None:
            raise ImportError("scipy is required for linear algebra")

    linalg.ensure_blas = scipy_installed
    try:
        from numba.np import arraymath
    except ImportError:
        return
    finally:
        linalg.ensure_blas = real
    if getattr(arraymath, "ensure_blas", None) is scipy_installed:
        arraymath.ensure_blas = real


_import_arraymath_without_scipy_linalg()


# ----------------------------------------------------------------------------- the digest


def _source_files(node, prefix=""):
    """(relative path, node) of every ``.py`` file below ``node`` (a Path or Traversable)."""
    for child in node.iterdir():
        if child.is_dir():
            if child.name != "__pycache__":
                yield from _source_files(child, f"{prefix}{child.name}/")
        elif child.name.endswith(".py"):
            yield f"{prefix}{child.name}", child


def source_digest(root, version=__version__):
    """SHA-256 (hex) of ``version``, the toolchain and every ``.py`` file below ``root``."""
    h = hashlib.sha256()
    for part in (version, sys.implementation.cache_tag, numba.__version__, np.__version__):
        h.update(f"{part}\0".encode())
    for rel, node in sorted(_source_files(root), key=lambda item: item[0]):
        data = node.read_bytes()
        h.update(f"{rel}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


@functools.cache
def package_digest():
    """The digest of this package's sources as imported in this process (see module doc)."""
    return source_digest(importlib.resources.files(_PACKAGE))


# ----------------------------------------------------------------------------- the folder


def cache_root():
    """Where per-hash folders go: ``$NUMBA_CACHE_DIR``, else the user cache folder."""
    configured = os.environ.get("NUMBA_CACHE_DIR") or numba.config.CACHE_DIR
    if configured:
        return Path(configured).expanduser().absolute()
    try:
        from numba.misc.appdirs import AppDirs
    except ImportError:  # numba moved its copy of appdirs: the XDG rule it implements
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path("~/.cache").expanduser()) / _PACKAGE
    else:
        base = Path(AppDirs(appname=_PACKAGE, appauthor=False).user_cache_dir)
    return (base / "numba").absolute()


def _prune(root, current):
    """Delete tagged per-hash folders beyond the KEEP_FOLDERS most recently used."""
    folders = []
    for child in root.iterdir():
        if child != current and _FOLDER_NAME.fullmatch(child.name) and (child / _TAG_NAME).is_file():
            try:
                folders.append((child.stat().st_mtime, child))
            except OSError:  # pruned by another process meanwhile
                continue
    folders.sort(reverse=True)
    for _, old in folders[KEEP_FOLDERS - 1 :]:
        shutil.rmtree(old, ignore_errors=True)


def usable_folder(root, digest):
    """The per-hash folder ``root/digest[:16]``, created and checked writable; or None.

    None comes with a :class:`CompileCacheWarning`. A newly created folder triggers pruning
    of old ones; a reused one has its time stamp renewed (it is in use).
    """
    folder = Path(root) / digest[:16]
    try:
        fresh = not folder.is_dir()
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        if fresh:
            (folder / _TAG_NAME).write_text(_TAG_TEXT)
        else:
            os.utime(folder)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        # warn_explicit at line 0: one line on stderr (no source line under it).
        warnings.warn_explicit(
            f"cannot write compiled code to {folder} ({reason}); compiling in memory, so this "
            "process compiles every kernel again (20-30 s). Set NUMBA_CACHE_DIR to a writable folder.",
            CompileCacheWarning,
            __file__,
            0,
            module=__name__,
        )
        return None
    if fresh:
        with contextlib.suppress(OSError):  # pruning is housekeeping, never a reason to fail
            _prune(folder.parent, folder)
    return folder


@functools.cache
def compile_cache_folder():
    """This process's per-hash cache folder, or None if compiled code stays in memory."""
    return usable_folder(cache_root(), package_digest())


# ----------------------------------------------------------------------------- numba hooks


class _PackageLocator(_CacheLocator):
    """Files a function under ``<per-hash folder>/<module>/``, stamped with the digest."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(compile_cache_folder() / py_func.__module__)

    def get_cache_path(self):
        return self._cache_path

    def ensure_cache_path(self):
        super().ensure_cache_path()
        # Recreated after another process pruned it: tag it again, or it is never pruned.
        tag = Path(self._cache_path).parent / _TAG_NAME
        if not tag.is_file():
            tag.write_text(_TAG_TEXT)

    def get_source_stamp(self):
        return package_digest()

    def get_disambiguator(self):
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        if compile_cache_folder() is None:
            return None
        return cls(py_func, py_file)


class _PackageCacheImpl(CompileResultCacheImpl):
    _locator_classes = (_PackageLocator,)


class _PackageFunctionCache(FunctionCache):
    _impl_class = _PackageCacheImpl


def _compile(fn, **options):
    """``numba.njit(**options)(fn)`` with the package cache (see module doc) if usable."""
    dispatcher = numba.njit(cache=False, **options)(fn)
    in_package = fn.__module__ == _PACKAGE or fn.__module__.startswith(_PACKAGE + ".")
    if isinstance(dispatcher, Dispatcher) and in_package and compile_cache_folder() is not None:
        dispatcher._cache = _PackageFunctionCache(fn)  # what enable_caching() sets
    return dispatcher


# ----------------------------------------------------------------------------- decorators


def kernel(fn):
    """Compile a scalar physics function (scalars and NamedTuples in, scalars out)."""
    return _compile(fn, nogil=True, error_model="numpy")


def inline_kernel(fn):
    """A scalar kernel on the right-hand side's path, compiled into each caller.

    A called kernel receives its NamedTuples flattened (about 30 arguments for the plant)
    and returns through a status check; for the few kernels the RK4 step evaluates four
    times per step, that call costs as much as their arithmetic. Inlining *every* kernel
    made the first compilation about three times longer for no gain off that path, so
    only the right-hand side's chain is inlined.
    """
    return _compile(fn, nogil=True, error_model="numpy", inline="always")


def leaf_kernel(fn):
    """A small scalar kernel that LLVM compiles into each caller (numba's ``forceinline``).

    For the few-line blocks of the controller's sample (saturation, PD, the loop solve):
    as calls, they and the ``min``/``max`` they used were about a quarter of Fig. 8's run
    time (``perf record``). LLVM's inlining keeps the operations and their order, so the
    results are the same bits.
    """
    return _compile(fn, nogil=True, error_model="numpy", forceinline=True)


@leaf_kernel
def larger(a, b):
    """Python's max(a, b) (b if b > a else a) for floats, compiled into the caller (the builtin is a call)."""
    return b if b > a else a


@leaf_kernel
def smaller(a, b):
    """Python's min(a, b) (b if b < a else a) for floats, compiled into the caller."""
    return b if b < a else a


def array_kernel(fn):
    """Compile a small kernel that takes arrays (load tables, schedules); inlined into callers.

    A call that is not inlined reference-counts each array argument, and those updates
    cost more than the arithmetic of these kernels (an RK4 step of this plant: 0.57 us
    with the array-taking kernels called, 0.17 us with them inlined). Inlining every
    scalar kernel as well gave no measurable gain and made the first compilation several
    times longer, so scalar kernels are plain :func:`kernel` calls.
    """
    return _compile(fn, nogil=True, error_model="numpy", inline="always")


def loop_kernel(fn):
    """Compile a driver (a stepping loop, an integrator step, a controller sample).

    Drivers are not inlined: they run a few times per step, and inlining them would
    multiply the compiled code (and the compile time) for no measurable gain.
    """
    return _compile(fn, nogil=True, error_model="numpy")


def parallel_kernel(fn):
    """Compile a loop over independent runs whose ``prange`` spreads them over the cores."""
    return _compile(fn, parallel=True, nogil=True)


def elementwise(compiled):
    """The kernel ``compiled`` (scalar floats in, float out) applied over broadcast arrays.

    Returns a float for scalar inputs and an ndarray otherwise.
    """
    vectorized = np.vectorize(compiled, otypes=[float])

    @functools.wraps(compiled.py_func)
    def apply(*args):
        out = vectorized(*(np.asarray(a, dtype=float) for a in args))
        return float(out) if out.ndim == 0 else out

    return apply
