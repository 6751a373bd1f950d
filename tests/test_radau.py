"""The Radau IIA solvers (issue 15) on textbook problems, apart from the Arecibo model.

The adaptive solver (``radau5-adaptive``, :class:`AdaptiveRadau`) takes any CasADi ODE f(x, t, p) and its
Jacobian: its error falls in proportion to the tolerance on Van der Pol (eps = 1e-3, stiff), it keeps Robertson's
conservation law and agrees with scipy's Radau, it is exact to its tolerance on a linear oscillator, its rejection and
Newton-failure paths are driven, and it runs the 20-element release the fixed-step radau5 cannot start.

Every textbook test runs both implementations: the Python reference and :class:`CompiledRadau` (its loop in C, the
``jit`` of radau5-adaptive), which must also take the very same steps as the reference.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arecibo_casadi.simulate.radau import A, AdaptiveRadau, C
from arecibo_casadi.simulate.radau_compiled import CompiledRadau, compiler

_needs_cc = pytest.mark.skipif(compiler() is None, reason="no C compiler")
SOLVERS = [AdaptiveRadau, pytest.param(CompiledRadau, marks=_needs_cc)]


def _functions(expr, x, t, p):
    return ca.Function("f", [x, t, p], [expr]), ca.Function("j", [x, t, p], [ca.jacobian(expr, x)])


def test_the_butcher_tableau_is_radau_iia_of_order_5():
    """B(5) and C(3): sum b_i c_i^(k-1) = 1/k for k <= 5, sum_j a_ij c_j^(k-1) = c_i^k / k for k <= 3 (a 1e-5
    change of any coefficient breaks one of them); stiffly accurate (b = the last row of A, c_3 = 1)."""
    b = A[2]
    for k in range(1, 6):
        assert np.sum(b * C ** (k - 1)) == pytest.approx(1.0 / k, abs=1e-13)
    for k in range(1, 4):
        assert A @ C ** (k - 1) == pytest.approx(C**k / k, abs=1e-13)
    assert C[2] == 1.0


def _vdp():
    x, t, p = ca.SX.sym("x", 2), ca.SX.sym("t"), ca.SX.sym("p")
    return _functions(ca.vertcat(x[1], ((1 - x[0] ** 2) * x[1] - x[0]) / p), x, t, p)


@functools.lru_cache(maxsize=1)
def _vdp_reference_cached(times: tuple) -> np.ndarray:
    # the right-hand side in NumPy, not through CasADi: independent of the graph under test, and 2.5 times faster
    # (scipy calls it 111,000 times at 1e-12); the two agree to 2e-13
    eps = 1e-3
    return solve_ivp(
        lambda tt, y: np.array([y[1], ((1 - y[0] ** 2) * y[1] - y[0]) / eps]),
        (0, 2),
        [2.0, 0.0],
        method="Radau",
        rtol=1e-12,
        atol=1e-12,
        t_eval=np.array(times),
        jac=lambda tt, y: np.array([[0.0, 1.0], [(-2 * y[0] * y[1] - 1) / eps, (1 - y[0] ** 2) / eps]]),
    ).y


def _vdp_reference(times) -> np.ndarray:
    """scipy's Radau at 1e-12 (computed once per process: it is the slowest part of the tests below)."""
    return _vdp_reference_cached(tuple(float(t) for t in times))


@pytest.mark.parametrize("solver_class", SOLVERS)
def test_van_der_pol_error_is_proportional_to_the_tolerance(solver_class):
    ode, jac = _vdp()
    times = np.linspace(0.2, 2.0, 10)
    ref = _vdp_reference(times)
    errors, stats = [], []
    for tol in (1e-4, 1e-6, 1e-8):
        solver = solver_class(ode, jac, 1e-3, rtol=tol, atol=tol)
        errors.append(np.max(np.abs(solver.integrate(np.array([2.0, 0.0]), 0.0, times) - ref)))
        stats.append(solver.stats)
        assert 0.05 * tol < errors[-1] < 20 * tol, (tol, errors[-1])
    assert errors[0] / errors[1] > 30 and errors[1] / errors[2] > 30
    assert stats[0]["n_rejected"] > 0 and stats[0]["n_newton_failures"] > 0  # both recovery paths were taken
    assert stats[2]["n_jac"] < stats[2]["n_accepted"]  # the Jacobian is kept across steps


