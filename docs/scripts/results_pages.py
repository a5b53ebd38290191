"""Results pages: Markdown tables from a committed ``results.json`` of ``multilift bench``.

A results folder under ``docs/results/data/`` holds the ``results.json`` that
``multilift bench`` wrote (schema 1) and a ``page.yaml``: ``title``, ``about`` (a short
text) and ``command`` (what reproduces the file). No number on the page is typed by hand.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

#: What a row of ``results.json`` says of how its run was flown (env id with its
#: version, fidelity, action level, control rate in Hz), as ``multilift bench`` writes it.
FLOWN_KEYS = ("env_id", "fidelity", "action_level", "control_rate_hz")


def _mean_std(values: Iterable[Any]) -> str:
    """``mean ± std`` over the seeds (population std, as ``multilift bench``'s summary)."""
    vals = [float(v) for v in values if v is not None]
    if not vals:
        return "–"
    mean = sum(vals) / len(vals)
    if len(vals) == 1:
        return f"{mean:.4g}"
    std = math.sqrt(sum((v - mean) ** 2 for v in vals) / len(vals))
    return f"{mean:.4g} ± {std:.2g}"


def results_page(folder: Path) -> tuple[str, str]:
    """(title, Markdown) of one results folder: page.yaml and results.json.

    One column per (controller, scenario): the seeds and how they were flown (env id,
    fidelity, action level, control rate), then one row per metric that any run
    recorded, each cell the mean ± std over the seeds.

    Raises:
        ValueError: ``results.json`` is not of schema 1, or has no runs.
    """
    meta = yaml.safe_load((folder / "page.yaml").read_text())
    doc = json.loads((folder / "results.json").read_text())
    if doc.get("schema") != 1:
        raise ValueError(f"{folder}/results.json: schema {doc.get('schema')!r}, expected 1")
    if not doc.get("runs"):
        raise ValueError(f"{folder}/results.json: no runs")
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for run in doc["runs"]:
        groups.setdefault((run["system"], run["controller"], run["scenario"]), []).append(run)
    metrics = [k for k in doc["runs"][0]["metrics"]
               if any(r["metrics"].get(k) is not None for r in doc["runs"])]
    heads = [f"{c}<br>{s}" for (_, c, s) in groups]
    lines = [f"# {meta['title']}", "", meta["about"], "",
             "Reproduce it (the table is generated from the committed results file, "
             f"`docs/results/data/{folder.name}/results.json`):", "",
             f"```bash\n{meta['command']}\n```", "",
             "| metric | " + " | ".join(heads) + " |",
             "|---|" + "--:|" * len(heads)]
    lines.append("| seeds | " + " | ".join(
        ", ".join(str(r["seed"]) for r in runs) for runs in groups.values()) + " |")
    for key in FLOWN_KEYS:  # how each run was flown (results files since rows record it)
        if any(key in r for r in doc["runs"]):
            lines.append(f"| {key} | " + " | ".join(
                ", ".join(dict.fromkeys(str(r.get(key, "–")) for r in runs))
                for runs in groups.values()) + " |")
    for key in metrics:
        lines.append(f"| `{key}` | " + " | ".join(
            _mean_std(r["metrics"].get(key) for r in runs) for runs in groups.values()) + " |")
    versions = ", ".join(f"{k} {v}" for k, v in doc.get("versions", {}).items())
    lines += ["", "Mean ± standard deviation over the seeds; metric names carry their unit.",
              f"Flown at git `{str(doc.get('git'))[:12]}` with {versions}.", ""]
    return meta["title"], "\n".join(lines)
