"""MuJoCo's C-API plumbing: finding the shared library, and keying numba's cache on it."""

import importlib.util
import os
import sys

import mujoco
import numba as nb
import pytest

from multilift.envs.sim import mujoco_capi
from multilift.envs.sim.mujoco_capi import (
    CACHE_STAMP_NAME,
    default_cache_stamp,
    find_mujoco_library,
    invalidate_stale_numba_cache,
    numba_cache_dirs,
)


# ---------------------------------------------------------------- the shared library
def test_the_installed_library_is_found_and_loaded():
    path = find_mujoco_library()
    assert os.path.isfile(path)
    assert os.path.dirname(path) == os.path.dirname(mujoco.__file__)
    if sys.platform.startswith("linux"):
        assert os.path.basename(path).startswith("libmujoco.so")


@pytest.mark.parametrize(("platform", "files", "expected"), [
    ("linux", ["libmujoco.so.9.9.9", "libmujoco.so.1.0.0", "_structs.so"], "libmujoco.so.9.9.9"),
    ("linux", ["libmujoco.so", "_functions.cpython-311-x86_64-linux-gnu.so"], "libmujoco.so"),
    ("darwin", ["libmujoco.9.9.9.dylib", "libmujoco.1.0.dylib"], "libmujoco.9.9.9.dylib"),
    ("darwin", ["libmujoco.dylib", "libmujoco.so.9.9.9"], "libmujoco.dylib"),
    ("win32", ["mujoco.dll", "mujoco_plugin.dll", "libmujoco.so.9.9.9"], "mujoco.dll"),
    ("win32", ["mujoco-9.dll"], "mujoco-9.dll"),
])
def test_library_of_each_platform(tmp_path, platform, files, expected):
    for name in files:
        (tmp_path / name).write_bytes(b"")
    found = find_mujoco_library(tmp_path, version="9.9.9", platform=platform)
    assert found == str(tmp_path / expected)


def test_library_of_the_imported_package_folder(tmp_path, monkeypatch):
    """By default it looks next to ``mujoco.__file__``, for ``mujoco.__version__``."""
    (tmp_path / "__init__.py").write_text("")
    (tmp_path / "libmujoco.so.7.0.0").write_bytes(b"")
    (tmp_path / "libmujoco.7.0.0.dylib").write_bytes(b"")
    (tmp_path / "mujoco.dll").write_bytes(b"")
    monkeypatch.setattr(mujoco, "__file__", str(tmp_path / "__init__.py"))
    monkeypatch.setattr(mujoco, "__version__", "7.0.0")
    expected = {"linux": "libmujoco.so.7.0.0", "darwin": "libmujoco.7.0.0.dylib",
                "win32": "mujoco.dll"}
    for platform, name in expected.items():
        monkeypatch.setattr(sys, "platform", platform)
        assert find_mujoco_library() == str(tmp_path / name)


def test_missing_library_names_the_files_and_the_folder(tmp_path):
    (tmp_path / "_structs.so").write_bytes(b"")
    with pytest.raises(ImportError, match="libmujoco.so.9.9.9") as err:
        find_mujoco_library(tmp_path, version="9.9.9", platform="linux")
    assert str(tmp_path) in str(err.value) and "libmujoco.so*" in str(err.value)
    with pytest.raises(ImportError, match=r"libmujoco\.9\.9\.9\.dylib"):
        find_mujoco_library(tmp_path, version="9.9.9", platform="darwin")
    with pytest.raises(ImportError, match=r"mujoco\.dll"):
        find_mujoco_library(tmp_path, version="9.9.9", platform="win32")


def test_ambiguous_library_is_an_error(tmp_path):
    for name in ("libmujoco.so.1.0.0", "libmujoco.so.2.0.0"):
        (tmp_path / name).write_bytes(b"")
    with pytest.raises(ImportError, match="several"):
        find_mujoco_library(tmp_path, version="9.9.9", platform="linux")


# ---------------------------------------------------------------- numba's cache
def _fake_package(root):
    """A package with a sub-package, numba cache files, a .pyc and a non-package folder."""
    pkg = root / "pkg"
    for folder in (pkg, pkg / "sub"):
        (folder / "__pycache__").mkdir(parents=True)
        (folder / "__init__.py").write_text("")
    (pkg / "data" / "__pycache__").mkdir(parents=True)  # not a package: not ours
    return pkg


def _cache_files(folder):
    names = ("mod.f-3.py311.nbi", "mod.f-3.py311.1.nbc")
    for name in names:
        (folder / name).write_bytes(b"x")
    return [folder / name for name in names]


def test_stale_cache_is_deleted_and_a_matching_one_kept(tmp_path):
    pkg = _fake_package(tmp_path)
    ours = _cache_files(pkg / "__pycache__") + _cache_files(pkg / "sub" / "__pycache__")
    pyc = pkg / "sub" / "__pycache__" / "mod.cpython-311.pyc"
    pyc.write_bytes(b"x")
    other = _cache_files(pkg / "data" / "__pycache__")
    removed = invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n")  # no stamp yet: stale
    assert sorted(removed) == sorted(str(p) for p in ours)
    assert not any(p.exists() for p in ours) and pyc.exists()
    assert all(p.exists() for p in other)
    assert (pkg / "sub" / "__pycache__" / CACHE_STAMP_NAME).read_text() == "mujoco 1\n"
    ours = _cache_files(pkg / "sub" / "__pycache__")  # rebuilt by the same versions
    assert invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n") == []
    assert all(p.exists() for p in ours)
    removed = invalidate_stale_numba_cache(pkg, stamp="mujoco 2\n")  # another MuJoCo
    assert sorted(removed) == sorted(str(p) for p in ours)
    assert (pkg / "sub" / "__pycache__" / CACHE_STAMP_NAME).read_text() == "mujoco 2\n"
    assert not list(pkg.rglob("*.tmp"))