@pytest.mark.parametrize("solver_class", SOLVERS)
def test_robertson_keeps_its_conservation_law_and_agrees_with_scipy(solver_class):
    x, t, p = ca.SX.sym("x", 3), ca.SX.sym("t"), ca.SX.sym("p", 3)
    k1, k2, k3 = p[0], p[1], p[2]
    f = ca.vertcat(-k1 * x[0] + k3 * x[1] * x[2], k1 * x[0] - k3 * x[1] * x[2] - k2 * x[1] ** 2, k2 * x[1] ** 2)
    ode, jac = _functions(f, x, t, p)
    k = np.array([0.04, 3e7, 1e4])
    times = np.array([1e-3, 1e-1, 1.0, 10.0, 100.0])
    solver = solver_class(ode, jac, k, rtol=1e-8, atol=1e-12)
    ours = solver.integrate(np.array([1.0, 0.0, 0.0]), 0.0, times)
    ref = solve_ivp(
        lambda tt, y: np.asarray(ode(y, tt, k)).ravel(),
        (0, 100),
        [1.0, 0.0, 0.0],
        method="Radau",
        rtol=1e-12,
        atol=1e-16,
        t_eval=times,
        jac=lambda tt, y: np.asarray(jac(y, tt, k)),
    ).y
    assert np.max(np.abs(ours.sum(axis=0) - 1.0)) < 1e-10
    assert np.max(np.abs(ours - ref) / (1e-10 + np.abs(ref))) < 1e-5


@pytest.mark.parametrize("solver_class", SOLVERS)
def test_a_linear_oscillator_is_exact_to_the_tolerance(solver_class):
    x, t, p = ca.SX.sym("x", 2), ca.SX.sym("t"), ca.SX.sym("p")
    ode, jac = _functions(ca.vertcat(x[1], -(p**2) * x[0]), x, t, p)
    w = 2 * np.pi * 0.4
    times = np.linspace(0.5, 20.0, 40)
    solver = solver_class(ode, jac, w, rtol=1e-8, atol=1e-10)
    ours = solver.integrate(np.array([1.0, 0.0]), 0.0, times)
    assert np.max(np.abs(ours[0] - np.cos(w * times))) < 2e-7


def test_the_20_element_release_runs_where_the_fixed_step_radau_cannot_start():
    from arecibo_casadi import original, simulate, solve_equilibrium
    from arecibo_casadi.errors import IntegrationError
    from arecibo_casadi.model.wind import CALM

    cfg = original().replace(n_elements=20)
    eq = solve_equilibrium(cfg)
    nq = eq.q.size
    x0 = eq.state.copy()
    x0[nq - 6] += 0.05
    x0[nq - 4] += 0.10
    x0[nq - 2] += 2e-4
    ref = simulate(cfg, CALM, 1.0, integrator="cvodes-bdf", rtol=1e-10, atol=1e-12, x0=x0, reference=eq)
    run = simulate(cfg, CALM, 1.0, integrator="radau5-adaptive", x0=x0, reference=eq)
    assert np.max(np.abs(run.states[nq - 6 : nq - 3] - ref.states[nq - 6 : nq - 3])) < 1e-6
    assert run.stats["n_error_test_failures"] >= 0 and run.stats["n_steps"] > 0
    with pytest.raises(IntegrationError):
        simulate(cfg, CALM, 1.0, integrator="radau5", x0=x0, reference=eq)


# --------------------------------------------------------------------------- the compiled loop (radau5_kernel.c)


