"""Wind runs: rest stays at rest, energy decays, integrators agree, the steady-wind average is the static
equilibrium, symmetry at 60 deg, seeds, failures with the time reached, input checks before any graph."""

import json

import numpy as np
import pytest

from arecibo_casadi import SteadyWind, original, solve_equilibrium
from arecibo_casadi.equilibrium import model_parameters
from arecibo_casadi.errors import ConfigError, IntegrationError
from arecibo_casadi.model.assemble import system_for
from arecibo_casadi.model.wind import Ramp, Turbulence, WindField
from arecibo_casadi.simulate import INDICATOR_METRICS, simulate

WIND10 = SteadyWind(speed_m_s=10.0)
POSITION = ["cm_x_m", "cm_y_m", "cm_z_m"]


@pytest.fixture(scope="module")
def eq0():
    return solve_equilibrium(original())


@pytest.fixture(scope="module")
def base_rk4(eq0):
    return simulate(original(), WIND10, 70.0, integrator="rk4", reference=eq0)


def test_rest_stays_at_rest(eq0):
    sim = simulate(original(), SteadyWind(), 70.0, integrator="rk4", reference=eq0)
    drift = np.abs(sim.states - eq0.state[:, None]).max()
    assert drift < 1e-9  # far below a millimetre
    assert sim.indicators.loc["error_in_fp_m", "peak"] < 1e-9


def test_released_perturbation_decays_energy_never_grows():
    """Exact tower tops (a conservative model), no wind: mechanical energy is non-increasing."""
    config = original().replace(tower_top_model="exact")
    eq = solve_equilibrium(config)
    x0 = eq.state.copy()
    lay = system_for(config).layout
    x0[lay.cm.start + 2] += 0.05  # 5 cm heave
    x0[lay.euler.start + 1] += 1e-4  # and a pitch
    sim = simulate(config, SteadyWind(), 30.0, integrator="cvodes-bdf", rtol=1e-10, atol=1e-12, x0=x0, reference=eq)
    energy = system_for(config).energy.map(sim.states.shape[1])
    ke, pe = (np.asarray(e).ravel() for e in energy(sim.states, model_parameters(config)))
    total = ke + pe
    scale = ke.max()
    assert np.all(np.diff(total) <= 1e-6 * scale)
    assert total[-1] < total[0] - 1e-3 * scale  # and it does decay


def test_cvodes_and_rk4_agree(base_rk4, eq0):
    tight = simulate(original(), WIND10, 70.0, integrator="cvodes-bdf", rtol=1e-10, atol=1e-13, reference=eq0)
    fine = simulate(original(), WIND10, 70.0, integrator="rk4", step_s=0.0025, reference=eq0)
    diff = np.abs(tight.frame[POSITION].to_numpy() - fine.frame[POSITION].to_numpy()).max()
    assert diff < 1e-8
    # the default RK4 step (just inside its stability limit) is within 1e-6 m of both
    assert np.abs(base_rk4.frame[POSITION].to_numpy() - fine.frame[POSITION].to_numpy()).max() < 1e-6


def test_radau5_frozen_jacobian_matches_the_reference(eq0):
    fine = simulate(original(), WIND10, 70.0, integrator="rk4", step_s=0.0025, reference=eq0)
    radau = simulate(original(), WIND10, 70.0, integrator="radau5", reference=eq0)
    assert radau.stats["step_s"] == pytest.approx(0.1)
    assert np.abs(radau.frame[POSITION].to_numpy() - fine.frame[POSITION].to_numpy()).max() < 1e-6
    assert radau.stats["n_jac_evals"] == 1 and radau.stats["jacobian_refreshes"] == 0


def test_radau5_survives_large_motion(eq0):
    """From the unstretched state (figure 3.2: metres of motion) the frozen Jacobian still converges."""
    from arecibo_casadi.simulate.settle import unstretched_state

    x0 = unstretched_state(original())
    radau = simulate(original(), SteadyWind(), 3.0, integrator="radau5", step_s=0.01, x0=x0, reference=eq0)
    tight = simulate(
        original(), SteadyWind(), 3.0, integrator="cvodes-bdf", rtol=1e-10, atol=1e-10, x0=x0, reference=eq0
    )
    assert np.abs(radau.frame[POSITION].to_numpy() - tight.frame[POSITION].to_numpy()).max() < 1e-6
    assert abs(radau.frame.cm_z_m.iloc[-1] - radau.frame.cm_z_m.iloc[0]) > 0.1  # it did move a lot


