"""Results pages: Markdown tables from committed ``results.json`` and ``table.json`` files.

A results folder under ``docs/results/data/`` holds a ``page.yaml`` (``title``,
``about``: a short text; for a bench file ``command``: what reproduces it) and either the
``results.json`` that ``multilift bench`` wrote (schema 1) or the ``table.json`` that a
``benchmarks/*.py`` script wrote with ``--save`` (schema 1: its tables as printed, the
command, the machine and the git revision). A ``page.yaml`` of a bench folder may name
``metrics``: then its table has one row per (controller, scenario) and one column per
metric named, instead of every metric as a row. ``results.json``'s limit experiments
(``acts/wrench-limit``, ``acts/dynamic-limit``: the paper's values are in their rows)
get one table each. No number on the page is typed by hand.
"""

from __future__ import annotations

import csv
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
    """``mean ± std`` over the seeds (population std, as ``multilift bench``'s summary).

    Booleans (``success``, ``crashed``) give the count of true over the seeds that
    recorded one, e.g. ``7/10``.
    """
    given = [v for v in values if v is not None]
    if given and all(isinstance(v, bool) for v in given):
        return f"{sum(given)}/{len(given)}"
    vals = [float(v) for v in given]
    if not vals:
        return "–"
    mean = sum(vals) / len(vals)
    if len(vals) == 1:
        return f"{mean:.4g}"
    std = math.sqrt(sum((v - mean) ** 2 for v in vals) / len(vals))
    return f"{mean:.4g} ± {std:.2g}"


def results_page(folder: Path) -> tuple[str, str]:
    """(title, Markdown) of one results folder: page.yaml and results.json or table.json.

    A bench folder: one column per (controller, scenario): the seeds and how they were
    flown (env id, fidelity, action level, control rate), then one row per metric that any
    run recorded, each cell the mean ± std over the seeds (with ``metrics`` in page.yaml:
    one row per (controller, scenario), those metrics as columns); then a table per limit
    experiment. A benchmark folder: its tables as the script printed them.

    Raises:
        ValueError: the file is not of schema 1, has no runs nor experiment rows (or no
            tables), or ``metrics`` names one that no run recorded.
    """
    meta = yaml.safe_load((folder / "page.yaml").read_text())
    if (folder / "table.json").is_file():
        return meta["title"], _table_page(meta, folder)
    doc = _results(folder)
    return meta["title"], _page(meta["title"], meta["about"], meta["command"], doc,
                                f"docs/results/data/{folder.name}/results.json",
                                meta.get("metrics"))


def policy_page(folder: Path) -> tuple[str, str]:
    """(title, Markdown) of a committed policy's run folder (``training/policies/RUN``).

    Its ``results.json`` is what ``multilift bench --policy`` flew beside the baselines;
    the page names the training config and run (``run.json``), gives the bench command
    that the file's rows and settings say it came from, and the learning curve of its
    ``eval.csv`` where the folder has one.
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
    return title, (_page(title, about, " \\\n    ".join(command), doc,
                         f"training/policies/{folder.name}/results.json")
                   + _learning_curve(folder, record))


def _learning_curve(folder: Path, record: dict[str, Any]) -> str:
    """The evaluations during training (``eval.csv``) as a table, or "" without one."""
    path = folder / "eval.csv"
    if not path.is_file():
        return ""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        return ""
    keys = list(rows[0])
    wall = record.get("wall_time_s")
    lines = ["", "## Learning curve", "",
             f"The evaluations during training (`training/policies/{folder.name}/eval.csv`, "
             "on the training's own evaluation seeds)"
             + (f"; the whole run took {wall / 60:.1f} min of wall time" if wall else "")
             + ".", "",
             "| " + " | ".join(f"`{k}`" for k in keys) + " |", "|" + "--:|" * len(keys)]
    lines += ["| " + " | ".join(_cell(float(r[k])) if r[k] else "–" for k in keys) + " |"
              for r in rows]
    return "\n".join(lines + [""])


def _numeric(key: str, runs: list[dict[str, Any]]) -> bool:
    """Whether some run recorded ``key`` and every value recorded is a number (or bool)."""
    values = [r["metrics"].get(key) for r in runs if r["metrics"].get(key) is not None]
    return bool(values) and all(isinstance(v, (int, float)) for v in values)


def _results(folder: Path) -> dict[str, Any]:
    doc = json.loads((folder / "results.json").read_text())
    if doc.get("schema") != 1:
        raise ValueError(f"{folder}/results.json: schema {doc.get('schema')!r}, expected 1")
    if not doc.get("runs") and not any((doc.get("experiments") or {}).values()):
        raise ValueError(f"{folder}/results.json: no runs and no experiment rows")
    return dict(doc)


def _page(title: str, about: str, command: str, doc: dict[str, Any], source: str,
          metrics: list[str] | None = None) -> str:
    """The page: the text, the command, the table of ``doc``'s runs and its experiments."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for run in doc["runs"]:
        groups.setdefault((run["system"], run["controller"], run["scenario"]), []).append(run)
    lines = [f"# {title}", "", about, "",
             "Reproduce it (the tables are generated from the committed results file, "
             f"`{source}`):", "",
             f"```bash\n{command}\n```", ""]
    if groups:
        lines += _rows_table(groups, metrics) if metrics else _columns_table(doc, groups)
        lines += ["", "Mean ± standard deviation over the seeds (of a flag: the count of "
                  "seeds where it holds); metric names carry their unit.", ""]
    versions = ", ".join(f"{k} {v}" for k, v in doc.get("versions", {}).items())
    lines += [f"Flown at git `{str(doc.get('git'))[:12]}` with {versions}.", ""]
    for name, rows in (doc.get("experiments") or {}).items():
        lines += _experiment_table(name, rows)
    return "\n".join(lines)


