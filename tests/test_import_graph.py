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


#: The package's layers, lowest first. Each entry is a layer's parts (module prefixes); a
#: module belongs to the longest part naming it. A module may import the modules of its
#: own part and of the layers below: never a sibling part of its layer, never upward.
LAYERS: tuple[tuple[str, ...], ...] = (
    # Leaves, importing nothing of the package (the system specs name their entry points
    # as strings, so that registering the ids imports neither MuJoCo nor numpy).
    ("multilift.configs.files", "multilift.envs.gl_backend", "multilift.envs.core.system_spec"),
    ("multilift.configs",),
    ("multilift.envs.models",),
    ("multilift.envs.flight",),
    ("multilift.envs.analytic", "multilift.envs.sim"),
    ("multilift.envs.core",),
    ("multilift.envs.systems", "multilift.envs.multiagent", "multilift.envs.wrappers"),
    ("multilift.envs",),
    ("multilift.controllers",),
    # The MARL libraries' forms (the [marl] extra: TorchRL, BenchMARL) beside evaluation:
    # above the envs, and they use neither evaluation nor training.
    ("multilift.evaluation", "multilift.marl"),
    ("multilift.training",),
    ("multilift.cli",),
    ("multilift",),
)

#: Parts that see less than all the layers below them: a controller sees the nominal
#: model and the configs only (as on a real robot), never the simulator or the env core.
ONLY_FROM: dict[str, tuple[str, ...]] = {
    "multilift.controllers": ("multilift.configs", "multilift.envs.models"),
}



def _deepest_module(dotted: str, modules: set[str]) -> str | None:
    """The package module a dotted name lies in (``a.b.f`` -> ``a.b``), None outside."""
    while dotted and dotted not in modules:
        dotted = dotted.rpartition(".")[0]
    return dotted or None


