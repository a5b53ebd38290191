"""The benchmark's shipped suites (``multilift bench --suite NAME``).

A suite file (``configs/bench.yaml``, ``configs/bench_full.yaml``) holds ``seeds`` (the
default seed count), ``runs`` (entries of a ``system``, its ``controllers`` and the
``scenarios`` each flies) and ``experiments``: names of the limit experiments
(``acts/dynamic-limit``), or ``{name, values}`` mappings that run only those rows of one
(the cable angles in deg, the loads in kg), each row the same as in the full ladder.
"""

from __future__ import annotations

from typing import Any

from multilift.configs.files import packaged_config

#: Each shipped suite's config file (``configs/<file>.yaml``): ``quick``, the default, a
#: few minutes with every system and baseline and the papers' headline scenarios;
#: ``full``, every scenario of every baseline and the experiments' whole ladders.
SUITES = {"quick": "bench", "full": "bench_full"}
DEFAULT_SUITE = "quick"


def load_suite(name: str = DEFAULT_SUITE) -> dict[str, Any]:
    """A shipped suite (:data:`SUITES`), as its YAML file says.

    Raises:
        ValueError: ``name`` is not one of :data:`SUITES` (the message lists them).
    """
    if name not in SUITES:
        raise ValueError(f"--suite {name!r} is unknown; choices: {', '.join(SUITES)}")
    return packaged_config(SUITES[name])


def suite_size(suite: dict[str, Any], seeds: int | None = None) -> int:
    """How many runs the whole suite flies with ``seeds`` seeds (``None``: the suite's)."""
    n_seeds = int(suite.get("seeds", 1)) if seeds is None else seeds
    return n_seeds * sum(len(e["controllers"]) * len(e["scenarios"]) for e in suite["runs"])