def test_late_average_equals_steady_equilibrium(eq0, base_rk4):
    static = solve_equilibrium(original(), WIND10, reference=eq0)
    # with the settle's damping (zero at rest) the run comes to the static state itself
    damped = simulate(original(), WIND10, 40.0, integrator="rk4", reference=eq0, extra_damping_per_s=0.5)
    late = damped.frame[damped.frame.time_s > 30.0]
    np.testing.assert_allclose(late[POSITION].mean().to_numpy(), static.cm_position_m, atol=1e-6)
    assert late.tilt_rad.mean() == pytest.approx(static.tilt_rad, rel=1e-3)
    # the thesis's 70 s average (lightly damped, still oscillating) is within 1 % of it
    assert base_rk4.indicators.loc["error_in_fp_m", "avg"] == pytest.approx(static.error_in_fp_m, rel=0.01)


def test_sixty_degrees_gives_equal_t1_t2_tensions(eq0):
    sim = simulate(original(), SteadyWind(speed_m_s=10.0, direction_deg=60.0), 20.0, integrator="rk4", reference=eq0)
    f = sim.frame
    np.testing.assert_allclose(f.first_element_tension_t1_n, f.first_element_tension_t2_n, rtol=1e-9)
    assert not np.allclose(f.first_element_tension_t1_n, f.first_element_tension_t3_n, rtol=1e-6)


def test_same_seed_same_run(eq0):
    def run(seed):
        field = WindField(mean=WIND10, turbulence=Turbulence(seed=seed, n_harmonics=40))
        return simulate(original(), field, 10.0, integrator="rk4", reference=eq0)

    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a.states, b.states)
    assert not np.allclose(a.states, c.states)
    # the gusts reach the platform: the vertical gusts (sigma_w = sigma_u, von Karman) move it out of the focal
    # plane far more than the steady wind's ramp does (measured 5.8 mm against 0.05 mm)
    steady = simulate(original(), WindField(mean=WIND10), 10.0, integrator="rk4", reference=eq0)
    assert a.indicators.loc["error_out_fp_m", "rms"] > 10 * steady.indicators.loc["error_out_fp_m", "rms"]
    assert a.indicators.loc["error_in_fp_m", "rms"] > steady.indicators.loc["error_in_fp_m", "rms"]


def test_chunked_run_equals_one_chunk(eq0):
    one = simulate(original(), WIND10, 10.0, integrator="rk4", chunk_s=10.0, reference=eq0)
    many = simulate(original(), WIND10, 10.0, integrator="rk4", chunk_s=1.5, reference=eq0)
    np.testing.assert_allclose(one.states, many.states, rtol=0, atol=1e-12)
    assert many.stats["n_chunks"] == 7


def test_scipy_baseline_agrees(eq0):
    ref = simulate(original(), WIND10, 3.0, integrator="cvodes-bdf", rtol=1e-10, atol=1e-13, reference=eq0)
    for name in ("scipy-radau", "scipy-dop853"):
        sim = simulate(original(), WIND10, 3.0, integrator=name, rtol=1e-8, atol=1e-11, reference=eq0)
        assert np.abs(sim.frame[POSITION].to_numpy() - ref.frame[POSITION].to_numpy()).max() < 1e-7
        assert sim.stats["n_rhs_evals"] > 0 and sim.stats["n_steps"] > 0


def test_indicators_follow_eq_6_8_to_6_10(base_rk4):
    f = base_rk4.frame[base_rk4.frame.time_s > 0]
    assert len(f) == 700
    x = f.error_out_fp_m.to_numpy()
    ind = base_rk4.indicators.loc["error_out_fp_m"]
    assert ind["avg"] == pytest.approx(x.mean())
    assert ind["rms"] == pytest.approx(np.sqrt(np.mean((x - x.mean()) ** 2)))
    assert abs(ind["peak"]) == pytest.approx(np.abs(x).max())
    # the thesis's metrics, then every cable group's force per real cable and utilisation, and the largest
    extra = set(base_rk4.indicators.index) - set(INDICATOR_METRICS)
    assert set(INDICATOR_METRICS) <= set(base_rk4.indicators.index)
    assert extra == {
        *(f"tension_per_real_cable_t{t}_main_n" for t in (1, 2, 3)),
        *(f"utilisation_t{t}_main" for t in (1, 2, 3)),
        "max_utilisation",
    }