@_needs_cc
@pytest.mark.parametrize("keep_step", [(1.0, 1.2), (0.8, 1.5)])
def test_the_compiled_loop_takes_the_steps_of_the_python_reference(keep_step):
    """Same decisions step by step (every counter equal), same states to round-off, on Van der Pol (stiff, with
    rejections and Newton failures) at two step-keeping windows, in two chunks (the state carried between)."""
    ode, jac = _vdp()
    runs = []
    for cls in (AdaptiveRadau, CompiledRadau):
        solver = cls(ode, jac, 1e-3, rtol=1e-4, atol=1e-4, keep_step=keep_step)
        first = solver.integrate(np.array([2.0, 0.0]), 0.0, np.linspace(0.1, 1.0, 10))
        solver.set_parameters(1e-3)
        second = solver.integrate(first[:, -1], 1.0, np.linspace(1.1, 2.0, 10))
        runs.append((np.hstack([first, second]), dict(solver.stats), solver.h))
    (x_py, stats_py, h_py), (x_c, stats_c, h_c) = runs
    assert stats_c == stats_py
    assert stats_py["n_rejected"] > 0 and stats_py["n_newton_failures"] > 0
    assert np.max(np.abs(x_c - x_py)) < 1e-9
    assert h_c == pytest.approx(h_py, rel=1e-6)  # err^(1/4) of solves equal to round-off


@_needs_cc
def test_the_compiled_loop_refines_the_error_estimate_after_a_rejection_as_the_reference_does(monkeypatch):
    """A stiff relaxation toward a forcing that jumps at t = 1: a step across the jump is rejected, and the retry's
    first error estimate is again above one, so the estimate is refined (radau5.f's second estimate after a
    rejection). The path is counted in the Python reference and the compiled loop must take it as often (the
    refinement costs one RHS evaluation, so n_rhs tells)."""
    from arecibo_casadi.simulate import radau as R

    y, t, k = ca.SX.sym("y", 1), ca.SX.sym("t"), ca.SX.sym("k")
    ode, jac = _functions(-k * (y - ca.if_else(t > 1.0, 1.0, 0.0)) + ca.cos(t), y, t, k)
    refined_after_rejection = []
    error = R.AdaptiveRadau._error

    def counting(self, x, tt, h, Z, scale, f0, refine):
        first = float(np.sqrt(np.mean((self.lu_real.solve(f0 + (R.DD @ Z) / h) / scale) ** 2)))
        if refine and first >= 1.0 and self.stats["n_accepted"] > 0:
            refined_after_rejection.append(tt)
        return error(self, x, tt, h, Z, scale, f0, refine)

    monkeypatch.setattr(R.AdaptiveRadau, "_error", counting)
    stats = []
    for cls in (R.AdaptiveRadau, CompiledRadau):
        solver = cls(ode, jac, 100.0, rtol=1e-4, atol=1e-4)
        solver.integrate(np.array([0.0]), 0.0, np.linspace(0.2, 3.0, 15))
        stats.append(dict(solver.stats))
    assert len(refined_after_rejection) >= 5  # the path is driven (12 times when written)
    assert stats[1] == stats[0]


def _apply_operation_lists(pattern: dict, M: np.ndarray) -> np.ndarray:
    """The kernel's factorisation and solves, in numpy from the same operation lists: M^-1 (dense, for the test)."""
    n = M.shape[0]
    perm, rowptr, col, diag = pattern["perm"], pattern["rowptr"], pattern["col"], pattern["diag"]
    a = np.zeros(len(col), dtype=M.dtype)
    for i in range(n):
        for q in range(rowptr[i], rowptr[i + 1]):
            a[q] = M[perm[i], perm[col[q]]]
    er, ik, kk, start = pattern["elim_row"], pattern["elim_ik"], pattern["elim_kk"], pattern["elim_start"]
    for i in range(n):
        for e in range(er[i], er[i + 1]):
            a[ik[e]] *= a[kk[e]]
            for u in range(start[e], start[e + 1]):
                a[pattern["upd_dst"][u]] -= a[ik[e]] * a[pattern["upd_src"][u]]
        a[diag[i]] = 1.0 / a[diag[i]]
    inv = np.zeros_like(M)
    for b_index in range(n):
        b = np.zeros(n, dtype=M.dtype)
        b[b_index] = 1.0
        y = np.zeros(n, dtype=M.dtype)
        for i in range(n):
            y[i] = b[perm[i]] - sum(a[q] * y[col[q]] for q in range(rowptr[i], diag[i]))
        for i in reversed(range(n)):
            y[i] = (y[i] - sum(a[q] * y[col[q]] for q in range(diag[i] + 1, rowptr[i + 1]))) * a[diag[i]]
        inv[perm, b_index] = y
    return inv


