"""What a benchmark writes: its runs, the journal that lets it resume, atomic files.

:class:`EpisodeResult` is one run; :class:`RunJournal` keeps the finished runs of a bench
(``runs.jsonl`` and ``runs/``) so that ``multilift bench --resume`` flies only the others;
every file goes through a temporary file and a rename (``atomic_write``), so an
interrupted write never replaces a good file. Training checkpoints use the same helpers.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import pickle
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from multilift.evaluation.metrics import RunRecorder

#: What a row records of how its run was flown, read from the env flown
#: (:func:`~multilift.evaluation.episodes.flown_in`).
FLOWN_KEYS = ("env_id", "fidelity", "action_level", "control_rate_hz")


@dataclass
class EpisodeResult:
    """One run: its identity, metrics and time series, and how it was flown.

    Attributes:
        flown: :data:`FLOWN_KEYS`: the env id with its version, the fidelity, the action
            level and the control rate (Hz) of the env flown.
    """

    system: str
    controller: str
    scenario: str
    seed: int
    metrics: dict[str, Any]
    recorder: RunRecorder
    flown: dict[str, Any]

    def row(self) -> dict[str, Any]:
        """The results.json entry."""
        return {
            "system": self.system, "controller": self.controller,
            "scenario": self.scenario, "seed": self.seed,
            **{key: self.flown.get(key) for key in FLOWN_KEYS}, "metrics": self.metrics,
        }


def writable_folder(path: str | Path, flag: str) -> Path:
    """``path`` as a folder that exists (created) and can be written, or a clear error.

    Raises:
        ValueError: naming ``flag`` and the path when it is a file, cannot be created or
            cannot be written.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {str(path)!r} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as err:
        raise ValueError(f"{flag} {str(path)!r} cannot be created or written: "
                         f"{err.strerror or err}") from None
    return out


#: A run's identity in the journal (:func:`run_key`).
RunKey = tuple[str, str, str, int, str]


def run_key(system: str, controller: str, scenario: str | dict[str, Any],
            seed: int, fidelity: str | None = None) -> RunKey:
    """Identity of one run in the journal: (system, controller, scenario, seed, fidelity).

    A scenario given as a dict is keyed by its canonical JSON; ``fidelity`` is the one
    the bench asked for (``""`` for ``None``: the env's own).
    """
    scen = scenario if isinstance(scenario, str) else json.dumps(scenario, sort_keys=True)
    return (system, controller, scen, int(seed), fidelity or "")


class RunJournal:
    """The finished runs of a bench in ``out/runs.jsonl`` (one JSON line per run).

    A run's time series is pickled to ``out/runs/<hash>.pkl`` (temporary file, fsync,
    rename) before its line is appended and fsynced, so a line exists only for a run that
    finished and whose series is on disk. Loading skips lines that do not parse (a write
    cut off), lack a field or name a missing or unreadable series, and rewrites the
    journal without them, so that later lines start on a line of their own.

    Args:
        out: The bench's output folder.
        resume: Load the runs already journaled; otherwise start an empty journal.
    """

    def __init__(self, out: Path, resume: bool) -> None:
        self.path = out / "runs.jsonl"
        self.series = out / "runs"
        self.finished: dict[RunKey, EpisodeResult] = {}
        lines: list[str] = []
        if resume and self.path.is_file():
            for line in self.path.read_text(encoding="utf-8").splitlines():
                entry = self._load(line)
                if entry is not None:
                    self.finished[entry[0]] = entry[1]
                    lines.append(line)
        atomic_write(self.path, "".join(f"{line}\n" for line in lines))

    def _load(self, line: str) -> tuple[RunKey, EpisodeResult] | None:
        """A journal line's run, or ``None``: also for an older line without how it flew."""
        try:
            entry = json.loads(line)
            system, controller, scenario, seed, fidelity = entry["key"]
            row = entry["row"]
            with open(self.series / entry["series"], "rb") as fh:
                recorder = pickle.load(fh)
            result = EpisodeResult(row["system"], row["controller"], row["scenario"],
                                   int(row["seed"]), dict(row["metrics"]), recorder,
                                   {key: row[key] for key in FLOWN_KEYS})
        except Exception:  # noqa: BLE001  (any damage: the run is not taken as finished)
            return None
        if not isinstance(recorder, RunRecorder):
            return None
        return (str(system), str(controller), str(scenario), int(seed), str(fidelity)), result

    def add(self, key: RunKey, result: EpisodeResult) -> None:
        """Journal one finished run: its series first, then its line (both fsynced)."""
        self.series.mkdir(exist_ok=True)
        name = hashlib.sha1(json.dumps(key).encode()).hexdigest()[:20] + ".pkl"
        atomic_write_bytes(self.series / name, pickle.dumps(result.recorder))
        line = json.dumps({"key": list(key), "row": result.row(), "series": name},
                          default=json_default)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self.finished[key] = result


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file (fsynced) and a rename."""
    tmp = path.with_name(path.name + ".partial")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file (fsynced) and a rename."""
    atomic_write_bytes(path, text.encode("utf-8"))


def json_default(obj: Any) -> Any:
    """JSON for numpy scalars and arrays (``json.dumps(default=...)``)."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"cannot serialise {type(obj)}")


def write_csv(path: Path, results: list[EpisodeResult]) -> None:
    """One row per run (how it was flown, then every metric a column), written atomically."""
    keys = list(dict.fromkeys(k for r in results for k in r.metrics))
    tmp = path.with_name(path.name + ".partial")
    with open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["system", "controller", "scenario", "seed", *FLOWN_KEYS, *keys])
        for r in results:
            writer.writerow([r.system, r.controller, r.scenario, r.seed,
                             *[r.flown.get(k) for k in FLOWN_KEYS],
                             *[r.metrics.get(k) for k in keys]])
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
