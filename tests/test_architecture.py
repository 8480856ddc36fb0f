"""The house rules that a reader checks by eye, checked by the suite: stages import downwards, no function over
80 lines, the CLI a thin layer that nothing imports."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "yieldgrasp"

#: Each module's stage in the pipeline; a module may import only modules of its own stage or earlier ones.
STAGES = {
    "yieldgrasp.exceptions": 0,
    "yieldgrasp.extras": 0,
    "yieldgrasp.progress": 0,
    "yieldgrasp._gl": 0,
    "yieldgrasp.paths": 0,
    "yieldgrasp.runfolder": 0,
    "yieldgrasp.provenance": 0,
    "yieldgrasp._values": 0,
    "yieldgrasp.beam": 1,
    "yieldgrasp.plasticity": 1,
    "yieldgrasp.rod_section": 1,
    "yieldgrasp.grasp": 1,
    "yieldgrasp.forces": 2,
    "yieldgrasp.hands.base": 2,
    "yieldgrasp.fastsolve": 3,
    "yieldgrasp.hands.handgrasp": 2,
    "yieldgrasp.batch": 3,
    "yieldgrasp.compliance": 3,
    "yieldgrasp.hands.planar": 3,
    "yieldgrasp.hands.menagerie": 3,
    "yieldgrasp.hands.mjcf_config": 3,
    "yieldgrasp.hands.statics": 3,
    "yieldgrasp.hands.forceplan": 3,
    "yieldgrasp.hands.mjcf_plan": 3,
    "yieldgrasp.hands": 3,
    "yieldgrasp.scenario": 4,
    "yieldgrasp.simbeam": 4,
    "yieldgrasp.flexrod": 4,
    "yieldgrasp.plan": 5,
    "yieldgrasp.model": 5,
    "yieldgrasp.pads": 5,
    "yieldgrasp.hands.mjcf": 5,  # closes the hand on model.beam_mjcf's rod
    "yieldgrasp.fibre_beam": 5,
    "yieldgrasp.paper": 6,
    "yieldgrasp.rod_check": 6,
    "yieldgrasp.phases": 6,
    "yieldgrasp.timeseries": 6,
    "yieldgrasp.contacts": 6,
    "yieldgrasp.guards": 6,
    "yieldgrasp.hooks": 6,
    "yieldgrasp.checks": 6,
    "yieldgrasp.rollout": 7,
    "yieldgrasp.report": 8,
    "yieldgrasp.plots": 8,
    "yieldgrasp.render": 8,
    "yieldgrasp.pipeline": 9,
    "yieldgrasp.viewer": 9,
    "yieldgrasp.sweep.spec": 9,  # sweeps and synthesis run many cases of the pipeline
    "yieldgrasp.sweep.store": 9,
    "yieldgrasp.sweep.cases": 9,
    "yieldgrasp.sweep.engines": 9,
    "yieldgrasp.sweep.summary": 9,
    "yieldgrasp.sweep.runner": 9,
    "yieldgrasp.sweep": 9,
    "yieldgrasp.synthesis": 9,
    "yieldgrasp.sweep.bench": 10,
    "yieldgrasp.sweep.cli": 11,  # the sweep sub-command, hooked into yieldgrasp.cli by add_sweep_parser
    "yieldgrasp.bench": 10,
    "yieldgrasp.cli": 11,
    "yieldgrasp": 11,  # the package's public names, imported by users, not by its own modules
}
MAX_FUNCTION_LINES = 80


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), ast.parse(path.read_text(encoding="utf-8"))


def _imports(tree) -> set[str]:
    """Every yieldgrasp module a module imports, at the top or inside a function."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "yieldgrasp":
            if node.module == "yieldgrasp":
                out |= {f"yieldgrasp.{a.name}" for a in node.names}
            else:
                out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "yieldgrasp"}
    return out


MODULES = dict(_modules())


def test_every_module_has_a_stage():
    missing = sorted(set(MODULES) - set(STAGES))
    assert not missing, f"add these modules to STAGES in tests/test_architecture.py: {missing}"


def _upward(module: str, tree) -> list[str]:
    return sorted(d for d in _imports(tree) if d != module and d in STAGES and STAGES[d] > STAGES.get(module, -1))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_flow_down_the_pipeline(module):
    upward = _upward(module, MODULES[module])
    assert not upward, f"{module} (stage {STAGES.get(module)}) imports later stages: {upward}"


def test_no_import_cycle():
    graph = {m: {d for d in _imports(t) if d in MODULES and d != m and d != "yieldgrasp"} for m, t in MODULES.items()}
    state: dict[str, int] = {}

    def visit(m, path):
        if state.get(m) == 1:
            raise AssertionError(f"import cycle: {' -> '.join([*path, m])}")
        if state.get(m) == 2:
            return
        state[m] = 1
        for d in sorted(graph[m]):
            visit(d, [*path, m])
        state[m] = 2

    for m in sorted(graph):
        visit(m, [])


def test_nothing_imports_the_cli():
    importers = [m for m, t in MODULES.items() if m != "yieldgrasp.cli" and "yieldgrasp.cli" in _imports(t)]
    assert not importers


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_function_over_80_lines(module):
    long = [
        f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for node in ast.walk(MODULES[module])
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"{module}: {long}"


def test_an_upward_import_is_caught():
    """The layering check is not vacuous: the beam importing the rollout inside a function is caught."""
    tree = ast.parse("def f():\n    from yieldgrasp.rollout import run_rollout\n    import yieldgrasp.cli\n")
    assert _upward("yieldgrasp.beam", tree) == ["yieldgrasp.cli", "yieldgrasp.rollout"]
