"""From a scenario to a plot: override, plan, MuJoCo rollout, checks, a data frame and a figure.

    python examples/walkthrough.py [OUT_DIR]     # writes OUT_DIR/walkthrough.png (default: the working folder)

Its output is docs/walkthrough.md; tests/test_examples.py runs it in CI.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: the figure goes to a file
import matplotlib.pyplot as plt

from yieldgrasp import load_scenario, make_plan
from yieldgrasp.rollout import run_rollout

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# 1. A packaged scenario, changed the validated way (a bad key or value raises ScenarioError, naming it).
scenario = load_scenario("paper").with_overrides({"contacts.friction_margin": 0.1, "plasticity.segments": 20})
print(
    scenario.name,
    "| friction margin",
    scenario.contact_limits.friction_margin,
    "| segments",
    scenario.plasticity.segments,
)

# 2. The plan: the failure wrench, the certified optimal contact forces (eq. 16-19), tau = J^T f.
plan = make_plan(scenario)
print("wrench w_d", plan.task_wrench.round(3).tolist(), f"({plan.wrench_source})")
print("forces [n, t1, t2] per contact (N):")
print(plan.forces.contact_forces.round(3))
print("joint torques (N*m):", plan.torques_n_m.round(4).tolist(), "| status", plan.forces.status)

# 3. The MuJoCo rollout: close, ramp, hold, unload, rest; every check with its limit.
result = run_rollout(plan)
for check in result.checks:
    print(
        f"  {check.name:22s} {check.value:12.5g} {'<=' if check.sense == 'max' else '>='} {check.limit:<10.4g} "
        f"{check.unit:14s} {'pass' if check.passed else 'FAIL'}"
    )
print(
    "permanent set",
    f"{1e3 * result.plastic.sim_residual_deflection_m:.2f} mm,",
    "closed form",
    f"{1e3 * result.plastic.theory_residual_deflection_m:.2f} mm",
)

# 4. The time series as a data frame (pandas) and a dataset (xarray), with units.
df = result.timeseries.to_dataframe()
print("data frame", df.shape, "| e.g.", "contact_force_n[c3,normal]", df.attrs["units"]["contact_force_n[c3,normal]"])
print(df[["phase_name", "load_fraction", "tip_deflection_m", "contact_force_n[c3,normal]"]].iloc[::120].round(4))
ds = result.timeseries.to_xarray()
hold = ds.where(ds.phase_name == "hold", drop=True)
print(
    "mean normal force per contact over the hold (N):",
    hold.contact_force_n.sel(contact_component="normal").mean("time").round(3).values.tolist(),
)

# 5. A plot: the normal forces against the plan, by phase.
fig, ax = plt.subplots(figsize=(7, 3.5))
for contact in ds.contact.values:
    ax.plot(ds.time, ds.contact_force_n.sel(contact=contact, contact_component="normal"), label=f"{contact} simulated")
    ax.plot(ds.time, ds.planned_force_n.sel(contact=contact, contact_component="normal"), "k:", lw=0.8)
ax.set_xlabel("time (s)")
ax.set_ylabel("normal force (N)")
ax.set_title("paper grasp, 10 % friction margin: normal forces (dotted: the plan)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out / "walkthrough.png", dpi=100)
print("wrote", out / "walkthrough.png")
