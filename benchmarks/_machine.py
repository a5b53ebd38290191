"""One line describing the machine and its load, printed at the top of every benchmark.

The benchmark machines are small (2 cores) and shared: another process on a core
changes every absolute number, so each script prints the load average when it starts
(and scripts interleave what they compare, so that ratios stay meaningful).
"""

from __future__ import annotations

import os
import platform
import subprocess


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def git_revision() -> str:
    try:
        here = os.path.dirname(os.path.abspath(__file__))
        rev = subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain", "--",
                                ":(top,exclude)benchmarks"], capture_output=True, text=True).stdout
        return rev + ("+dirty" if dirty.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "n/a"


def describe() -> str:
    """nproc, CPU model, versions, git revision and the 1/5/15-min load average."""
    parts = [f"{os.cpu_count()} CPUs ({cpu_model()})", f"python {platform.python_version()}"]
    for mod in ("mujoco", "numba", "numpy"):
        try:
            parts.append(f"{mod} {__import__(mod).__version__}")
        except ImportError:
            pass
    parts.append(f"git {git_revision()}")
    parts.append(f"load avg {load_average()}")
    return "machine: " + ", ".join(parts)
