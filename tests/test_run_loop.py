"""The one run loop (issue 24): every time-domain run goes through simulate/run.py, derived numbers are computed
once per configuration, and the package's layout keeps its layering."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import arecibo_casadi as ac
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.simulate.failure import CableBreak

PACKAGE = Path(ac.__file__).parent
ROOT = Path(__file__).resolve().parents[1]


def test_derive_runs_once_per_simulate_and_once_per_configuration_of_a_failure_run():
    """One simulate derives its configuration once; a failure run once for the intact and once for the broken
    network (the configuration of the statics after the break), however often the numbers are asked for."""
    cfg = ac.upgraded()
    derive.cache_clear()
    ac.simulate(cfg, ac.SteadyWind(speed_m_s=10.0), 2.0)
    assert derive.cache_info().misses == 1
    derive.cache_clear()
    ac.simulate_failure(cfg, ac.SteadyWind(speed_m_s=5.0), 2.0, breaks=[CableBreak.parse("T3:aux:1@1")])
    assert derive.cache_info().misses == 2


def test_issue24_height_mode_settle_comes_to_the_rootfinders_equilibrium():
    """The settle runs with the parameters of the equilibrium it is checked against: in the 'height' mode, the
    jack tension the rootfinder solved. Before the run loop it used the set tension and came to rest 0.27 m away."""
    cfg = ac.upgraded().replace(
        **{"network.tiedowns": "height", "network.temperature_change_k": 15.0, "network.backstay_expansion": True}
    )
    run = ac.settle(cfg, duration_s=150.0, extra_damping_per_s=0.5, output_step_s=1.0)
    assert run.distance_from_equilibrium_m < 1e-6
    assert run.settled


def test_a_reference_of_another_configuration_is_refused():
    """A run's parameters come from the equilibrium it starts from: one of another configuration is refused."""
    eq = ac.solve_equilibrium(ac.original())
    with pytest.raises(ac.ConfigError, match="reference"):
        ac.simulate(ac.upgraded(), ac.CALM, 1.0, reference=eq)


def test_the_code_fingerprint_covers_every_subpackage(tmp_path):
    """Reports and cached cases are keyed by a hash of the whole package: a change in any subpackage changes it."""
    import shutil

    from arecibo_casadi.infra.provenance import PACKAGE_DIR, code_fingerprint

    assert PACKAGE_DIR == PACKAGE.resolve()
    copy = tmp_path / "pkg"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = code_fingerprint.__wrapped__(copy)
    (copy / "model" / "cables.py").write_text((copy / "model" / "cables.py").read_text() + "\n# changed\n")
    assert code_fingerprint.__wrapped__(copy) != before


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("arecibo_casadi"):
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.startswith("arecibo_casadi"))
    return names


#: what each layer may not import (the lower layers know nothing of the ones above them)
FORBIDDEN = {
    "config": ("model", "simulate", "equilibrium", "modal", "optimise", "sweep", "studies", "report", "peers", "cli"),
    "model": ("simulate", "equilibrium", "modal", "optimise", "sweep", "studies", "report", "peers", "cli"),
    "infra": ("model", "simulate", "equilibrium", "modal", "optimise", "sweep", "studies", "report", "peers", "cli"),
}


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_the_lower_layers_do_not_import_the_upper_ones(layer):
    bad = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        for name in _imports(path):
            parts = name.split(".")
            if len(parts) > 1 and parts[1] in FORBIDDEN[layer]:
                bad.append(f"{path.relative_to(PACKAGE)} imports {name}")
    assert not bad, bad


def test_no_private_name_is_imported_across_modules():
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("arecibo_casadi"):
                private = [a.name for a in node.names if a.name.startswith("_") and not a.name.startswith("__")]
                bad += [f"{path.relative_to(PACKAGE)}: {name}" for name in private]
    assert not bad, bad


