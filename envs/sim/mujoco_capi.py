"""MuJoCo's C API called from numba: the library, its functions, and raw pointers.

The compiled step (:mod:`multilift.envs.sim.onboard`, :mod:`multilift.envs.core.period_mujoco`)
calls ``mj_step`` (or its halves ``mj_step1``/``mj_step2``) and
``mj_getState`` on the raw ``MjModel``/``MjData`` pointers of the
installed ``mujoco`` package, so that one env step is one Python call. This module is the
only place that knows how: it loads the package's shared library, declares the functions
by symbol name (so numba can cache the kernels), and turns integer addresses into
pointers. On import it also drops the package's numba cache when another MuJoCo, numba
or version of the package's sources wrote it (:func:`invalidate_stale_numba_cache`):
numba's cache keys neither on the library that the compiled kernels call into nor on the
modules whose functions they inline.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import cast

import llvmlite.binding as llvm
import mujoco
import numba as nb
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: Per platform: the library the ``mujoco`` wheel ships for its version, then a pattern.
_LIBRARY_NAMES = {
    "linux": ("libmujoco.so.{version}", "libmujoco.so*"),
    "darwin": ("libmujoco.{version}.dylib", "libmujoco*.dylib"),
    "win32": ("mujoco.dll", "mujoco*.dll"),
}
#: Name of the file that records which MuJoCo, numba and sources built a folder's cache.
CACHE_STAMP_NAME = "multilift-numba-abi.txt"
# As imported (not resolved): numba names the cache folders after the modules' paths.
_PACKAGE_DIR = Path(os.path.abspath(__file__)).parents[2]


def find_mujoco_library(package_dir: str | os.PathLike[str] | None = None,
                        version: str | None = None, platform: str | None = None) -> str:
    """The path of the MuJoCo shared library that the installed ``mujoco`` package ships.

    Args:
        package_dir: Folder of the ``mujoco`` package (default: the imported one's).
        version: MuJoCo version (default: ``mujoco.__version__``).
        platform: ``sys.platform`` value (default: this one's).

    Returns:
        The library's path: the one named for ``version`` if present, else the only file
        matching the platform's pattern.

    Raises:
        ImportError: No such file in ``package_dir``, or several and none named for
            ``version``.
    """
    folder = Path(package_dir if package_dir is not None else os.path.dirname(mujoco.__file__))
    version = mujoco.__version__ if version is None else version
    platform = sys.platform if platform is None else platform
    key = ("win32" if platform.startswith(("win", "cygwin", "msys")) else
           "darwin" if platform == "darwin" else "linux")
    exact, pattern = _LIBRARY_NAMES[key]
    exact = exact.format(version=version)
    if (folder / exact).is_file():
        return str(folder / exact)
    found = sorted(str(p) for p in folder.glob(pattern) if p.is_file())
    if len(found) == 1:
        return found[0]
    if not found:
        raise ImportError(f"MuJoCo's shared library not found: looked for {exact} (or "
                          f"{pattern}) in {folder}, the folder of the installed mujoco "
                          f"{version} package; reinstall mujoco (pip install mujoco)")
    raise ImportError(f"no {exact} in {folder}, and several files match {pattern}: "
                      f"{[os.path.basename(f) for f in found]}; reinstall mujoco")


def _source_dirs(package_dir: Path) -> list[Path]:
    """The package's folders of modules: ``package_dir`` and its sub-packages."""
    dirs, todo = [], [package_dir]
    while todo:
        folder = todo.pop()
        dirs.append(folder)
        try:
            todo.extend(sub for sub in folder.iterdir() if sub.name != "__pycache__"
                        and (sub / "__init__.py").is_file())
        except OSError:
            continue
    return dirs


def _cache_candidates(package_dir: str | os.PathLike[str] | None) -> list[tuple[Path, list[Path]]]:
    """Per module folder: the folder numba writes its cache to, then every folder it may.

    numba's choice, in its order: the folder under ``numba.config.CACHE_DIR``
    (``NUMBA_CACHE_DIR``) if set, else the module folder's ``__pycache__`` if writable,
    else the folder under the user-wide cache directory (an install in site-packages).
    """
    from numba.core import caching, config

    # numba.config sets its names at run time; its stub lacks CACHE_DIR.
    user_root = config.CACHE_DIR or ""  # type: ignore[attr-defined]
    try:
        from numba.misc.appdirs import AppDirs

        wide_root = AppDirs(appname="numba", appauthor=False).user_cache_dir
    except Exception:  # an older or newer numba: no user-wide folder then
        wide_root = ""
    locator = getattr(caching, "_CacheLocator", None)
    out = []
    for folder in _source_dirs(Path(package_dir) if package_dir else _PACKAGE_DIR):
        init = str(folder / "__init__.py")
        if locator is not None:
            sub = locator.get_suitable_cache_subpath(init)
        else:  # numba's scheme: the folder's name and the SHA-1 of its absolute path
            path = os.path.dirname(os.path.abspath(init))
            sub = f"{os.path.basename(path)}_{hashlib.sha1(path.encode()).hexdigest()}"
        in_tree = folder / "__pycache__"
        outside = [Path(root) / sub for root in (user_root, wide_root) if root]
        primary = (Path(user_root) / sub if user_root else
                   in_tree if os.access(folder, os.W_OK) else
                   Path(wide_root) / sub if wide_root else in_tree)
        out.append((primary, [in_tree, *outside]))
    return out


def numba_cache_dirs(package_dir: str | os.PathLike[str] | None = None) -> list[Path]:
    """The existing folders where numba may keep the cache of the package's functions.

    For each module folder: its ``__pycache__`` (numba's in-tree cache), and the folder
    numba uses under ``numba.config.CACHE_DIR`` (``NUMBA_CACHE_DIR``) or the user-wide
    cache directory when that one is not writable (an install in site-packages).
    """
    return [d for _, dirs in _cache_candidates(package_dir) for d in dirs if d.is_dir()]


def default_cache_stamp(package_dir: str | os.PathLike[str] | None = None) -> str:
    """The stamp a valid cache carries: MuJoCo's and numba's versions, and the sources.

    numba keys a cached function on its own file's timestamp only, so a kernel that
    inlined a function of another module kept serving the old code after that module
    changed. The SHA-1 of every module of the package that uses numba closes that hole:
    any edit of compiled code invalidates the whole cache (an installed package never
    changes, so there it costs nothing after the first compilation).
    """
    digest = hashlib.sha1()
    root = Path(package_dir) if package_dir else _PACKAGE_DIR
    for folder in sorted(_source_dirs(root)):
        for module in sorted(folder.glob("*.py")):
            try:
                source = module.read_bytes()
            except OSError:
                continue
            if b"numba" in source:  # only compiled code can be inlined into a kernel
                digest.update(module.relative_to(root).as_posix().encode() + source)
    return f"mujoco {mujoco.__version__}\nnumba {nb.__version__}\nsources {digest.hexdigest()}\n"


def invalidate_stale_numba_cache(package_dir: str | os.PathLike[str] | None = None,
                                 stamp: str | None = None) -> list[str]:
    """Delete the package's numba cache files that other versions or sources compiled.

    The compiled kernels bake in MuJoCo's enum values, struct layouts and symbols, which
    numba's cache does not key on. Each cache folder keeps a stamp file
    (:data:`CACHE_STAMP_NAME`) with the versions that wrote it; where it differs from
    ``stamp`` (or is missing), the folder's ``*.nbi``/``*.nbc`` files are deleted and the
    stamp rewritten. The folder numba is about to write to is made first, so that a fresh
    cache is stamped by the process that fills it (without that, the second process
    found the first one's files unstamped and compiled everything again). A folder that
    cannot be written is skipped (never an error).

    Args:
        package_dir: The package's root folder (default: this package's).
        stamp: What the stamp must say (default: :func:`default_cache_stamp`).

    Returns:
        The deleted files.
    """
    stamp = default_cache_stamp(package_dir) if stamp is None else stamp
    for primary, _ in _cache_candidates(package_dir):
        # The folder numba will write to exists before it does, so that it is stamped
        # now: an unstamped folder of cache files is another version's, and deleted.
        try:
            primary.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
    removed = []
    for folder in numba_cache_dirs(package_dir):
        marker = folder / CACHE_STAMP_NAME
        try:
            try:
                if marker.read_text() == stamp:
                    continue
            except FileNotFoundError:
                pass
            for path in folder.iterdir():
                if path.suffix in (".nbi", ".nbc"):
                    path.unlink(missing_ok=True)
                    removed.append(str(path))
            tmp = folder / f"{CACHE_STAMP_NAME}.{os.getpid()}.tmp"
            tmp.write_text(stamp)
            os.replace(tmp, marker)
        except OSError:  # read-only install, or a race with another process: skip
            continue
    return removed


# Before any cached kernel of the package is loaded (they load at their first call).
invalidate_stale_numba_cache()
# MuJoCo's C mj_step, resolved by symbol name so that numba can cache the kernels.
llvm.load_library_permanently(find_mujoco_library())
# Each cast to the call compiled code makes (numba's stub types them as signature
# builders): (MjModel*, MjData*) as integer addresses.
_STEP = types.void(types.voidptr, types.voidptr)
_MjStep = Callable[[int, int], None]
mj_step = cast(_MjStep, types.ExternalFunction("mj_step", _STEP))
# Its two halves: position and velocity stages (kinematics, sensors), then actuation,
# acceleration and integration; for quadrotors whose state is read from sensors.
mj_step1 = cast(_MjStep, types.ExternalFunction("mj_step1", _STEP))
mj_step2 = cast(_MjStep, types.ExternalFunction("mj_step2", _STEP))
mj_get_state = cast(
    "Callable[[int, int, ctypes.c_void_p, int], None]",
    types.ExternalFunction(
        "mj_getState", types.void(types.voidptr, types.voidptr, types.voidptr, types.intc)
    ),
)
_STATE_TIME = int(mujoco.mjtState.mjSTATE_TIME)


def _void_pointer_typing(typingctx, address):  # type: ignore[no-untyped-def]
    """The typing of :func:`as_void_pointer`: ``void*`` from an integer, and its code."""

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(address), codegen


#: Reinterpret an integer address as ``void*`` (for :func:`numba.carray`), in compiled
#: code. Cast: numba's stub would give the call the typing function's signature.
as_void_pointer = cast("Callable[[int], ctypes.c_void_p]", intrinsic(_void_pointer_typing))


@nb.njit(cache=True)
def read_clock(model_ptr: int, data_ptr: int) -> float:
    """``MjData.time`` (s), read through MuJoCo's ``mj_getState`` (no Python)."""
    out = np.empty(1)
    mj_get_state(model_ptr, data_ptr, as_void_pointer(out.ctypes.data), _STATE_TIME)
    return out[0]