def _columns_table(doc: dict[str, Any],
                   groups: dict[tuple[str, str, str], list[dict[str, Any]]]) -> list[str]:
    """One column per (controller, scenario), one row per numeric metric."""
    metrics = [k for k in doc["runs"][0]["metrics"] if _numeric(k, doc["runs"])]
    heads = [f"{c}<br>{s}" for (_, c, s) in groups]
    lines = ["| metric | " + " | ".join(heads) + " |", "|---|" + "--:|" * len(heads)]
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
    return lines


def _rows_table(groups: dict[tuple[str, str, str], list[dict[str, Any]]],
                metrics: list[str]) -> list[str]:
    """One row per (controller, scenario), one column per metric of ``metrics``."""
    runs = [r for rs in groups.values() for r in rs]
    unknown = [k for k in metrics if not any(k in r["metrics"] for r in runs)]
    if unknown:
        raise ValueError(f"page.yaml metrics: {unknown} recorded by no run; known: "
                         f"{', '.join(runs[0]['metrics'])}")
    flown = [k for k in FLOWN_KEYS if any(k in r for r in runs)]
    lines = ["| controller | scenario | seeds | flown (" + ", ".join(flown) + ") | "
             + " | ".join(f"`{k}`" for k in metrics) + " |",
             "|---|---|---|---|" + "--:|" * len(metrics)]
    for (_, controller, scenario), rs in groups.items():
        cells = [controller, scenario, _seeds([r["seed"] for r in rs]),
                 "; ".join(dict.fromkeys(", ".join(str(r.get(k, "–")) for k in flown)
                                         for r in rs))]
        cells += [_mean_std(r["metrics"].get(k) for r in rs) for k in metrics]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _seeds(seeds: list[int]) -> str:
    """The seeds, a run of three or more consecutive ones as ``first–last``."""
    if len(seeds) >= 3 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def _cell(value: Any) -> str:
    """One cell: a whole number in full, another to 4 significant digits, lists by " / "."""
    if value is None:
        return "–"
    if isinstance(value, bool) or not isinstance(value, (int, float, list)):
        return str(value)
    if isinstance(value, list):
        return " / ".join(_cell(v) for v in value)
    if math.isfinite(value) and float(value).is_integer():
        return f"{int(value):,}"
    return f"{value:.4g}"


def _experiment_table(name: str, rows: list[dict[str, Any]]) -> list[str]:
    """The rows of one limit experiment (``paper_*`` columns: the paper's values)."""
    if not rows:
        return []
    keys = list(dict.fromkeys(k for row in rows for k in row))
    return [f"## Experiment `{name}`", "",
            "One row per flown configuration, as `multilift bench` recorded it; the "
            "`paper_*` columns are the paper's values (`evaluation/paper_tables.py`).", "",
            "| " + " | ".join(f"`{k}`" for k in keys) + " |", "|" + "---|" * len(keys),
            *("| " + " | ".join(_cell(row.get(k)) for k in keys) + " |" for row in rows), ""]


def _table_page(meta: dict[str, Any], folder: Path) -> str:
    """The page of a benchmark script's ``table.json``: its tables as printed."""
    doc = json.loads((folder / "table.json").read_text())
    if doc.get("schema") != 1:
        raise ValueError(f"{folder}/table.json: schema {doc.get('schema')!r}, expected 1")
    if not doc.get("tables"):
        raise ValueError(f"{folder}/table.json: no tables")
    lines = [f"# {meta['title']}", "", meta["about"], "",
             "Reproduce it (the tables are generated from the committed file, "
             f"`docs/results/data/{folder.name}/table.json`, that the script wrote with "
             "`--save`):", "", f"```bash\n{doc['command']}\n```", "",
             f"Measured at git `{doc['git']}` on {doc['machine'].removeprefix('machine: ')}.",
             ""]
    for table in doc["tables"]:
        lines += [f"## {table['title']}", "",
                  "| " + " | ".join(table["columns"]) + " |",
                  "|" + "---|" * len(table["columns"]),
                  *("| " + " | ".join(row) + " |" for row in table["rows"]), ""]
    return "\n".join(lines)