def test_every_time_domain_run_uses_the_run_loop():
    """Only simulate/run.py and the integrator layer call a runner; simulate, failure and settle build a RunLoop."""
    for module in ("__init__", "failure", "settle"):
        text = (PACKAGE / "simulate" / f"{module}.py").read_text()
        assert "RunLoop(" in text and "make_runner" not in text and "ca.integrator" not in text, module


def test_free_decay_on_the_run_loop_matches_the_states_it_started_from():
    """A run from the equilibrium in calm air stays there (the loop's offset state and parameters are the
    equilibrium's own)."""
    run = ac.simulate(ac.upgraded(), ac.CALM, 2.0)
    assert np.max(np.abs(run.states - run.states[:, :1])) < 1e-9


def test_the_default_integrator_is_the_compiled_adaptive_radau(capsys):
    """A run without an integrator named takes the fastest validated one, compiled where a compiler exists."""
    from arecibo_casadi.infra.jit import compiler

    run = ac.simulate(ac.original(), ac.SteadyWind(speed_m_s=10.0), 2.0)
    assert run.integrator == "radau5-adaptive"
    assert run.stats["compiled"] is (compiler() is not None)


def test_without_a_compiler_the_default_runs_its_python_loop_with_one_line(monkeypatch, capsys):
    from arecibo_casadi.simulate import integrators

    monkeypatch.setenv("CC", "/nonexistent/arecibo-test-cc")
    monkeypatch.setattr(integrators, "_warned_no_compiler", False)
    run = ac.simulate(ac.original(), ac.SteadyWind(speed_m_s=10.0), 1.0)
    again = ac.simulate(ac.original(), ac.SteadyWind(speed_m_s=10.0), 1.0)
    assert run.stats["compiled"] is False and again.stats["compiled"] is False
    err = capsys.readouterr().err
    assert err.count("no C compiler") == 1 and len(err.strip().splitlines()) == 1


def test_the_cli_default_is_radau5_adaptive_and_cvodes_bdf_for_failure_runs(capsys):
    import json

    from arecibo_casadi import cli

    assert cli.main(["simulate", "--duration", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["integrator"] == "radau5-adaptive"
    assert cli.main(["simulate", "--duration", "2", "--break-cable", "T1:main:1@1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["solver"]["integrator"] == "cvodes-bdf"


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """module -> the package's modules it imports (at the top or inside a function; relative imports resolved;
    a module importing its own parent package is left out: that is the package's namespace, not a dependency)."""
    mods = {}
    for path in package.rglob("*.py"):
        parts = ("arecibo_casadi",) + path.relative_to(package).with_suffix("").parts
        is_pkg = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    graph = {m: set() for m in mods}
    for m, (path, is_pkg) in mods.items():
        here = m.split(".") if is_pkg else m.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = here[: len(here) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            graph[m].update(t for t in targets if t in mods and t != m and not m.startswith(t + "."))
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_package_has_no_import_cycle():
    """Before issue 24 building a parameter vector ran a static solve (model/parameters -> equilibrium -> model):
    the one cycle. Lazy imports inside functions count: they are dependencies too."""
    assert cycles(import_graph()) == []


def test_the_cycle_finder_finds_a_cycle(tmp_path):
    """The test above can fail: a package whose two modules import each other (one lazily, relative) is found."""
    pkg = tmp_path / "arecibo_casadi"
    (pkg / "model").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "model" / "__init__.py").write_text("")
    (pkg / "model" / "parameters.py").write_text("def f():\n    from ..equilibrium import g\n")
    (pkg / "equilibrium.py").write_text("from arecibo_casadi.model.parameters import f\n")
    assert cycles(import_graph(pkg)) == [["arecibo_casadi.equilibrium", "arecibo_casadi.model.parameters"]]


def test_every_mutation_of_the_mutation_check_still_finds_its_text():
    """tests/mutations.py changes the code by text: a pattern that no longer occurs (the code was rewritten) would
    test nothing, so each must occur exactly once in its file."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("mutations", ROOT / "tests" / "mutations.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for mutation in module.MUTATIONS:
        name, path, text = mutation[:3]
        assert (ROOT / path).read_text().count(text) == 1, (name, path)
