"""Reports (stage 7): the JSON report other tools read, a readable summary, and safe writing of run folders.

JSON keys are stable: ``failure.*``, ``grasp.*``, ``forces.*`` (the analysis) and ``rollout.*``. Run folders are
written by :class:`~yieldgrasp.runfolder.RunFolder` (atomic, exclusive, never over a user's files).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from yieldgrasp.checks import grasp_holds
from yieldgrasp.phases import HOLD
from yieldgrasp.plan import Plan
from yieldgrasp.provenance import provenance
from yieldgrasp.runfolder import RunFolder  # noqa: F401  (its home was here; kept importable from here)
from yieldgrasp.runfolder import json_ready as _clean


def _solution_dict(sol, J) -> dict:
    from yieldgrasp.forces import joint_torques

    return {
        "contact_forces": sol.contact_forces,
        "stacked": sol.forces,
        "free_vector": sol.free_vector,
        "norm": sol.norm,
        "joint_torques": joint_torques(J, sol.forces),
        "margins": {k: v for k, v in sol.margins.items()},
        "friction_ratio": sol.friction_ratio,
        "active": list(sol.active),
        "max_violation_n": sol.max_violation_n,
        "equilibrium_residual_n": sol.equilibrium_residual_n,
        "equilibrium_tolerance_n": sol.equilibrium_tolerance_n,
        "solver": sol.solver,
        "status": sol.status,
        "solve_time_s": sol.solve_time_s,
        "iterations": sol.iterations,
        "certificate": sol.certificate,
        "subspace": sol.problem.subspace,
    }


def _failure_dict(plan: Plan) -> dict:
    """Stage 1: what the task wrench does to the beam, and the optimal failure wrench."""
    scn, a, of = plan.scenario, plan.assessment, plan.optimal_failure
    return {
        "wrench": plan.task_wrench,
        "wrench_source": plan.wrench_source,
        "safety_ratio": a.safety_ratio,
        "required_ratio": a.required_ratio,
        "fails": a.fails,
        "within_limits": a.within_limits,
        "criterion": a.criterion,
        "beam_theory": scn.failure.beam_theory,
        "root_moment_n_m": a.root_moment_n_m,
        "torque_n_m": a.torque_n_m,
        "bending_stress_pa": a.bending_stress_pa,
        "shear_stress_pa": a.shear_stress_pa,
        "equivalent_stress_pa": a.equivalent_stress_pa,
        "deflection_m": a.deflection_m,
        "twist_rad": a.twist_rad,
        "deflection_margin_m": a.deflection_margin_m,
        "twist_margin_rad": a.twist_margin_rad,
        "norm_n": a.norm,
        "optimal": None
        if of is None
        else {
            "wrench": of.wrench,
            "force_n": of.force_n,
            "torque_n_m": of.torque_n_m,
            "norm_n": of.norm,
            "characteristic_length_m": of.characteristic_length_m,
            "force_limit_n": of.force_limit_n,
            "torque_limit_n_m": of.torque_limit_n_m,
            "active": list(of.active),
            "safety_ratio": of.assessment.safety_ratio,
        },
        "optimal_error": plan.optimal_failure_error,
    }


def _grasp_dict(g) -> dict:
    """Stage 2: the grasp matrices and the contacts."""
    return {
        "G": g.G,
        "J": g.J,
        "K": g.K,
        "A": g.A,
        "B": g.B,
        "passive": g.passive,
        "grasp_rank": g.grasp_rank,
        "internal_dim": g.internal_dim,
        "active_internal_dim": g.active_internal_dim,
        "passive_internal_dim": g.passive_internal_dim,
        "active_singular_values": g.active_singular_values,
        "rank_tolerance": g.rank_tolerance,
        "contacts": [
            {
                "name": c.name,
                "link": c.link,
                "position_m": c.position_m,
                "normal": c.normal,
                "tangent1": c.tangent1,
                "tangent2": c.tangent2,
            }
            for c in g.contacts
        ],
    }


def analysis_report(plan: Plan) -> dict:
    """The analysis part of the report (stages 1-3) as a JSON-ready dict."""
    scn = plan.scenario
    g = plan.grasp
    forces = _solution_dict(plan.forces, g.J)
    qp = _solution_dict(plan.forces_qp, g.J) if plan.forces_qp is not None else None
    internal = _solution_dict(plan.forces_internal, g.J) if plan.forces_internal is not None else None
    report = {
        "scenario": {"name": scn.name, "description": scn.description, "source": scn.source},
        "provenance": provenance(),
        "failure": _failure_dict(plan),
        "grasp": _grasp_dict(g),
        "forces": {
            **forces,
            "qp": qp,  # None when the cross-check could not run; qp_error says why
            "qp_relative_difference": plan.qp_relative_difference,
            "qp_error": plan.forces_qp_error,
            "internal": internal,
            "restriction_cost_n": plan.restriction_cost_n,
            "closing": {"contact_forces": plan.closing.contact_forces, "joint_torques": plan.closing_torques_n_m},
            "limits": {
                "max_force_n": plan.contact_limits.max_force_n,
                "min_normal_force_n": plan.contact_limits.min_normal_force_n,
                "friction_coefficient": plan.contact_limits.friction_coefficient,
                "friction_margin": plan.contact_limits.friction_margin,
            },
        },
    }
    if plan.hand_plan is not None and plan.hand_plan.details:
        report["hand"] = plan.hand_plan.details  # the hand's own figures (an MJCF hand: actuators, points, limits)
    return _clean(report)


def rollout_report(result) -> dict:
    """The rollout part of the report as a JSON-ready dict."""
    ts = result.timeseries
    hold_end = float(ts["time_s"][-1])
    hold = ts.in_hold
    # Loaded figures at the end of the hold (with unloading, the run goes on past it), the last sample otherwise.
    e = int(np.flatnonzero(hold)[-1]) if hold.any() else len(hold) - 1
    ramp = ts.phase < HOLD  # the closing and ramp phases (yieldgrasp.phases)
    checks = [c.as_dict() for c in result.checks]
    return _clean(
        {
            "passed": result.passed,
            "grasp_holds": grasp_holds(result.checks),
            "checks": checks,
            "tip_deflection_m": result.tip_deflection_m,
            "tip_twist_deg": math.degrees(result.tip_twist_rad),
            "tip_twist_rad": result.tip_twist_rad,
            "max_friction_ratio": result.max_friction_ratio,
            "max_slip_speed_m_s": result.max_slip_speed_m_s,
            "min_normal_force_n": result.min_normal_force_n,
            "ramp_max_friction_ratio": float(np.max(ts["friction_ratio"][ramp])) if ramp.any() else None,
            "ramp_max_slip_speed_m_s": float(np.max(ts["slip_speed_m_s"][ramp])) if ramp.any() else None,
            "root_safety_ratio": result.root_safety_ratio,
            "root_moment_n_m": float(ts["root_moment_n_m"][e]),
            "load_mode": result.load_mode,
            "contact_names": list(ts.contact_names) or [f"c{i + 1}" for i in range(ts.contact_force_n.shape[1])],
            "final_contact_forces": ts["contact_force_n"][e],
            "final_predicted_forces": ts["predicted_force_n"][e],
            "final_planned_forces": ts["planned_force_n"][e],
            "final_passive_coordinate_n": ts["passive_coordinate_n"][e],
            "slip_distance_m": list(result.slip_distance_m),
            "contact_model": result.contact_model,
            "force_split": result.force_split,
            "simulated_s": hold_end,
            "hold_end": result.hold_end,
            "axial_force_simulated": False,
            "steps": result.steps,
            "wall_s": result.wall_s,
            "real_time_factor": result.real_time_factor,
            "max_edge_strain": float(np.max(ts["edge_strain_max"])),
            "max_penetration_m": float(np.max(ts["penetration_max_m"])),
            "servo_torque_n_m": ts["servo_torque_n_m"][e],
            "plastic": plastic_report(result.plastic) if getattr(result, "plastic", None) is not None else None,
        }
    )


def _num(x: Any, spec: str) -> str:
    """Format a report number; non-finite values arrive as the strings "inf", "-inf", "nan" (see _clean)."""
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return format(x, spec)
    width = "".join(ch for ch in spec.split(".")[0] if ch.isdigit())
    return format("-" if x is None else str(x), f">{width}" if width else "")


def _scaled(x: Any, factor: float) -> Any:
    return x * factor if isinstance(x, (int, float)) and not isinstance(x, bool) else x


def plastic_report(outcome) -> dict:
    """The permanent set next to the closed form (:class:`yieldgrasp.fibre_beam.PlasticOutcome`), JSON-ready."""
    o = outcome
    return _clean(
        {
            "force_n": o.force_n,
            "torque_n_m": o.torque_n_m,
            "load_mode": o.load_mode,
            "segment_m": o.ds_m,
            "loaded_deflection_m": {
                "simulated": o.sim_loaded_deflection_m,
                "closed_form": o.theory_loaded_deflection_m,
            },
            "residual_deflection_m": {
                "simulated": o.sim_residual_deflection_m,
                "closed_form": o.theory_residual_deflection_m,
            },
            "residual_twist_rad": {"simulated": o.sim_residual_twist_rad, "closed_form": o.theory_residual_twist_rad},
            "loaded_twist_rad": o.sim_loaded_twist_rad,
            "residual_tip_deflection_m": o.sim_residual_tip_deflection_m,
            "yielded_length_m": {"simulated": o.sim_yielded_length_m, "closed_form": o.theory_yielded_length_m},
            "plastic_curvature_per_m": {
                "simulated_at_half_ds": o.sim_plastic_curvature_first_joint_per_m,
                "closed_form_at_half_ds": o.theory_plastic_curvature_first_joint_per_m,
                "closed_form_at_root": o.theory_plastic_curvature_root_per_m,
            },
            "plastic_hinge": o.plastic_hinge,
            "reverse_yield": o.reverse_yield,
            "monotone_loading": o.monotone_loading,
            "torsion_yielded": o.torsion_yielded,
            "max_plastic_strain": o.plastic_strain_max,
            "max_plastic_strain_at_ramp_end": o.plastic_strain_ramp_end,
            "unloading_plastic_change_m": o.unloading_plastic_change,
            "target_permanent_set_m": o.target_permanent_set_m,
            "yielded_joints": o.yielded_joints,
        }
    )


def plastic_lines(plastic: dict) -> list[str]:
    """The permanent set in sentences (CLI and report.md)."""
    p = plastic
    res, cf = p["residual_deflection_m"]["simulated"], p["residual_deflection_m"]["closed_form"]
    rel = f" ({100 * (res / cf - 1):+.2f} %)" if cf else ""
    out = [
        f"permanent set {res * 1e3:.4g} mm at the grasp station after unloading; closed form {cf * 1e3:.4g} mm{rel} "
        f"({p['load_mode']} load F = {p['force_n']:.4g} N, T = {p['torque_n_m']:.4g} N*m)",
        f"loaded deflection {p['loaded_deflection_m']['simulated'] * 1e3:.4g} mm (closed form "
        f"{p['loaded_deflection_m']['closed_form'] * 1e3:.4g} mm); residual twist "
        f"{p['residual_twist_rad']['simulated']:.3g} rad (closed form {p['residual_twist_rad']['closed_form']:.3g} rad, "
        f"torsion {'yielded' if p['torsion_yielded'] else 'elastic'})",
        f"yielded length {p['yielded_length_m']['simulated'] * 1e3:.4g} mm from the root (closed form "
        f"{p['yielded_length_m']['closed_form'] * 1e3:.4g} mm, segment {p['segment_m'] * 1e3:.3g} mm); plastic "
        f"curvature at ds/2 {p['plastic_curvature_per_m']['simulated_at_half_ds']:.4g} 1/m (closed form "
        f"{p['plastic_curvature_per_m']['closed_form_at_half_ds']:.4g}, at the root "
        f"{p['plastic_curvature_per_m']['closed_form_at_root']:.4g}); largest plastic strain "
        f"{p['max_plastic_strain']:.4g}",
        ("plastic hinge (M_p reached: the beam collapses)" if p["plastic_hinge"] else "no plastic hinge (M < M_p)")
        + f"; reverse yield on unloading: {'yes' if p['reverse_yield'] else 'no'}; monotone loading: "
        f"{'yes' if p['monotone_loading'] else 'no'}; plastic change while unloading {p['unloading_plastic_change_m']:.3g} m",
    ]
    if p.get("target_permanent_set_m") is not None:
        t = p["target_permanent_set_m"]
        out.append(
            f"asked for a permanent set of {t * 1e3:.4g} mm: got {res * 1e3:.4g} mm ({100 * (res / t - 1):+.2f} %)"
        )
    return out


def elastic_theory(plan: Plan, rollout: dict) -> dict | None:
    """The elastic rod's end-of-hold figures against beam theory, for a run without the plastic beam.

    Theory: the tip deflection of the exact elastica under the rollout's load mode at the task force, the twist
    ``T l / (G J)`` (eq. 5), and the root safety ratio of the criterion with the elastica's root moment
    (:func:`yieldgrasp.beam.assess_wrench`); G and E are the material's (E_L and G_LT for wood). None where the
    comparison does not apply: a plastic run (its own closed form), or a task wrench with end moments.

    Returns:
        ``{quantity: {"simulated", "theory", "relative_error"}}``, ``{"unavailable": why}`` where the theory
        refuses the wrench (a rectangle bent about both axes on the elastica), or None.
    """
    import dataclasses

    from yieldgrasp.beam import assess_wrench, cantilever_elastica
    from yieldgrasp.exceptions import YieldGraspError

    w, scn, load = np.asarray(plan.task_wrench, dtype=float), plan.scenario, rollout["load_mode"]
    if rollout.get("plastic") or abs(w[3]) > 1e-12 or abs(w[4]) > 1e-12 or load not in ("dead", "follower"):
        return None
    beam, force = scn.beam, float(math.hypot(w[0], w[1]))
    try:
        elastica = (
            cantilever_elastica(beam.grasp_station_m, beam.bending_stiffness_n_m2, force, load) if force else None
        )
        ratio = assess_wrench(beam, scn.limits, dataclasses.replace(scn.failure, beam_theory=load), w).safety_ratio
    except YieldGraspError as exc:  # the run's own verdict stands; the comparison says why it is missing
        return {"unavailable": str(exc)}
    theory = {
        "tip_deflection_m": elastica.transverse_tip_m if elastica else 0.0,
        "tip_twist_rad": abs(w[5]) * beam.grasp_station_m / beam.torsional_stiffness_n_m2,
        "root_safety_ratio": ratio,
    }
    out = {}
    for key, value in theory.items():
        sim = abs(float(rollout[key]))
        error = abs(sim - value) / value if value and math.isfinite(value) else None
        out[key] = {"simulated": sim, "theory": float(value), "relative_error": error}
    return out


def theory_lines(theory: dict) -> list[str]:
    """One line per quantity of :func:`elastic_theory`: simulated, theory, relative error."""
    words = {
        "tip_deflection_m": ("tip deflection", " m", "elastica"),
        "tip_twist_rad": ("tip twist", " rad", "T l / (G J)"),
        "root_safety_ratio": ("root safety ratio", "", "criterion at the elastica's root moment"),
    }
    if "unavailable" in theory:
        return [f"not compared with beam theory: {theory['unavailable']}"]
    lines = []
    for key, row in theory.items():
        name, unit, source = words[key]
        err = "n/a" if row["relative_error"] is None else f"{100 * row['relative_error']:.3f} %"
        lines.append(
            f"{name} simulated {_num(row['simulated'], '.6g')}{unit}, theory {_num(row['theory'], '.6g')}{unit} "
            f"({source}): difference {err}"
        )
    return lines


def _fmt_vec(v, digits=4) -> str:
    # Round-off (|x| < 1e-9) prints as 0, not as -4.9e-15.
    a = np.asarray(v, dtype=float).ravel()
    return "[" + ", ".join(f"{(0.0 if abs(x) < 1e-9 else x):.{digits}g}" for x in a) + "]"


def text_summary(plan: Plan) -> str:
    """A readable summary of stages 1-3."""
    a, sol, scn = plan.assessment, plan.forces, plan.scenario
    lines = [
        f"scenario   {scn.name}: {scn.description}",
        f"wrench     w_d = {_fmt_vec(plan.task_wrench)} (N, N*m; {plan.wrench_source})",
        f"beam       root moment {a.root_moment_n_m:.4g} N*m, torque {a.torque_n_m:.4g} N*m, "
        f"sigma {a.bending_stress_pa / 1e6:.4g} MPa, tau {a.shear_stress_pa / 1e6:.4g} MPa",
        f"           {a.criterion} sigma_eq {a.equivalent_stress_pa / 1e6:.4g} MPa, safety ratio S_y/sigma_eq = "
        f"{a.safety_ratio:.4f} -> {'YIELDS' if a.fails else 'does not yield'} (needs <= {a.required_ratio:.4g})",
        f"           deflection {a.deflection_m:.4g} m (limit {scn.limits.max_deflection_m:g}), twist "
        f"{math.degrees(a.twist_rad):.4g} deg (limit {math.degrees(scn.limits.max_twist_rad):.4g}) -> "
        f"{'within limits' if a.within_limits else 'LIMIT VIOLATED'}",
    ]
    lever = scn.beam.grasp_station_m
    if scn.failure.beam_theory == "linear" and a.deflection_m > 0.1 * lever and abs(plan.task_wrench[1]) > 0:
        from yieldgrasp.beam import cantilever_elastica

        el = cantilever_elastica(
            lever, scn.beam.bending_stiffness_n_m2, float(np.hypot(*plan.task_wrench[:2])), "follower"
        )
        lines.append(
            f"note       linear theory at a deflection of {100 * a.deflection_m / lever:.0f} % of the lever arm: the "
            f"follower-load elastica gives {el.transverse_tip_m:.4g} m and a root moment of {el.root_moment_n_m:.4g} N*m "
            '(set failure.beam_theory = "follower" to plan on it)'
        )
    of = plan.optimal_failure
    if of is not None:
        lines.append(
            f"optimal    failure wrench {_fmt_vec(of.wrench)} (norm {of.norm:.4g} N, L_c = {of.characteristic_length_m:g} m; "
            f"active: {', '.join(of.active)})"
        )
    else:
        lines.append(f"optimal    none: {plan.optimal_failure_error}")
    g = plan.grasp
    lines.append(
        f"grasp      {g.n_contacts} contacts, rank G = {g.grasp_rank}, internal g = {g.internal_dim}, active e = "
        f"{g.active_internal_dim}, passive {g.passive_internal_dim}"
    )
    lines.append(
        f"forces     {sol.solver} {sol.status} in {sol.solve_time_s * 1e3:.3g} ms, ||f|| = {sol.norm:.6g} N, "
        f"duality gap {sol.certificate.get('duality_gap', float('nan')):.2e}, ||G f + w|| = {sol.equilibrium_residual_n:.1e}"
    )
    lines.append(
        "           contact   f_n        f_t1       f_t2       |f|      friction  margins (max, min_n, fric) N"
    )
    for i, c in enumerate(g.contacts):
        f = sol.contact_forces[i]
        lines.append(
            f"           {c.name:8s} {f[0]:9.4f} {f[1]:10.4f} {f[2]:10.4f} {np.linalg.norm(f):8.3f}  {sol.friction_ratio[i]:8.4f}"
            f"  {sol.margins['max_force'][i]:7.3f} {sol.margins['min_normal'][i]:7.3f} {sol.margins['friction'][i]:7.3f}"
        )
    lines.append(f"           active: {', '.join(sol.active) or 'none'}")
    lines.append(plan.hand_plan.command_line.format(_fmt_vec(plan.torques_n_m)))
    qp = plan.forces_qp
    if qp is not None:
        lines.append(
            f"qp check   {qp.solver} ||f|| = {qp.norm:.6g} N (relative difference {plan.qp_relative_difference:.1e})"
        )
    else:
        lines.append(f"qp check   could not run: {plan.forces_qp_error}")
    if plan.closing_note is not None:
        lines.append(f"closing    {plan.closing_note}")
    if plan.forces_internal is not None:
        lines.append(
            f"null(G)    over all internal forces ||f|| = {plan.forces_internal.norm:.6g} N: restricting to the "
            f"controllable ones costs {plan.restriction_cost_n:.4g} N"
        )
    return "\n".join(lines)


def checks_table(rollout: dict) -> str:
    """The rollout checks as a text table; ``limit`` is the threshold applied (tolerance included)."""
    lines = [f"{'check':20s} {'value':>12s}    {'limit':>12s} {'unit':14s} result"]
    for c in rollout["checks"]:
        rel = ">=" if c.get("sense") == "min" else "<="  # what passing means: value <= limit, or >= for a minimum
        lines.append(
            f"{c['name']:20s} {_num(c['value'], '12.5g')} {rel} {_num(c['limit'], '12.5g')} {c['unit']:14s} "
            f"{'pass' if c['passed'] else 'FAIL'}"
        )
    lines.append(
        f"figures    largest friction ratio {_num(rollout['max_friction_ratio'], '.4g')} (about MuJoCo's normals), "
        f"largest slip speed {_num(rollout['max_slip_speed_m_s'], '.3g')} m/s, over the hold; contact model "
        f"{rollout['contact_model']}"
    )
    lines.append(f"{'forces N':10s} {'optimized':>26s} {'predicted (eq. 10)':>26s} {'simulated':>26s}")
    for i, (a, b, c) in enumerate(
        zip(
            rollout["final_planned_forces"],
            rollout["final_predicted_forces"],
            rollout["final_contact_forces"],
            strict=True,
        )
    ):
        # The contact's one name, as the checks and the plots call it (an MJCF hand's pad names).
        name = rollout["contact_names"][i] if "contact_names" in rollout else f"c{i + 1}"
        lines.append(f"{name:10s} {_fmt_vec(a):>26s} {_fmt_vec(b):>26s} {_fmt_vec(c):>26s}")
    if rollout.get("plastic"):
        lines += [f"plastic    {line}" for line in plastic_lines(rollout["plastic"])]
    if rollout.get("theory"):
        lines += [f"theory     {line}" for line in theory_lines(rollout["theory"])]
    lines.append(
        f"rollout {'PASSED' if rollout['passed'] else 'FAILED'}; grasp {'holds' if rollout['grasp_holds'] else 'does not hold'}"
    )
    return "\n".join(lines)


def rollout_findings(plan: Plan, rollout: dict) -> list[str]:
    """Plain sentences on what a failed check means physically (empty when every check passed)."""
    failed = {c["name"]: c for c in rollout["checks"] if not c["passed"]}
    out = []
    on_cone = [n for n in plan.forces.active if n.startswith("friction:")]
    # Said only where it is what was measured on the paper's grasp: the passive force alone is off (the contact
    # on its cone slid within the slip limit, everything else as planned).
    if on_cone and plan.scenario.contact_limits.friction_margin == 0 and set(failed) == {"passive_coordinate"}:
        names = ", ".join(n.split(":", 1)[1] for n in on_cone)
        xi = ", ".join(f"{x:.3g}" for x in rollout["final_passive_coordinate_n"])
        out.append(
            f"finding: the plan puts {names} exactly on its friction cone (contacts.friction_margin = 0). In the "
            f"simulation such a contact slides a little (at most {max(rollout['slip_distance_m']) * 1e3:.3g} mm, "
            "within the slip limit) "
            f"and the passive internal force, which no joint can set, ends at {xi} N instead of the predicted "
            "value: a physical property of a zero-margin grasp, not of the simulator. Plan with a friction margin "
            "(scenario paper-margin, 10 %, passes every check)"
        )
    if "max_contact_force" in failed and rollout.get("contact_model") == "mujoco":
        out.append(
            "finding: with MuJoCo's contact alone (simulation.contact_model = 'mujoco') a sticking contact creeps, "
            "so the passive internal force drifts and overloads a contact; the pads (contact_model = 'pads') give "
            "the contacts the plan's stiffness (docs/contact-model.md)"
        )
    return out


def markdown_report(plan: Plan, analysis: dict, rollout: dict | None, figures: list[str]) -> str:
    """The human summary ``report.md``."""
    parts = [
        f"# yieldgrasp run: {plan.scenario.name}",
        "",
        plan.scenario.description,
        "",
        "## Plan",
        "",
        "```",
        text_summary(plan),
        "```",
        "",
    ]
    if rollout is not None:
        parts += [
            "## MuJoCo rollout",
            "",
            f"Load mode {rollout['load_mode']}; {_num(rollout['simulated_s'], '.2f')} s simulated in "
            f"{_num(rollout['wall_s'], '.2f')} s "
            f"({rollout['steps']} steps). Verdict: **{'passed' if rollout['passed'] else 'failed'}**; the grasp "
            f"{'holds' if rollout['grasp_holds'] else 'does not hold'} (contact, normal force, friction, slip).",
            "",
            "| check | value | passes if | limit | unit | result |",
            "|---|---|---|---|---|---|",
        ]
        for c in rollout["checks"]:
            parts.append(
                f"| {c['name']} | {_num(c['value'], '.5g')} | {'≥' if c.get('sense') == 'min' else '≤'} | "
                f"{_num(c['limit'], '.5g')} | {c['unit']} | {'pass' if c['passed'] else '**FAIL**'} |"
            )
        parts.append("")  # a Markdown table ends at a blank line
        if rollout.get("ramp_max_friction_ratio") is not None:
            parts += [
                "Before the hold (closing and ramp) the largest friction ratio was "
                f"{_num(rollout['ramp_max_friction_ratio'], '.3f')} and the largest slip speed "
                f"{_num(_scaled(rollout['ramp_max_slip_speed_m_s'], 1e3), '.3f')} mm/s.",
                "",
            ]
        split = rollout["force_split"]
        parts += [
            "",
            "Simulated minus planned contact forces at the end: "
            f"{_num(_scaled(split['passive_relative'], 100), '.1f')} % of "
            f"||f_plan|| in the passive internal subspace (which the joints cannot control), "
            f"{_num(_scaled(split['rest_relative'], 100), '.1f')} % elsewhere.",
            "",
        ]
        for c in rollout["checks"]:
            parts.append(f"- **{c['name']}**: {c['detail']}.")
        parts.append("")
        if rollout.get("theory"):
            parts += ["## Elastic figures against beam theory", ""]
            parts += [f"- {line}." for line in theory_lines(rollout["theory"])]
            parts.append("")
        if rollout.get("plastic"):
            parts += ["## Permanent set (elasto-plastic beam, unloaded)", ""]
            parts += [f"- {line}." for line in plastic_lines(rollout["plastic"])]
            parts.append("")
        for line in rollout_findings(plan, rollout):
            parts += [f"**{line.split(':', 1)[0].capitalize()}**:{line.split(':', 1)[1]}.", ""]
    for fig in figures:
        parts += [f"![{Path(fig).stem}]({Path(fig).name})", ""]
    return "\n".join(parts)


def dumps(data: dict) -> str:
    """Stable JSON text."""
    return json.dumps(_clean(data), indent=2, sort_keys=True)
