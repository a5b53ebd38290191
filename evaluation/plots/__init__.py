"""Figures of the benchmark (:mod:`.runs`) and of the wrench report (:mod:`.wrench`).

matplotlib draws without a display (the Agg backend).
"""

from multilift.evaluation.plots.runs import plot_experiments, plot_runs, write_video

__all__ = ["plot_experiments", "plot_runs", "write_video"]