def test_solver_statistics_are_reported(eq0):
    sim = simulate(original(), WIND10, 5.0, integrator="cvodes-bdf", reference=eq0)
    s = sim.stats
    assert s["n_steps"] > 0 and s["n_rhs_evals"] >= s["n_steps"] and s["n_jac_evals"] > 0
    assert s["wall_time_s"] > 0 and s["realtime_ratio"] == pytest.approx(s["wall_time_s"] / 5.0)


def test_rk4_above_its_stability_limit_raises_with_time_reached(eq0):
    with pytest.raises(IntegrationError) as info:
        simulate(original(), WIND10, 20.0, integrator="rk4", step_s=0.05, reference=eq0)
    assert 0.0 < info.value.time_reached_s < 20.0


def test_solver_failure_raises_with_time_reached_and_message(eq0):
    with pytest.raises(IntegrationError) as info:
        simulate(original(), WIND10, 5.0, integrator="cvodes-bdf", max_steps=3, chunk_s=1.0, reference=eq0)
    assert "CV_TOO_MUCH_WORK" in str(info.value)
    assert info.value.time_reached_s >= 0.0
    with pytest.raises(IntegrationError, match="max_steps"):
        simulate(original(), WIND10, 2.0, integrator="scipy-rk45", max_steps=10, reference=eq0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"duration_s": -1.0}, "duration_s"),
        ({"output_step_s": 0.3, "duration_s": 1.0}, "output_step_s"),
        ({"integrator": "euler"}, "integrator"),
        ({"integrator": "cvodes-bdf", "step_s": 0.01}, "step_s"),
        ({"integrator": "rk4", "rtol": 1e-6}, "rtol"),
        ({"integrator": "rk4", "step_s": 0.2}, "step_s"),
        ({"rtol": 2.0}, "rtol"),
        ({"integrator": "cvodes-bdf", "jit": True}, "jit"),
        ({"x0": np.zeros(3)}, "x0"),
        ({"extra_damping_per_s": -1.0}, "extra_damping_per_s"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    args = {"duration_s": 10.0, **kwargs}
    duration = args.pop("duration_s")
    with pytest.raises(ConfigError, match=field):
        simulate(original(), WIND10, duration, **args)


def test_save_and_plot(tmp_path, base_rk4):
    paths = base_rk4.save(tmp_path, "csv") + base_rk4.save(tmp_path / "pq", "parquet") + base_rk4.plot(tmp_path)
    for p in paths:
        assert p.stat().st_size > 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["provenance"]["config"]["name"] == "original" and "error_in_fp_m" in summary["indicators"]
    import pandas as pd

    back = pd.read_parquet(tmp_path / "pq" / "timeseries.parquet")
    np.testing.assert_allclose(back.cm_x_m, base_rk4.frame.cm_x_m)


def test_steady_wind_is_ramped_as_in_the_thesis(base_rk4):
    f = base_rk4.frame
    speed = np.hypot(f.wind_x_m_s, f.wind_y_m_s)
    assert speed[f.time_s <= 0.1].max() == 0.0 and speed[f.time_s >= 1.1].min() == pytest.approx(10.0)
    assert base_rk4.wind.ramp == Ramp()


def test_the_outputs_over_a_run_are_the_system_functions_at_each_sample(eq0):
    """The run's metrics come from :func:`outputs_over` (CasADi's buffer interface on the arrays' own memory,
    compiled where the run's integrator is): each sample's outputs are the one-sample outputs Function's at that
    sample, to the bit, with one parameter vector for every sample or one column per sample."""
    from arecibo_casadi.infra.jit import compiler
    from arecibo_casadi.model.assemble import build_system, structure_of
    from arecibo_casadi.simulate.metrics import outputs_over

    structure = structure_of(original())
    f = build_system(structure).outputs
    rng = np.random.default_rng(4)
    n = 37
    states = eq0.state[:, None] + 1e-2 * rng.normal(size=(eq0.state.size, n))
    wind = rng.normal(size=(3, n))
    p = np.asarray(model_parameters(original()), dtype=float)
    columns = p[:, None] * (1.0 + 1e-3 * rng.normal(size=(p.size, n)))
    for compiled in (False, True) if compiler() is not None else (False,):
        for par in (p, columns):
            got = outputs_over(structure, states, wind, par, compiled=compiled)
            for j in (0, 17, n - 1):
                one = f(x=states[:, j], w=wind[:, j], p=par if par.ndim == 1 else par[:, j])
                for name in f.name_out():
                    assert np.array_equal(got[name][:, j], np.asarray(one[name]).ravel()), (compiled, name, j)
    with pytest.raises(ValueError, match="p has"):
        outputs_over(structure, states, wind, p[:-1])
