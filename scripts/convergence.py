"""The rod's convergence study: beam error against vertex count and time step (docs/beam-model.md).

python scripts/convergence.py            # prints a Markdown table
"""

from __future__ import annotations

import dataclasses
import time

from yieldgrasp import load_scenario
from yieldgrasp.beam import cantilever_elastica
from yieldgrasp.model import build_beam, load_beam_end


def study(vertices=(12, 22, 42, 82), timesteps=(0.0005, 0.001, 0.002), settle_s: float = 2.0):
    """Errors of the rod against closed forms and the elastica, per vertex count and time step."""
    base = load_scenario("paper")
    b = base.beam
    ei, gj, length = b.bending_stiffness_n_m2, b.torsional_stiffness_n_m2, b.length_m
    lin = 1.0 * length**3 / (3 * ei)
    twist = 0.01 * length / gj
    dead = cantilever_elastica(length, ei, 100.0, "dead").transverse_tip_m
    foll = cantilever_elastica(length, ei, 100.0, "follower").transverse_tip_m
    rows = []
    for n in vertices:
        for dt in timesteps:
            scn = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, vertices=n, timestep_s=dt))
            rod = build_beam(scn)
            steps = int(round(settle_s / dt))
            t0 = time.perf_counter()
            r_lin = load_beam_end(rod, steps, force_n=1.0)
            wall = time.perf_counter() - t0
            r_tw = load_beam_end(rod, steps, torque_n_m=0.01)
            r_dead = load_beam_end(rod, steps, force_n=100.0, load="dead")
            r_foll = load_beam_end(rod, steps, force_n=100.0, load="follower")
            rows.append(
                {
                    "vertices": n,
                    "timestep_ms": dt * 1e3,
                    "linear_error": r_lin["deflection_m"] / lin - 1,
                    "twist_error": r_tw["twist_rad"] / twist - 1,
                    "dead_error": r_dead["deflection_m"] / dead - 1,
                    "follower_error": r_foll["deflection_m"] / foll - 1,
                    "edge_strain": max(r_dead["edge_strain_max"], r_foll["edge_strain_max"]),
                    "steps_per_s": steps / wall,
                    "warnings": sum(r_foll["warnings"]) + sum(r_dead["warnings"]),
                }
            )
    return rows


def markdown(rows) -> str:
    """The study as a Markdown table."""
    head = (
        "| vertices | dt (ms) | 1 N vs F l^3/3EI | 0.01 N*m vs T l/GJ | 100 N dead vs elastica | "
        "100 N follower vs elastica | largest edge strain | steps/s (no contact) | warnings |\n|---|---|---|---|---|---|---|---|---|"
    )
    body = [
        f"| {r['vertices']} | {r['timestep_ms']:g} | {100 * r['linear_error']:+.3f} % | {100 * r['twist_error']:+.4f} % | "
        f"{100 * r['dead_error']:+.3f} % | {100 * r['follower_error']:+.3f} % | {r['edge_strain']:.1e} | "
        f"{r['steps_per_s']:.0f} | {r['warnings']} |"
        for r in rows
    ]
    return "\n".join([head, *body])


if __name__ == "__main__":
    print(markdown(study()))