@pytest.mark.parametrize("shift", [0.7, 3.6 + 3.5j])
def test_the_symbolic_factorisation_inverts_a_chain_matrix(shift):
    """LU without pivoting on the filled pattern, in the minimum-degree order: M^-1 M = I for s I - J of a
    two-chain lumped-mass structure with a shared end mass (the Arecibo pattern in small), real and complex s."""
    from arecibo_casadi.simulate.radau_compiled import symbolic_lu

    rng = np.random.default_rng(3)
    n_nodes = 9  # two chains of 4 nodes and their shared end node; state (positions, velocities)
    edges = [(i, i + 1) for i in range(3)] + [(4 + i, 5 + i) for i in range(3)] + [(3, 8), (7, 8)]
    K = np.zeros((n_nodes, n_nodes))
    for i, j in edges:
        k = rng.uniform(1.0, 5.0)
        K[i, i] -= k
        K[j, j] -= k
        K[i, j] += k
        K[j, i] += k
    K -= np.diag(rng.uniform(0.5, 1.0, n_nodes))  # anchored
    J = np.block([[np.zeros((n_nodes, n_nodes)), np.eye(n_nodes)], [K, 0.05 * K]])
    rows, cols = np.nonzero(J)
    pattern = symbolic_lu(2 * n_nodes, rows, cols)
    M = shift * np.eye(2 * n_nodes) - J.astype(complex if isinstance(shift, complex) else float)
    assert np.max(np.abs(_apply_operation_lists(pattern, M) @ M - np.eye(2 * n_nodes))) < 1e-12
    assert len(pattern["col"]) < (2 * n_nodes) ** 2  # sparse: the fill stays below the dense count


@_needs_cc
def test_compiled_kernels_are_cached_on_disk_outside_the_working_tree(tmp_path, monkeypatch):
    """The first use compiles into $ARECIBO_JIT_DIR/compiled; another process's solver (a new Kernel) loads that
    file without compiling; the current folder stays empty."""
    from arecibo_casadi.simulate.radau_compiled import Kernel

    monkeypatch.setenv("ARECIBO_JIT_DIR", str(tmp_path / "jit"))
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    x, t, p = ca.SX.sym("x", 2), ca.SX.sym("t"), ca.SX.sym("p")
    ode, _ = _functions(ca.vertcat(x[1], -p * x[0] + 0.25 * t), x, t, p)  # a right-hand side no other test uses
    first = Kernel(ode)
    assert not first.cached and first.compile_s > 0
    assert first.path.parent == tmp_path / "jit" / "compiled" and first.path.exists()
    second = Kernel(ode)
    assert second.cached and second.compile_s == 0.0 and second.path == first.path
    assert list(work.iterdir()) == []
    assert [q.name for q in first.path.parent.iterdir()] == [first.path.name]  # no build folder left


