"""Attachment-radius optimisation: IPOPT against brute force, exact derivatives against finite differences,
active constraints, infeasibility reported, inputs checked."""

import json

import numpy as np
import pytest

from arecibo_casadi import original
from arecibo_casadi.cli import main
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.optimise import (
    AttachmentProblem,
    evaluate,
    objective_gradient,
    optimise_attachment,
    reference_values,
)


@pytest.fixture(scope="module")
def refs():
    return reference_values(original(), AttachmentProblem())


@pytest.mark.parametrize("weight", [0.5, 1.0])
def test_optimum_matches_brute_force(refs, weight):
    problem = AttachmentProblem(weight_tilt=weight)
    opt = optimise_attachment(original(), problem, references=refs)
    grid = np.linspace(15.0, 55.0, 17)
    values = [evaluate(original(), problem, float(r), refs)["objective"] for r in grid]
    assert opt.attach_radius_m == pytest.approx(grid[int(np.argmin(values))], abs=0.5)
    assert opt.objective <= min(values) + 1e-9
    # the NLP's own objective equals the rootfinder's at the optimum
    assert opt.objective == pytest.approx(opt.extras["objective_rootfinder"], rel=1e-8)


def test_references_are_the_rootfinders_worst_case_at_the_thesis_radius(refs):
    """The objective's scales are the worst error and tilt over the directions at 38.01 m, computed here by the
    rootfinder, and IPOPT (the equilibrium equations as constraints, a different path) pinned to 38.01 m scores
    each term 1."""
    from arecibo_casadi import SteadyWind, solve_equilibrium

    eq0 = solve_equilibrium(original())
    windy = [
        solve_equilibrium(original(), SteadyWind(speed_m_s=10.0, direction_deg=d), reference=eq0) for d in (0, 30, 60)
    ]
    assert refs[0] == pytest.approx(max(w.error_in_fp_m for w in windy), rel=1e-9)
    assert refs[1] == pytest.approx(max(w.tilt_rad for w in windy), rel=1e-9)
    pinned = optimise_attachment(
        original(), AttachmentProblem(radius_bounds_m=(38.01 - 1e-7, 38.01 + 1e-7)), references=refs
    )
    assert pinned.objective == pytest.approx(2.0, rel=1e-5)


@pytest.mark.parametrize("radius", [25.0, 45.0])
def test_gradient_matches_central_difference(refs, radius):
    problem = AttachmentProblem()
    h = 1e-3
    fd = (
        evaluate(original(), problem, radius + h, refs)["objective"]
        - evaluate(original(), problem, radius - h, refs)["objective"]
    ) / (2 * h)
    assert objective_gradient(original(), problem, radius, refs) == pytest.approx(fd, rel=1e-3)


def test_tilt_cap_is_met_and_active(refs):
    lo = evaluate(original(), AttachmentProblem(), 55.0, refs)["tilt_rad"]
    hi = evaluate(original(), AttachmentProblem(), 15.0, refs)["tilt_rad"]
    cap = 0.5 * (lo + hi)
    opt = optimise_attachment(original(), AttachmentProblem(tilt_cap_rad=cap), references=refs, initial_radius_m=55.0)
    assert opt.tilt_rad == pytest.approx(cap, rel=1e-6)  # active: less error needs more tilt
    assert 15.0 < opt.attach_radius_m < 55.0


def test_tension_constraint_bounds_the_radius(refs):
    """Tension falls as the radius grows: a safety factor just feasible near the upper bound makes the
    tension constraint active, at a radius below 55 m, although the weights alone would pick 15 m."""
    t55 = evaluate(original(), AttachmentProblem(), 55.0, refs)["max_tension_per_cable_n"]
    sf = original().cables.breaking_strength_n / (t55 * 1.001)
    opt = optimise_attachment(original(), AttachmentProblem(weight_tilt=0.2, safety_factor=sf), references=refs)
    assert 50.0 < opt.attach_radius_m < 55.0
    assert opt.max_tension_per_cable_n == pytest.approx(original().cables.breaking_strength_n / sf, rel=1e-6)


def test_infeasible_design_raises_with_diagnostics(refs):
    """A tension limit that no radius meets is bad input, said as infeasible with the numbers (issue 38 item 5)."""
    with pytest.raises(ConfigError, match="infeasible: safety factor 2 allows 2.322e") as info:
        optimise_attachment(original(), AttachmentProblem(safety_factor=2.0), references=refs)
    assert "least largest tension" in str(info.value)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"wind_speed_m_s": 0.0}, "wind_speed_m_s"),
        ({"directions_deg": ()}, "directions_deg"),
        ({"weight_tilt": -1.0}, "weight_tilt"),
        ({"safety_factor": 0.9}, "safety_factor"),
        ({"aggregate": "median"}, "aggregate"),
        ({"radius_bounds_m": (40.0, 20.0)}, "radius_bounds_m"),
    ],
)
def test_bad_problem_names_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        AttachmentProblem(**kwargs)


def test_cli_json(capsys):
    assert main(["optimise", "attachment", "--json", "--directions", "0,60"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "attach_radius_m",
        "error_in_fp_m",
        "tilt_rad",
        "max_tension_per_cable_n",
        "iterations",
        "solve_time_s",
    ):
        assert key in out
    assert out["directions_deg"] == [0.0, 60.0]


def test_the_turbulent_optimum_is_the_best_of_a_grid_and_its_reference_scores_two():
    """optimise_attachment_turbulent (issue 27 item 5): the objective is 2 at the thesis's radius (each term 1
    there), and the bounded search's optimum is no worse than any radius of a 9-point grid over the bounds."""

    from arecibo_casadi.model.wind import SteadyWind, Turbulence
    from arecibo_casadi.optimise import optimise_attachment_turbulent, turbulent_error

    cfg, wind, turb = original(), SteadyWind(speed_m_s=10.0), Turbulence(intensity=0.1)
    best = optimise_attachment_turbulent(cfg, wind, turb, weight_tilt=0.25)
    e_ref, b_ref = best["reference_rms_error_in_fp_m"], best["reference_rms_tilt_rad"]

    def objective(r):
        f = turbulent_error(cfg, r, wind, turb)
        return f["rms_error_in_fp_m"] / e_ref + 0.25 * f["rms_tilt_rad"] / b_ref

    assert objective(38.01) == pytest.approx(1.25, rel=1e-12)
    assert 15.0 <= best["attach_radius_m"] <= 55.0
    assert best["objective"] <= min(objective(r) for r in np.linspace(15.0, 55.0, 9)) + 1e-9


def test_a_bound_where_no_equilibrium_stands_and_an_infeasible_limit_are_refused_with_their_numbers(capsys):
    """Issue 38 item 5: an upper bound at the tower radius (IPOPT met NaN) is refused before IPOPT by the
    rootfinder; a safety factor no radius meets is 'infeasible' with the allowed and the least tension; exit 2."""
    from arecibo_casadi.cli import main

    assert main(["optimise", "attachment", "--elements", "2", "--max-radius", "213"]) == 2
    err = capsys.readouterr().err.strip()
    assert "no static equilibrium at 213 m" in err and len(err.splitlines()) == 1, err
    assert main(["optimise", "attachment", "--elements", "2", "--safety-factor", "100"]) == 2
    err = capsys.readouterr().err
    assert "infeasible: safety factor 100 allows 4.644e+04 N" in err and "nan" not in err, err
