"""The package's layering, read statically from every module's imports (ast).

Every ``import``/``from ... import`` anywhere in a module counts (function-level and
``TYPE_CHECKING`` ones too), as do ``importlib.import_module("...")`` calls with a literal
name. A module also imports its parent packages' ``__init__``, and what its imports import:
the rules hold for that closure within the package, and the offending chain is reported.
"""

import ast
import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

import multilift

ROOT = Path(multilift.__file__).parent


def _modules() -> dict[str, Path]:
    """Every module of the package (its folders with an ``__init__.py``), by dotted name."""
    out, todo = {}, [(ROOT, "multilift")]
    while todo:
        folder, name = todo.pop()
        for path in folder.iterdir():
            if path.is_dir() and (path / "__init__.py").is_file():
                todo.append((path, f"{name}.{path.name}"))
            elif path.suffix == ".py":
                out[name if path.name == "__init__.py" else f"{name}.{path.stem}"] = path
    return out


MODULES = _modules()


def _package_of(name: str) -> str:
    return name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]


@cache
def direct_imports(name: str) -> frozenset[str]:
    """Dotted names a module imports (``from a import b`` gives ``a`` and ``a.b``)."""
    tree = ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = _package_of(name).split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names if alias.name != "*")
        elif (isinstance(node, ast.Call) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and ((isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                   or (isinstance(node.func, ast.Name)
                       and node.func.id in ("import_module", "__import__")))):
            found.add(node.args[0].value)
    return frozenset(found)


def _internal(target: str) -> list[str]:
    """The package modules that importing ``target`` runs: it and its parent packages."""
    parts = target.split(".")
    return [m for m in (".".join(parts[:k]) for k in range(1, len(parts) + 1)) if m in MODULES]


@cache
def closure(name: str) -> dict[str, tuple[str, ...]]:
    """Everything ``name`` imports, directly or through package modules: target -> chain."""
    chains: dict[str, tuple[str, ...]] = {}
    todo = [(m, (name,)) for m in _internal(name)[:-1]]  # its parent packages run first
    todo += [(t, (name,)) for t in direct_imports(name)]
    seen = {name}
    while todo:
        target, chain = todo.pop(0)
        chains.setdefault(target, chain + (target,))
        for mod in _internal(target):
            if mod not in seen:
                seen.add(mod)
                chains.setdefault(mod, chain + (mod,))
                todo += [(t, chain + (mod,)) for t in direct_imports(mod)]
    return chains


def violations(prefix: str, forbidden: tuple[str, ...], transitive: bool = True) -> list[str]:
    """Chains from modules under ``prefix`` to imports under any of ``forbidden``."""
    bad = []
    for name in sorted(MODULES):
        if name != prefix and not name.startswith(prefix + "."):
            continue
        targets = closure(name) if transitive else {t: (name, t) for t in direct_imports(name)}
        for target, chain in sorted(targets.items()):
            if any(target == f or target.startswith(f + ".") for f in forbidden):
                bad.append(" -> ".join(chain))
    return bad


def test_every_package_module_is_parsed():
    for name in ("multilift.controllers.base", "multilift.envs.models.rotations",
                 "multilift.configs.schema", "multilift.evaluation.runner",
                 "multilift.envs.sim.mujoco_capi", "multilift.envs.core.step_kernel"):
        assert name in MODULES
    # Only the package's own modules (a checkout's .venv, build or tests are not walked).
    assert not any({".venv", "build", "tests"} & set(p.relative_to(ROOT).parts)
                   for p in MODULES.values())
    assert "mujoco" in direct_imports("multilift.envs.sim.mujoco_capi")
    # The checker sees through relative, lazy and parent-package imports.
    assert "multilift.envs.sim.mujoco_capi" in closure("multilift.envs.core.step_kernel")
    assert "mujoco" in closure("multilift.envs.core.vector_env")
    assert "multilift.envs.registration" in closure("multilift.envs.models.rotations")


@pytest.mark.parametrize(("prefix", "forbidden", "transitive"), [
    ("multilift.controllers", ("mujoco", "multilift.envs.sim", "multilift.envs.core",
                               "multilift.envs.systems"), True),
    ("multilift.envs.models", ("mujoco",), True),
    # The analytic backend sits beside the MuJoCo layer, under the env core, and never
    # steps (nor imports) MuJoCo: the flight control and state row it shares are in flight/.
    ("multilift.envs.analytic", ("mujoco", "multilift.envs.sim", "multilift.envs.core",
                                 "multilift.envs.systems", "multilift.evaluation",
                                 "multilift.training"), True),
    ("multilift.envs.flight", ("mujoco", "multilift.envs.sim", "multilift.envs.core",
                               "multilift.envs.analytic"), True),
    # The config layer is a leaf: its modules import only each other (files.py nothing);
    # direct imports (the parent package's __init__ registers the envs).
    ("multilift.configs", ("multilift.envs", "multilift.controllers", "multilift.evaluation",
                           "multilift.training", "multilift.cli"), False),
    ("multilift.configs.files", ("multilift",), False),
    ("multilift.evaluation", ("multilift.training",), True),
    # The MARL libraries' forms (the [marl] extra) sit above the envs, beside training:
    # the envs never load them, nor torch and the MARL libraries.
    ("multilift.envs", ("multilift.marl", "torch", "torchrl", "tensordict", "benchmarl",
                        "supersuit"), True),
    ("multilift.marl", ("multilift.training", "multilift.evaluation", "multilift.cli"), True),
])
def test_layering(prefix, forbidden, transitive):
    assert violations(prefix, forbidden, transitive) == []


def test_schema_is_a_leaf_even_through_its_parents():
    """``configs/schema.py`` itself imports nothing of the package; only its parent
    packages' ``__init__`` run (and they pull in no env)."""
    chains = closure("multilift.configs.schema")
    assert not [c for t, c in chains.items() if t.startswith("multilift.envs.sim")
                or t.startswith("mujoco")]


def test_the_checker_catches_a_violation(monkeypatch):
    """A forbidden import, even lazy and relative, would be reported (the test can fail)."""
    source = "def f():\n    from ..envs.sim import simulation\n    return simulation\n"
    name = "multilift.controllers.base"
    read_text = Path.read_text
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: source
                        if self == MODULES[name] else read_text(self, *a, **k))
    direct_imports.cache_clear()
    closure.cache_clear()
    try:
        bad = violations("multilift.controllers", ("mujoco", "multilift.envs.sim"))
    finally:
        direct_imports.cache_clear()
        closure.cache_clear()
    assert any(c.startswith(name + " -> multilift.envs.sim") for c in bad)
    assert any(c.endswith("-> mujoco") for c in bad)


