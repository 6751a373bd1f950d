"""The integrator contract (simulate.integrators): Runner subclasses in one registry, results checked.

A hand-written RK4 registered through the contract runs through ``simulate`` and
matches the built-in RK4 (the contract is all ``simulate`` needs); the registry
refuses duplicates and non-runners; a runner that returns the wrong shape is an
IntegrationError, not a result; the jit-compiled RK4 step and Radau stage function
(loaded from the shared cache) give the uncompiled results.
"""

from __future__ import annotations

import numpy as np
import pytest

from arecibo_casadi import SteadyWind, original, simulate, solve_equilibrium
from arecibo_casadi.errors import IntegrationError
from arecibo_casadi.infra.jit import compiler
from arecibo_casadi.simulate.integrators import (
    INTEGRATORS,
    Backend,
    ChunkStats,
    Runner,
    register,
)

WIND = SteadyWind(speed_m_s=10.0)


class NumpyRk4(Runner):
    """Classic RK4 in numpy on the problem's right-hand side, 0.0125 s steps (a user's integrator)."""

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        self.k = int(round(dt_out / 0.0125))
        self.step_s = dt_out / self.k

    def _integrate(self, z0, P):
        f = self.problem.ode
        h, z, t = self.step_s, z0.copy(), 0.0
        out = np.empty((z0.size, self.n))
        for i in range(self.n):
            for _ in range(self.k):
                k1 = np.asarray(f(z, t, P)).ravel()
                k2 = np.asarray(f(z + 0.5 * h * k1, t + 0.5 * h, P)).ravel()
                k3 = np.asarray(f(z + 0.5 * h * k2, t + 0.5 * h, P)).ravel()
                k4 = np.asarray(f(z + h * k3, t + h, P)).ravel()
                z, t = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h
            out[:, i] = z
        steps = self.n * self.k
        return out, ChunkStats(n_steps=steps, n_rhs_evals=4 * steps, last_order=4, last_step_s=h)


class WrongShape(NumpyRk4):
    def _integrate(self, z0, P):
        out, stats = super()._integrate(z0, P)
        return out[:, :-1], stats


@pytest.fixture
def registered():
    """Register the test's backends for one test, and take them out again."""
    names = []

    def add(name, runner):
        names.append(name)
        return register(Backend(name, False, "a test's integrator", runner))

    yield add
    for name in names:
        INTEGRATORS.pop(name, None)


def test_every_registered_integrator_is_a_runner():
    for name, backend in INTEGRATORS.items():
        assert backend.name == name and issubclass(backend.runner, Runner), name
    with pytest.raises(ValueError, match="registered already"):
        register(INTEGRATORS["rk4"])
    with pytest.raises(TypeError, match="Runner subclass"):
        register(Backend("not-a-runner", False, "", object))
    assert "not-a-runner" not in INTEGRATORS


def test_a_registered_runner_runs_through_simulate_like_the_builtin(registered):
    """The contract is all simulate uses: a user's RK4 at the built-in's step gives its result (to round-off)."""
    registered("numpy-rk4", NumpyRk4)
    cfg = original()
    eq = solve_equilibrium(cfg)
    ours = simulate(cfg, WIND, 2.0, integrator="numpy-rk4", step_s=None, reference=eq, chunk_s=1.0)
    builtin = simulate(cfg, WIND, 2.0, integrator="rk4", step_s=0.0125, reference=eq, chunk_s=1.0)
    assert ours.stats["step_s"] == builtin.stats["step_s"] == 0.0125
    assert ours.stats["n_steps"] == builtin.stats["n_steps"] == 160
    assert np.max(np.abs(ours.states - builtin.states)) < 1e-10  # every state, m, rad, m/s, rad/s


def test_a_runner_that_returns_the_wrong_shape_is_an_error(registered):
    registered("wrong-shape", WrongShape)
    with pytest.raises(IntegrationError, match="shape"):
        simulate(original(), WIND, 1.0, integrator="wrong-shape")


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("integrator", ["rk4", "radau5"])
def test_jit_from_the_shared_cache_gives_the_uncompiled_result(integrator, tmp_path, monkeypatch):
    """The compiled RK4 step and Radau stage function (jit.compiled_function, a fresh cache) agree with CasADi's
    virtual machine to round-off over 5 s of the base case; the run's outputs are compiled once beside them."""
    from arecibo_casadi.simulate.metrics import mapped_outputs

    monkeypatch.setenv("ARECIBO_JIT_DIR", str(tmp_path / "jit"))
    mapped_outputs.cache_clear()  # this process's compiled outputs may come from another test's cache folder
    cfg = original()
    eq = solve_equilibrium(cfg)
    runs = [simulate(cfg, WIND, 5.0, integrator=integrator, reference=eq, jit=jit) for jit in (False, True)]
    libs = sorted(q.name for q in (tmp_path / "jit" / "compiled").glob("fn-*.so"))
    # the integrator's own function and the run's outputs (evaluated compiled where the integrator is)
    assert len(libs) == 2 and sum(name.startswith("fn-outputs-") for name in libs) == 1, libs
    cols = ["cm_x_m", "cm_y_m", "cm_z_m"]
    np.testing.assert_allclose(runs[0].frame[cols].to_numpy(), runs[1].frame[cols].to_numpy(), rtol=0, atol=1e-9)
    assert runs[0].stats["n_steps"] == runs[1].stats["n_steps"]
