"""Evaluation: metrics, scenarios x controllers x seeds benchmark runner, plots, CLI."""