#: The only modules that may import Ray (the optional extra ``[distributed]``).
RAY_MODULES = ("multilift.evaluation.ray_session", "multilift.evaluation.rllib_policy",
               "multilift.training.rllib", "multilift.training.rllib_env",
               "multilift.training.sweep")


def test_ray_is_imported_only_by_the_distributed_modules():
    bad = sorted(f"{name} -> {target}" for name in MODULES if name not in RAY_MODULES
                 for target in direct_imports(name) if target == "ray"
                 or target.startswith("ray."))
    assert bad == []
    assert "ray" in direct_imports("multilift.evaluation.ray_session")


def _loaded_after(code: str) -> str:
    """The heavy modules loaded in a fresh process after running ``code``."""
    code += ("; import sys; print(sorted(m for m in ('mujoco', 'torch', 'numba', "
             "'stable_baselines3', 'ray') if m in sys.modules))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT.parent)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True, cwd=ROOT.parent)
    return out.stdout.strip().splitlines()[-1]


def test_the_analytic_backend_runs_without_loading_mujoco():
    loaded = _loaded_after("import multilift.envs.analytic.simulation")
    assert "mujoco" not in loaded and "numba" in loaded, loaded


def test_import_multilift_loads_neither_mujoco_nor_torch_nor_ray():
    loaded = _loaded_after("import multilift, gymnasium; gymnasium.spec('multilift/ACTS-v0')")
    assert "mujoco" not in loaded and "torch" not in loaded and "ray" not in loaded, loaded


def test_the_marl_package_loads_no_torch_until_its_modules_are_asked_for():
    loaded = _loaded_after("import multilift.marl")
    assert "torch" not in loaded and "mujoco" not in loaded, loaded


def test_the_cli_and_the_bench_load_ray_only_when_asked():
    loaded = _loaded_after("import multilift.cli, multilift.evaluation.runner, "
                           "multilift.evaluation.ray_bench; multilift.cli.build_parser()")
    assert "ray" not in loaded, loaded