def test_hairers_radau5_and_ours_agree_on_the_base_case():
    """assimulo's RADAU5 (the C translation of radau5.f, the assimulo extra) and radau5-adaptive, compiled and not,
    on 10 s of the base case: the platform within 1e-7 m of an independent tight CVODES run, each."""
    pytest.importorskip("assimulo")
    from arecibo_casadi import SteadyWind, original, simulate, solve_equilibrium

    cfg = original()
    eq = solve_equilibrium(cfg)
    wind = SteadyWind(speed_m_s=10.0)
    ref = simulate(cfg, wind, 10.0, integrator="cvodes-bdf", rtol=1e-10, atol=1e-12, reference=eq)
    position = ["cm_x_m", "cm_y_m", "cm_z_m"]
    runs = {"assimulo-radau5": {}, "radau5-adaptive": {}}
    if compiler() is not None:
        runs["radau5-adaptive jit"] = {"jit": True}
    for label, extra in runs.items():
        sim = simulate(cfg, wind, 10.0, integrator=label.split()[0], rtol=1e-7, atol=1e-10, reference=eq, **extra)
        err = np.max(np.abs(sim.frame[position].to_numpy() - ref.frame[position].to_numpy()))
        assert err < 1e-7, (label, err)
        assert sim.stats["n_steps"] > 0 and sim.stats["n_lin_setups"] > 0


@_needs_cc
def test_the_compiled_loop_runs_the_model_in_chunks_as_the_python_one_does():
    """``radau5-adaptive`` with and without jit through ``simulate`` (three chunks, a wind ramp): the same
    counts to 3 % and the same motion to 1e-7. Not bit for bit: the generated C and CasADi's virtual machine round
    the forces differently, and a step decision near its threshold can flip (383 steps against 382 here)."""
    from arecibo_casadi import SteadyWind, original, simulate, solve_equilibrium

    cfg = original()
    eq = solve_equilibrium(cfg)
    kw = {"integrator": "radau5-adaptive", "rtol": 1e-5, "atol": 1e-8, "reference": eq, "chunk_s": 4.0}
    py = simulate(cfg, SteadyWind(speed_m_s=10.0), 10.0, **kw)
    c = simulate(cfg, SteadyWind(speed_m_s=10.0), 10.0, jit=True, **kw)
    # the factorisations follow the step-size changes that leave the keep window [0.8, 1.5], a count that the
    # rounding moves more than the steps (112 against 116 here, with the Jacobian kept at JAC_RATE 0.1)
    for key, rel in (("n_steps", 0.03), ("n_rhs_evals", 0.03), ("n_lin_setups", 0.06)):
        assert c.stats[key] == pytest.approx(py.stats[key], rel=rel), (key, c.stats[key], py.stats[key])
    assert np.max(np.abs(c.states - py.states)) < 1e-7


# --------------------------------------------------------------------------- kinks (a gust series' samples)

KINK_STEP = 0.05  # s: the spacing of a gust series' samples at 2 Hz (Turbulence.sample_step_s)


@pytest.mark.parametrize("seed", range(5))
def test_to_kink_never_crosses_a_kink_and_splits_the_gap_into_equal_steps(seed):
    from arecibo_casadi.simulate.radau import to_kink

    rng = np.random.default_rng(seed)
    first = rng.uniform(-1.0, 1.0)
    for _ in range(200):
        t, h = rng.uniform(0.0, 10.0), rng.uniform(1e-4, 0.2)
        s = to_kink(t, h, (first, KINK_STEP))
        nxt = first + (np.floor((t - first) / KINK_STEP + 1e-9) + 1) * KINK_STEP
        gap = nxt - t
        assert 0 < s <= h * (1 + 1e-12)
        assert gap / s == pytest.approx(round(gap / s), abs=1e-9)  # whole steps to the kink, none across it
        assert round(gap / s) == int(np.ceil(gap / h - 1e-9))  # as many as clipping at the kink would take
    assert to_kink(0.3, 0.07, None) == 0.07
    # the step of the LU in hand is kept where it divides the gap and the split is within the keep window of it
    assert to_kink(0.0, 0.03, (0.0, KINK_STEP), keep=0.025, keep_step=(0.8, 1.5)) == 0.025
    assert to_kink(0.0, 0.03, (0.0, KINK_STEP), keep=0.0125, keep_step=(0.8, 1.5)) == 0.025  # 2 x: not kept
    # (the first is also the plain split: these two tell the rule apart, the window alone deciding)
    assert to_kink(0.0, 0.03, (0.0, KINK_STEP), keep=0.0125, keep_step=(0.8, 2.5)) == 0.0125  # kept
    assert to_kink(0.0, 0.03, (0.0, KINK_STEP), keep=0.02, keep_step=(0.8, 2.5)) == 0.025  # 0.02 does not divide


