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
    doc = _results(folder)
    return meta["title"], _page(meta["title"], meta["about"], meta["command"], doc,
                                f"docs/results/data/{folder.name}/results.json")


def policy_page(folder: Path) -> tuple[str, str]:
    """(title, Markdown) of a committed policy's run folder (``training/policies/RUN``).

    Its ``results.json`` is what ``multilift bench --policy`` flew beside the baselines;
    the page names the training config and run (``run.json``) and gives the bench command
    that the file's rows and settings say it came from.
    """
    record = json.loads((folder / "run.json").read_text())
    doc = _results(folder)
    runs = doc["runs"]
    baselines = list(dict.fromkeys(r["controller"] for r in runs
                                   if not r["controller"].startswith("policy:")))
    scenarios = list(dict.fromkeys(r["scenario"] for r in runs))
    config = doc.get("config", {})
    command = [f"multilift bench --policy training/policies/{folder.name}"]
    if baselines:
        command.append("--controllers " + " ".join(baselines))
    if scenarios != [record["env_kwargs"].get("scenario")]:
        command.append("--scenarios " + " ".join(scenarios))
    if config.get("fidelity"):
        command.append(f"--fidelity {config['fidelity']}")
    command.append("--seeds " + " ".join(str(s) for s in config.get("seeds", [])))
    train = f"multilift train {record['config_file']}" if record.get("config_file") else ""
    about = (f"Committed policy `{folder.name}`: {record['algorithm']} on "
             f"`{record['env_id']}` ({record['trained_timesteps']:,} steps"
             + (f", `{train}`" if train else "") + "), flown on held-out seeds beside "
             "its baselines.")
    title = f"Policy: {folder.name}"
    return title, _page(title, about, " \\\n    ".join(command), doc,
                        f"training/policies/{folder.name}/results.json")


def _numeric(key: str, runs: list[dict[str, Any]]) -> bool:
    """Whether some run recorded ``key`` and every value recorded is a number (or bool)."""
    values = [r["metrics"].get(key) for r in runs if r["metrics"].get(key) is not None]
    return bool(values) and all(isinstance(v, (int, float)) for v in values)


def _results(folder: Path) -> dict[str, Any]:
    doc = json.loads((folder / "results.json").read_text())
    if doc.get("schema") != 1:
        raise ValueError(f"{folder}/results.json: schema {doc.get('schema')!r}, expected 1")
    if not doc.get("runs"):
        raise ValueError(f"{folder}/results.json: no runs")
    return dict(doc)


def _page(title: str, about: str, command: str, doc: dict[str, Any], source: str) -> str:
    """The page: the text, the command, and the table of ``doc``'s runs."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for run in doc["runs"]:
        groups.setdefault((run["system"], run["controller"], run["scenario"]), []).append(run)
    metrics = [k for k in doc["runs"][0]["metrics"] if _numeric(k, doc["runs"])]
    heads = [f"{c}<br>{s}" for (_, c, s) in groups]
    lines = [f"# {title}", "", about, "",
             "Reproduce it (the table is generated from the committed results file, "
             f"`{source}`):", "",
             f"```bash\n{command}\n```", "",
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
    return "\n".join(lines)
