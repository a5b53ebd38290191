"""Text renderings of the wrench and H-infinity reports (``multilift wrench``, ``tune``)."""

from __future__ import annotations

from typing import Any

from multilift.evaluation.paper_tables import FLYCRANE_PAPER_BOUNDS


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_wrench_report(report: dict[str, Any]) -> str:
    """Human-readable text of :func:`wrench_report`: summary and a gamma-over-theta table."""
    lines = [
        f"Wrench analysis: {report['system']}, load {report['mass_kg']:.3f} kg, "
        f"quadrotors {report['quadrotor_mass_kg']:.3f} kg / {report['max_thrust_n']:.1f} N, "
        f"t_min {report['t_min_n']:.2f} N",
        f"  max gamma           {report['gamma_max']:8.3f} N  at theta "
        f"{report['theta_at_gamma_max_deg']:.2f} deg",
        f"  theta(gamma = 0)    {_fmt(report['theta_at_gamma_zero_deg'], '8.2f')} deg",
        f"  home (theta {report['home']['theta_deg']} deg): gamma {report['home']['gamma']:.3f} N",
        f"  limit load          {report['limit_load_kg']:8.3f} kg  (theta >= "
        f"{report['theta_min_deg']:.0f} deg); {report['limit_load_any_theta_kg']:.3f} kg "
        "any theta",
    ]
    paper = report.get("paper")
    if paper:
        lines.append(
            f"  paper               gamma_bar {paper['gamma_max_n']} N, theta(gamma=0) "
            f"{paper['theta_at_gamma_zero_deg']:.0f} deg, theta_crash "
            f"{paper['theta_crash_deg']:.0f} deg"
        )
    lines += ["", f"{'theta (deg)':>12} {'gamma (N)':>10} {'t (N)':>8} {'t_bar (N)':>10}"]
    for row in report["sweep"]:
        lines.append(
            f"{row['theta_deg']:12.1f} {row['gamma']:10.3f} {row['tension_n']:8.3f} "
            f"{row['max_tension_n']:10.3f}"
        )
    return "\n".join(lines)


def format_paper_table(rows: list[dict[str, float | None]]) -> str:
    """Text table of :func:`paper_table`, computed beside the paper's values."""
    lines = [
        f"{'mass (kg)':>9} {'gamma_max (N)':>14} {'paper':>5} {'theta(g=0) (deg)':>17} "
        f"{'paper':>5} {'theta_crash paper':>17}"
    ]
    for r in rows:
        lines.append(
            f"{r['mass_kg']:9.2f} {r['gamma_max_n']:14.3f} {r['paper_gamma_max_n']:5.2f} "
            f"{_fmt(r['theta_at_gamma_zero_deg'], '17.2f')} "
            f"{r['paper_theta_at_gamma_zero_deg']:5.0f} {r['paper_theta_crash_deg']:17.0f}"
        )
    return "\n".join(lines)


def format_tune_report(d: dict[str, Any]) -> str:
    """Render a :func:`tune_report` dict as a few lines of text.

    Every verdict printed is one of the dict's computed booleans (``k_q_matches_paper``,
    ``gamma_1_certified``, ``paper_gamma_reproduced``); nothing is inferred from the inputs.
    """
    lines = [
        "Fly-Crane H-infinity gain (Theorem 1, problem (20))",
        f"  bounds: delta^2 = {d['delta2']:g}, iota^2 = {d['iota2']:g}, "
        f"rho^2 = {d['rho2']:g}, k_R = {d['k_r']:g} 1/s",
        f"  k_q   = {d['k_q']:.4f} 1/s",
        f"  gamma = {d['gamma']:.4f}  (LMI (19) as printed; the proof's coupling gives "
        f"{d['gamma_proof']:.4f})",
        f"  solver {d['solver']}: {d['status']}, LMI margin {d['margin']:.2e}",
    ]
    if not d["inputs_are_paper_bounds"]:
        sb = FLYCRANE_PAPER_BOUNDS
        lines.append(
            f"  (the paper's numbers are for delta^2 = {sb['delta2']:g}, iota^2 = "
            f"{sb['iota2']:g}, rho^2 = {sb['rho2']:g}, k_R = {sb['k_r']:g})"
        )
    dk = abs(d["k_q"] - d["paper_k_q"])
    k_q_verdict = (f"<= {d['k_q_tolerance']:g}: matches" if d["k_q_matches_paper"]
                   else f"> {d['k_q_tolerance']:g}: differs")
    gamma_verdict = (
        "some k_q reaches gamma = 1 ((16)-(17) feasible at gamma <= 1)"
        if d["gamma_1_certified"]
        else "no k_q reaches gamma = 1 ((16)-(17) infeasible at gamma <= 1)"
    )
    lines += [
        f"  paper reports k_q = {d['paper_k_q']:g}, gamma = {d['paper_gamma']:g}",
        f"  k_q: |{d['k_q']:.4f} - {d['paper_k_q']:g}| = {dk:.4f} {k_q_verdict}",
        f"  gamma: {gamma_verdict}",
        f"  the paper's gamma = {d['paper_gamma']:g} is "
        + ("reproduced" if d["paper_gamma_reproduced"] else "not reproduced")
        + f" (the minimum over k_q is {d['gamma']:.4f})",
    ]
    return "\n".join(lines)