def _is_import_module_call(node: ast.AST) -> bool:
    """``import_module("...")`` or ``__import__("...")`` with a literal name."""
    return (isinstance(node, ast.Call) and bool(node.args)
            and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
            and ((isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                 or (isinstance(node.func, ast.Name)
                     and node.func.id in ("import_module", "__import__"))))


def imported_modules(name: str, source: str, is_package: bool, modules: set[str]) -> set[str]:
    """The package modules that a module's source imports, anywhere in it.

    Every ``import``/``from ... import`` node (module-level, in functions, under
    ``TYPE_CHECKING``) and ``import_module("...")`` with a literal name counts, relative
    imports resolved. The module a name lies in is the target (``from a.b import c``: the
    module ``a.b.c`` if it is one, else ``a.b``); the parent packages that a name passes
    through run first but are not counted (each is checked as a module itself).
    """
    package = name if is_package else name.rpartition(".")[0]
    found: set[str | None] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(_deepest_module(alias.name, modules) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if sub in modules else _deepest_module(base, modules))
        elif _is_import_module_call(node):
            found.add(_deepest_module(node.args[0].value, modules))
    return {m for m in found if m is not None and m != name}


def package_graph() -> dict[str, set[str]]:
    """Every module of the package -> the package modules it imports."""
    names = set(MODULES)
    return {name: imported_modules(name, path.read_text(), path.name == "__init__.py", names)
            for name, path in MODULES.items()}


def part_of(name: str) -> tuple[int, str]:
    """The layer index and the part (the longest listed prefix) of a module."""
    return max(((i, part) for i, layer in enumerate(LAYERS) for part in layer
                if name == part or name.startswith(part + ".")), key=lambda ip: len(ip[1]))


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """``module -> target (why)`` for every import that breaks :data:`LAYERS`."""
    bad = []
    for name, targets in sorted(graph.items()):
        layer, part = part_of(name)
        for target in sorted(targets):
            t_layer, t_part = part_of(target)
            if t_part == part:
                continue
            if t_layer > layer:
                bad.append(f"{name} -> {target} (upward: {part} imports {t_part})")
            elif t_layer == layer:
                bad.append(f"{name} -> {target} (sideways: {part} imports {t_part})")
            elif part in ONLY_FROM and not any(t_part == p or t_part.startswith(p + ".")
                                               for p in ONLY_FROM[part]):
                bad.append(f"{name} -> {target} ({part} imports only {ONLY_FROM[part]})")
    return bad


def circles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The import circles: strongly connected sets of two or more modules (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            members = {stack.pop()}
            while v not in members:
                members.add(stack.pop())
            if len(members) > 1:
                found.append(frozenset(members))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found, key=sorted)


def test_every_module_has_a_layer():
    """A module outside every listed part (a new sub-package) must be placed in LAYERS."""
    assert [n for n in MODULES if n != "multilift" and part_of(n)[1] == "multilift"] == []
    assert part_of("multilift.envs.models.wrench.square") == (2, "multilift.envs.models")
    assert part_of("multilift.envs") == (7, "multilift.envs")


def test_no_module_imports_upward_or_sideways():
    graph = package_graph()
    assert set(graph) == set(MODULES)
    assert "multilift.evaluation.episodes" in graph["multilift.training.learning_curve"]  # lazy
    assert "multilift.envs.models.wrench.socp" in graph["multilift.envs.models.wrench.square"]
    assert layer_violations(graph) == []


def test_nothing_imports_in_a_circle():
    assert circles(package_graph()) == []


def test_the_checker_catches_back_arrows_and_circles():
    """Synthetic sources: a lazy relative back-arrow, a sideways one, a too-wide one, a circle."""
    graph, names = package_graph(), set(MODULES)
    injected = {
        "multilift.envs.wrappers.residual":
            "def f():\n    from ...controllers.registry import get_controller_spec\n",
        "multilift.envs.analytic.period": "import multilift.envs.sim.simulation as sim\n",
        "multilift.controllers.base": "from multilift.envs.core import vector_env\n",
        "multilift.envs.models.wrench.socp": "from . import square\n",
    }
    for name, source in injected.items():
        graph[name] = imported_modules(name, source, False, names)
    assert layer_violations(graph) == [
        "multilift.controllers.base -> multilift.envs.core.vector_env (multilift.controllers "
        "imports only ('multilift.configs', 'multilift.envs.models'))",
        "multilift.envs.analytic.period -> multilift.envs.sim.simulation (sideways: "
        "multilift.envs.analytic imports multilift.envs.sim)",
        "multilift.envs.wrappers.residual -> multilift.controllers.registry (upward: "
        "multilift.envs.wrappers imports multilift.controllers)",
    ]
    assert frozenset({"multilift.envs.models.wrench.socp",
                      "multilift.envs.models.wrench.square"}) in circles(graph)


def test_the_envs_never_load_torch_or_the_marl_libraries():
    """``import multilift.envs`` stays light: torch and the [marl] extra load only above it."""
    assert violations("multilift.envs", ("multilift.marl", "torch", "torchrl", "tensordict",
                                         "benchmarl", "supersuit")) == []


@pytest.mark.parametrize("prefix", ["multilift.controllers", "multilift.envs.models",
                                    "multilift.envs.flight", "multilift.envs.analytic"])
def test_the_model_layers_never_load_mujoco(prefix):
    """Not even through a package they import (the analytic backend never steps MuJoCo)."""
    assert violations(prefix, ("mujoco",)) == []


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
    loaded = _loaded_after("import multilift, gymnasium; gymnasium.spec('multilift/ACTS-v1')")
    assert "mujoco" not in loaded and "torch" not in loaded and "ray" not in loaded, loaded


def test_the_marl_package_loads_no_torch_until_its_modules_are_asked_for():
    loaded = _loaded_after("import multilift.marl")
    assert "torch" not in loaded and "mujoco" not in loaded, loaded


def test_the_cli_and_the_bench_load_ray_only_when_asked():
    loaded = _loaded_after("import multilift.cli, multilift.evaluation.runner, "
                           "multilift.evaluation.ray_bench; multilift.cli.build_parser()")
    assert "ray" not in loaded, loaded
