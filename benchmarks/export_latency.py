"""Inference latency per action of every committed policy: onnxruntime, SB3, torch.

    python benchmarks/export_latency.py [--repeats 7] [--calls 2000] [--save DIR] [RUN ...]

Exports each run (default: every folder of ``training/policies/``) with
:func:`multilift.evaluation.export.export_onnx`, takes one observation of its env (reset
on seed 2000; one agent's row for a shared policy) and times one action at a time (batch
1, one thread each): onnxruntime on the ONNX file, stable-baselines3's
``model.predict(obs, deterministic=True)`` and the exported torch module's forward under
``torch.inference_mode``. The three are interleaved repeat by repeat; each repeat makes
``--calls`` calls and the table gives the median over the repeats of the time per call
(µs), and the largest difference between onnxruntime's and SB3's action.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _machine import describe  # noqa: E402
from _tables import Tables  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ROOT / "training" / "policies"


def _per_call_us(call: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        call()
    return (time.perf_counter() - start) / calls * 1e6


def measure(run_dir: Path, folder: Path, repeats: int, calls: int) -> dict[str, float | str]:
    """One table row: the run's sizes, median µs per action of each path, max difference."""
    import onnxruntime as ort
    import torch

    from multilift.evaluation.export import INPUT, DeterministicActor, export_onnx, sb3_model
    from multilift.evaluation.policies import load_policy_run

    done = export_onnx(run_dir, folder / f"{run_dir.name}.onnx")
    run = load_policy_run(run_dir)
    model = sb3_model(run)
    env = run.make_env()
    obs, _ = env.reset(seed=2000)
    env.close()
    row = np.atleast_2d(np.asarray(obs, dtype=np.float32))[:1]  # one agent's row
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    session = ort.InferenceSession(str(done.path), options, providers=["CPUExecutionProvider"])
    feed = {INPUT: row[:, :done.input_size]}
    actor = DeterministicActor(model).eval()
    tensor = torch.as_tensor(feed[INPUT])

    def forward() -> object:
        with torch.inference_mode():
            return actor(tensor)

    paths: dict[str, Callable[[], object]] = {
        "onnxruntime": lambda: session.run(None, feed),
        "SB3 predict": lambda: model.predict(row, deterministic=True),
        "torch forward": forward,
    }
    times: dict[str, list[float]] = {name: [] for name in paths}
    for call in paths.values():  # warm-up
        _per_call_us(call, 50)
    for _ in range(repeats):
        for name, call in paths.items():
            times[name].append(_per_call_us(call, calls))
    gap = float(np.abs(session.run(None, feed)[0] - model.predict(row, deterministic=True)[0])
                .max())
    return {"run": run_dir.name, "input": done.input_size, "output": done.output_size,
            **{name: float(np.median(t)) for name, t in times.items()}, "gap": gap}


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", help="run folders (default: every committed one)")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per path")
    parser.add_argument("--calls", type=int, default=2000, help="calls per repeat")
    parser.add_argument("--save", metavar="DIR",
                        help="also write the table as DIR/table.json (for the docs)")
    args = parser.parse_args(argv)
    tables = Tables(argv)
    import torch

    torch.set_num_threads(1)
    runs = [Path(r) for r in args.runs] or sorted(
        p for p in POLICIES.iterdir() if (p / "run.json").is_file())
    print(describe())
    tables.table(f"Inference latency per action (batch 1, 1 thread, median of {args.repeats} "
                 f"repeats of {args.calls} calls)",
                 ["policy", "obs", "action", "onnxruntime (µs)", "SB3 predict (µs)",
                  "torch forward (µs)", "SB3 / onnxruntime", "max \\|ORT − SB3\\|"])
    with tempfile.TemporaryDirectory() as tmp:
        for run_dir in runs:
            r = measure(run_dir, Path(tmp), args.repeats, args.calls)
            tables.row(r["run"], str(r["input"]), str(r["output"]), f"{r['onnxruntime']:.1f}",
                       f"{r['SB3 predict']:.1f}", f"{r['torch forward']:.1f}",
                       f"{float(r['SB3 predict']) / float(r['onnxruntime']):.1f}×",
                       f"{float(r['gap']):.1e}")
    tables.save(args.save)


if __name__ == "__main__":
    main(sys.argv[1:])