def _kinked_oscillator():
    """x'' + 2 zeta w x' + w^2 x = u(t), u through random samples every KINK_STEP, linearly (as a gust series):
    (ode, jac, p, samples' first time, numpy right-hand side)."""
    n = 41
    values = np.random.default_rng(7).normal(size=n)
    w, zeta = 2 * np.pi, 0.02
    x, t, p = ca.SX.sym("x", 2), ca.SX.sym("t"), ca.SX.sym("p", n)
    u = ca.interpolant("u", "linear", [list(range(n))], 1)(t / KINK_STEP, p)
    ode, jac = _functions(ca.vertcat(x[1], u - 2 * zeta * w * x[1] - w**2 * x[0]), x, t, p)
    grid = KINK_STEP * np.arange(n)

    def f(tt, y):
        return np.array([y[1], np.interp(tt, grid, values) - 2 * zeta * w * y[1] - w**2 * y[0]])

    return ode, jac, values, f


def _kinked_reference(f, times):
    """scipy's DOP853 at 1e-12, restarted at every sample: smooth on each piece, so exact to its tolerance."""
    y, t0, out = np.zeros(2), 0.0, []
    for t1 in times:
        for a in np.arange(t0, t1 - 1e-12, KINK_STEP):
            y = solve_ivp(f, (a, min(a + KINK_STEP, t1)), y, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        out.append(y)
        t0 = t1
    return np.array(out).T


@pytest.mark.parametrize("solver_class", SOLVERS)
def test_a_kinked_forcing_is_integrated_to_its_tolerance_without_rejections_when_the_kinks_are_known(solver_class):
    """A step across a kink sees an error of order h^2: without the kinks the controller rejects steps and still
    misses its tolerance; told the kinks, no step crosses one (radau.to_kink)."""
    ode, jac, values, f = _kinked_oscillator()
    times = np.arange(0.5, 2.0 + 1e-9, 0.5)
    ref = _kinked_reference(f, times)
    runs = {}
    for known in (True, False):
        solver = solver_class(ode, jac, values, rtol=1e-6, atol=1e-9)
        solver.kinks = (0.0, KINK_STEP) if known else None
        runs[known] = (solver.integrate(np.zeros(2), 0.0, times), dict(solver.stats))
    scale = np.max(np.abs(ref), axis=1, keepdims=True)
    error = {k: float(np.max(np.abs(x - ref) / scale)) for k, (x, _) in runs.items()}
    # measured (Python reference; compiled): 1.5e-9 both; 2.0e-5 and 2.5e-6 without the kinks
    assert error[True] < 1e-7 < error[False]
    with_kinks, without = runs[True][1], runs[False][1]
    assert with_kinks["n_rejected"] < 0.05 * with_kinks["n_steps"]  # 7 of 235 (the start and the growth)
    assert without["n_rejected"] > 0.25 * without["n_steps"]  # 257 of 663; 271 of 685


@_needs_cc
def test_the_compiled_loop_takes_the_python_references_steps_between_kinks():
    ode, jac, values, _ = _kinked_oscillator()
    runs = []
    for cls in (AdaptiveRadau, CompiledRadau):
        solver = cls(ode, jac, values, rtol=1e-6, atol=1e-9, keep_step=(0.8, 1.5))
        solver.kinks = (0.0, KINK_STEP)
        runs.append((solver.integrate(np.zeros(2), 0.0, np.linspace(0.1, 2.0, 20)), dict(solver.stats)))
    assert runs[0][1] == runs[1][1]
    assert np.max(np.abs(runs[0][0] - runs[1][0])) < 1e-12