def test_an_edited_module_invalidates_the_cache(tmp_path):
    """A kernel that inlined another module's function must not outlive that module's
    edit (numba itself only checks the kernel's own file): the stamp hashes every module."""
    pkg = _fake_package(tmp_path)
    (pkg / "sub" / "mod.py").write_text("import numba\ndef f(): return 1\n")
    assert invalidate_stale_numba_cache(pkg) == []  # first stamp (nothing cached yet)
    ours = _cache_files(pkg / "__pycache__")
    assert invalidate_stale_numba_cache(pkg) == []  # same sources: kept
    (pkg / "data" / "notes.py").write_text("import numba\n")  # not a package: not ours
    (pkg / "plain.py").write_text("x = 1\n")  # no compiled code
    assert invalidate_stale_numba_cache(pkg) == []
    (pkg / "sub" / "mod.py").write_text("import numba\ndef f(): return 2\n")
    assert sorted(invalidate_stale_numba_cache(pkg)) == sorted(str(p) for p in ours)


@pytest.mark.parametrize("where", ["NUMBA_CACHE_DIR", "user-wide"])
def test_cache_outside_the_tree_is_found(tmp_path, monkeypatch, where):
    """With NUMBA_CACHE_DIR, or in a read-only install (numba then uses the user-wide
    cache folder), numba caches a module folder's functions in a folder named after its
    path: the real numba's choice is found and cleaned."""
    from numba.core import caching

    pkg = _fake_package(tmp_path)
    cache_root = tmp_path / "cache"
    if where == "NUMBA_CACHE_DIR":
        monkeypatch.setattr(nb.config, "CACHE_DIR", str(cache_root))
    else:
        if not sys.platform.startswith("linux"):
            pytest.skip("the user-wide folder follows XDG_CACHE_HOME on Linux only")
        monkeypatch.setattr(nb.config, "CACHE_DIR", "")
        monkeypatch.setenv("XDG_CACHE_HOME", str(cache_root))
        # As if the package's folders were not writable (root would write them anyway).
        in_tree = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator
        monkeypatch.setattr(in_tree, "from_function",
                            classmethod(lambda cls, py_func, py_file: None))
    mod = pkg / "sub" / "mod.py"
    mod.write_text("import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1\n")
    spec = importlib.util.spec_from_file_location(f"_fake_numba_mod_{where}", mod)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.f(1) == 2  # compiles and writes its cache where numba chooses
    written = [p for p in cache_root.rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert written, f"numba wrote no cache under {cache_root}"
    assert not list((pkg / "sub" / "__pycache__").glob("*.nb*"))
    assert {p.parent for p in written} <= set(numba_cache_dirs(pkg))
    removed = invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n")
    assert {str(p) for p in written} <= set(removed)
    assert not any(p.exists() for p in written)


def test_unwritable_cache_folder_is_skipped(tmp_path, monkeypatch):
    pkg = _fake_package(tmp_path)
    ours = _cache_files(pkg / "sub" / "__pycache__")

    def refuse(*args, **kwargs):
        raise PermissionError("read-only file system")

    monkeypatch.setattr(type(pkg), "unlink", refuse)
    monkeypatch.setattr(type(pkg), "write_text", refuse)
    assert invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n") == []
    assert all(p.exists() for p in ours)
    assert not (pkg / "sub" / "__pycache__" / CACHE_STAMP_NAME).exists()


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="permissions are not enforced for root")
def test_read_only_folder_is_skipped(tmp_path):
    pkg = _fake_package(tmp_path)
    ours = _cache_files(pkg / "sub" / "__pycache__")
    (pkg / "sub" / "__pycache__").chmod(0o555)
    try:
        invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n")
        assert all(p.exists() for p in ours)
    finally:
        (pkg / "sub" / "__pycache__").chmod(0o755)


def test_import_stamped_this_package_cache():
    """Importing the module ran the check: the writable cache folders carry its stamp."""
    stamp = default_cache_stamp()
    assert stamp.startswith(f"mujoco {mujoco.__version__}\nnumba {nb.__version__}\nsources ")
    folder = os.path.join(os.path.dirname(mujoco_capi.__file__), "__pycache__")
    if not os.access(folder, os.W_OK):
        pytest.skip("installed read-only")
    with open(os.path.join(folder, CACHE_STAMP_NAME)) as f:
        assert f.read() == stamp
    assert invalidate_stale_numba_cache() == []


def test_a_fresh_cache_is_stamped_by_the_process_that_fills_it(tmp_path, monkeypatch):
    """The first process after an install makes and stamps the folder numba will write
    to, so the second process keeps what the first one compiled."""
    pkg = _fake_package(tmp_path)
    cache_root = tmp_path / "fresh-cache"
    monkeypatch.setattr(nb.config, "CACHE_DIR", str(cache_root))
    assert invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n") == []  # nothing there yet
    mod = pkg / "sub" / "mod.py"
    mod.write_text("import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 2\n")
    spec = importlib.util.spec_from_file_location("_fake_numba_mod_fresh", mod)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.f(1) == 3
    written = [p for p in cache_root.rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert written
    assert invalidate_stale_numba_cache(pkg, stamp="mujoco 1\n") == []  # the next process
    assert all(p.exists() for p in written)
