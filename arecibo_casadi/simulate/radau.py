"""Radau IIA (order 5, L-stable), the implicit method this system wants: with fixed steps and a frozen Jacobian
(:class:`FrozenRadau`, integrator ``radau5``), and with error control, the RADAU5 scheme (:class:`AdaptiveRadau`,
``radau5-adaptive``; its loop in C in :mod:`.radau_compiled`).

Why: the cable chains add axial modes up to 2 c / l_e (30 Hz at 5 elements, 260
Hz at 40) that barely move the platform. Explicit methods must resolve them for
stability (RK4: h <= 2.83 / |lambda|max), BDF error control resolves them for
accuracy, and BDF above order 2 is not stable near the imaginary axis where
they sit. Radau IIA is L-stable, so it damps the unresolved cable modes, and
fifth order, so the platform modes (0.17-0.7 Hz) are accurate at steps of a few
hundredths of a second (scipy's Radau, which uses the same scheme, took about
a thousand steps for the 70 s base case at every discretisation).

What makes it cheap here: the motion is millimetres on a 150 m structure, so
the Jacobian barely changes along a run. We evaluate it once (CasADi, exact,
sparse), factorise the two matrices of Hairer's transformed Newton iteration
(``gamma/h I - J`` real and ``(alpha + i beta)/h I - J`` complex, scipy
SuperLU) once per run, and solve the stage equations by simplified Newton. If
Newton does not converge, the Jacobian is refreshed at the current state and
refactorised; if it still fails the run stops with an IntegrationError.
The three stage right-hand sides are one CasADi call per iteration (``map``).

Reference: E. Hairer, G. Wanner, Solving Ordinary Differential Equations II,
section IV.8 (the RADAU5 code's transformation and simplified Newton).
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

_S6 = math.sqrt(6.0)
#: Butcher tableau of Radau IIA, 3 stages
C = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
A = np.array(
    [
        [(88.0 - 7.0 * _S6) / 360.0, (296.0 - 169.0 * _S6) / 1800.0, (-2.0 + 3.0 * _S6) / 225.0],
        [(296.0 + 169.0 * _S6) / 1800.0, (88.0 + 7.0 * _S6) / 360.0, (-2.0 - 3.0 * _S6) / 225.0],
        [(16.0 - _S6) / 36.0, (16.0 + _S6) / 36.0, 1.0 / 9.0],
    ]
)
A_INV = np.linalg.inv(A)
_lam, _T = np.linalg.eig(A_INV)
_order = np.argsort(np.abs(_lam.imag))  # the real eigenvalue first, then the complex pair
_lam, _T = _lam[_order], _T[:, _order]
if _lam[1].imag < 0:  # keep alpha + i beta (beta > 0) second
    _lam[[1, 2]], _T[:, [1, 2]] = _lam[[2, 1]], _T[:, [2, 1]]
GAMMA = float(_lam[0].real)
ALPHA_BETA = complex(_lam[1])
T = _T
T_INV = np.linalg.inv(_T)


def _extrapolation_weights() -> np.ndarray:
    """E with u(1 + c_i) = sum_j E_ij Z_j for the collocation polynomial through (0, 0) and (c_j, Z_j).

    The next step's stage increments are then guessed as E Z - Z_3 (Hairer's RADAU5 predictor).
    """
    nodes = np.concatenate([[0.0], C])
    E = np.zeros((3, 3))
    for i, s in enumerate(1.0 + C):
        for j in range(1, 4):
            others = [m for m in range(4) if m != j]
            E[i, j - 1] = np.prod([(s - nodes[m]) / (nodes[j] - nodes[m]) for m in others])
    return E


EXTRAPOLATE = _extrapolation_weights()


@functools.lru_cache(maxsize=32)
def stage_map(shape, jit: bool = False) -> ca.Function:
    """The right-hand side at the three stages in one call (built, and with ``jit`` compiled, once per shape).

    Compiled at -O1: at 40 elements it takes 5 s and cuts a call from 0.71 to 0.42 ms; -O2 took 36 s for
    0.49 ms (measured on this 2-core machine).
    """
    from arecibo_casadi.simulate.problem import build_problem

    prob = build_problem(shape)
    if not jit:
        return prob.ode.map(3)
    from arecibo_casadi.infra.jit import compiled_function

    # compiled once per graph into the shared cache (jit.compiled_function), loaded by later runs and processes
    return compiled_function(ca.Function("ode_jit", [prob.z, prob.t, prob.P], [prob.ode_expr]), "-O1").map(3)


class FrozenRadau:
    """One run's integrator state: the factorisations and the last stage increments (the next guess)."""

    def __init__(
        self, problem, P: np.ndarray, h: float, newton_tol: float = 1e-7, max_newton: int = 8, jit: bool = False
    ):
        self.problem = problem
        self.P = P
        self.h = h
        self.tol = newton_tol
        self.max_newton = max_newton
        self.stages = stage_map(problem.shape, jit)
        self.n_rhs = 0
        self.n_jac = 0
        self.n_lu = 0
        self.n_newton = 0
        self.n_refresh = 0
        self.Z = None
        self.jit = jit
        self._child = None
        self.set_parameters(P)

    def set_parameters(self, P: np.ndarray) -> None:
        """Parameters of the next chunk (its time offset); converted to a DM once, not at every call."""
        self.P = P
        self._P_dm = ca.DM(P)

    def counters(self) -> tuple[int, int, int, int, int]:
        """(RHS evaluations, Jacobians, LU factorisations, Newton iterations, refreshes), substep solvers included."""
        own = (self.n_rhs, self.n_jac, self.n_lu, self.n_newton, self.n_refresh)
        if self._child is None:
            return own
        return tuple(a + b for a, b in zip(own, self._child.counters(), strict=True))

    def factorise(self, z: np.ndarray, t: float) -> None:
        jac = self.problem.jac(z, t, self.P)
        self.n_jac += 1
        import scipy.sparse.linalg  # here, not at the top: the compiled loop never needs scipy

        j = scipy.sparse.csc_matrix(jac.sparse())
        eye = scipy.sparse.identity(j.shape[0], format="csc")
        self.lu_real = scipy.sparse.linalg.splu((GAMMA / self.h) * eye - j)
        self.lu_cplx = scipy.sparse.linalg.splu(((ALPHA_BETA / self.h) * eye - j).astype(complex))
        self.n_lu += 2

    def _newton(self, z: np.ndarray, t: float, Z: np.ndarray):
        """Simplified Newton on the stage increments Z (3, nx).

        Converged when the increment is below 1e-11 plus ``tol`` times the size of the motion, or when it has
        stalled (it stopped halving) below 1e-9: the round-off of the forces (tensions of 1e7 N differenced
        into accelerations) floors the residual, at rest most of all.
        """
        h = self.h
        times = t + C * h
        size = max(np.max(np.abs(z)), np.max(np.abs(Z)))
        previous = math.inf
        for it in range(1, self.max_newton + 1):
            F = np.asarray(self.stages((z[:, None] + Z.T), times[None, :], self._P_dm)).T  # (3, nx)
            self.n_rhs += 3
            residual = (A_INV @ Z) / h - F
            rw = -(T_INV @ residual)
            dw0 = self.lu_real.solve(rw[0].real)
            dw1 = self.lu_cplx.solve(rw[1])
            dZ = np.real(T @ np.vstack([dw0, dw1, np.conj(dw1)]))
            Z = Z + dZ
            self.n_newton += 1
            if not np.all(np.isfinite(Z)):
                return None, it
            d = float(np.max(np.abs(dZ)))
            if d <= 1e-11 + self.tol * size or (it >= 2 and d > 0.5 * previous and d <= 1e-9 * (1.0 + size)):
                return Z, it
            previous = d
        return None, self.max_newton

    def step(self, z: np.ndarray, t: float, depth: int = 0) -> np.ndarray | None:
        """One step of size h from (t, z); returns z(t + h), or None if even the substeps fail.

        If simplified Newton fails with the frozen Jacobian, the Jacobian is refreshed here; if it still fails
        (an impulsive start, an element going slack), the step is split into two halves with their own
        factorisation, down to h / 16.
        """
        guess = (EXTRAPOLATE @ self.Z - self.Z[2]) if self.Z is not None else np.zeros((3, len(z)))
        Z, _ = self._newton(z, t, guess)
        if Z is None:
            self.n_refresh += 1
            self.factorise(z, t)
            Z, _ = self._newton(z, t, np.zeros((3, len(z))))
        if Z is None:
            if depth >= 4:
                return None
            half = self._half(z, t)
            mid = half.step(z, t, depth + 1)
            end = None if mid is None else half.step(mid, t + 0.5 * self.h, depth + 1)
            self.Z = None  # the next full step starts from a zero guess
            return end
        self.Z = Z
        return z + Z[2]  # stiffly accurate: the last stage is the step's end (c3 = 1)

    def _half(self, z: np.ndarray, t: float) -> FrozenRadau:
        """A solver for h / 2 on the same problem (built and factorised once, at its first use)."""
        if self._child is None:
            self._child = FrozenRadau(self.problem, self.P, 0.5 * self.h, self.tol, self.max_newton, self.jit)
            self._child.factorise(z, t)
        child = self._child
        child.set_parameters(self.P)
        return child


# --------------------------------------------------------------------------- adaptive (RADAU5 of Hairer and Wanner)

#: error-estimate weights of RADAU5 (Hairer and Wanner II, IV.8, eq. 8.19; radau5.f DD1-DD3)
DD = np.array([-(13.0 + 7.0 * _S6) / 3.0, (-13.0 + 7.0 * _S6) / 3.0, -1.0 / 3.0])


def _dense_weights(theta: np.ndarray) -> np.ndarray:
    """L (len(theta), 3): z(t + theta h) = z(t) + L @ Z, the collocation polynomial through (0, 0), (c_j, Z_j)."""
    nodes = np.concatenate([[0.0], C])
    out = np.zeros((len(theta), 3))
    for j in range(1, 4):
        others = [m for m in range(4) if m != j]
        out[:, j - 1] = np.prod([(theta - nodes[m]) / (nodes[j] - nodes[m]) for m in others], axis=0)
    return out


def to_kink(
    t: float, h: float, kinks: tuple[float, float] | None, keep: float = 0.0, keep_step: tuple = (0.0, 0.0)
) -> float:
    """The step ``h`` (s) from ``t``, shortened so that it crosses no kink of the right-hand side: ``kinks`` =
    (first, spacing) s, the times where the derivative of the forcing jumps (the samples of a gust series, which
    the model interpolates linearly), None for none. The gap to the next kink is split into equal steps no longer
    than ``h`` (as many steps as clipping at the kink would take). ``keep`` (> 0: the step of the LU factors in
    hand) is taken instead where it also splits the gap, is no longer than ``h`` and the split lies within
    ``keep_step`` of it, so that the factors are kept. A step across a kink has a local error of order h^2 (the
    slope's jump) instead of h^6 and would mostly be rejected: Hairer, Norsett and Wanner, Solving ODEs I, II.6
    (integrate up to a discontinuity, then restart). The same arithmetic as radau5_kernel.c's to_kink."""
    if kinks is None or not kinks[1] > 0.0:
        return h
    first, spacing = kinks
    gap = first + (math.floor((t - first) / spacing + 1e-9) + 1.0) * spacing - t
    split = gap / math.ceil(gap / h - 1e-9)
    if keep > 0.0 and keep <= h * (1.0 + 1e-12) and keep_step[0] * keep <= split <= keep_step[1] * keep:
        parts = gap / keep
        if abs(parts - math.floor(parts + 0.5)) <= 1e-9 * parts:
            return keep
    return split


class AdaptiveRadau:
    """Radau IIA of order 5 with error control, for any ODE x' = f(x, t, p) given as CasADi Functions.

    The RADAU5 scheme of Hairer and Wanner (Solving ODEs II, IV.8): simplified Newton on the transformed stage
    equations with one real and one complex LU; the embedded error estimate
    err = (gamma / h I - J)^-1 (f(t, x) + sum_i DD_i Z_i / h), refined once by a second solve at x + err after a
    rejection or at the first step; the step-size controller h_new = h min(4, max(0.2, 0.9 (2 k + 1) / (2 k + n)
    err^(-1/4))) with k the allowed and n the used Newton iterations; a rejected step is redone at h_new. The
    Jacobian is kept while Newton converges fast (rate below ``jac_rate``) and refreshed otherwise; the LU factors
    are kept while h changes by less than 20 % (the step is then not changed). Output at given times comes from
    the collocation polynomial (dense output of order 3, the scheme's own).

    ``ode(x, t, p)`` and ``jac(x, t, p)`` are CasADi Functions (``jac`` may be sparse); tolerances act per
    component as atol + rtol |x|, in the RMS norm.
    """

    MAX_NEWTON = 7
    #: an accepted step keeps h (and so the LU factors) while h_new / h is in this range (radau5.f's QUOT1,
    #: QUOT2; Hairer's 1.0, 1.2 is for small systems, 0.99, 2.0 "for large full systems")
    KEEP_STEP = (1.0, 1.2)

    def __init__(
        self,
        ode: ca.Function,
        jac: ca.Function,
        p,
        *,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        h0: float | None = None,
        max_steps: int = 1_000_000,
        h_max: float = math.inf,
        jac_rate: float = 1e-3,
        keep_step: tuple[float, float] = KEEP_STEP,
    ):
        self.ode = ode
        self.stages = ode.map(3)
        self.jac = jac
        self.p = ca.DM(np.asarray(p, dtype=float))
        self.rtol, self.atol = float(rtol), float(atol)
        self.h = h0
        self.h_max = h_max
        self.max_steps = max_steps
        self.jac_rate = jac_rate
        self.keep_step = keep_step
        # Newton's stopping tolerance (radau5.f: FNEWT)
        self.newton_tol = max(10 * np.finfo(float).eps / self.rtol, min(0.03, self.rtol**0.5))
        self.stats = {
            "n_steps": 0,
            "n_accepted": 0,
            "n_rejected": 0,
            "n_rhs": 0,
            "n_jac": 0,
            "n_lu": 0,
            "n_newton": 0,
            "n_newton_failures": 0,
        }
        self._J = None
        self._lu_h = None
        self._jac_fresh = False
        self.Z = None
        #: (first, spacing) s of the right-hand side's kinks in the integration's time, or None (:func:`to_kink`)
        self.kinks = None

    def set_parameters(self, p) -> None:
        """Parameters of the next chunk. The Jacobian is kept: it is only simplified Newton's matrix, and slow
        convergence refreshes it (a chunk of a run changes no more than its time offset)."""
        self.p = ca.DM(np.asarray(p, dtype=float))

    def _f(self, x, t):
        self.stats["n_rhs"] += 1
        return np.asarray(self.ode(x, t, self.p)).ravel()

    def _jacobian(self, x, t):
        self.stats["n_jac"] += 1
        j = self.jac(x, t, self.p)
        import scipy.sparse.linalg  # here, not at the top: the compiled loop never needs scipy

        self._J = scipy.sparse.csc_matrix(j.sparse()) if isinstance(j, ca.DM) else scipy.sparse.csc_matrix(j)
        self._lu_h = None
        self._jac_fresh = True  # computed at the current state (no step accepted since)

    def _factorise(self, h):
        import scipy.sparse.linalg

        eye = scipy.sparse.identity(self._J.shape[0], format="csc")
        self.lu_real = scipy.sparse.linalg.splu(((GAMMA / h) * eye - self._J).tocsc())
        self.lu_cplx = scipy.sparse.linalg.splu(((ALPHA_BETA / h) * eye - self._J).astype(complex).tocsc())
        self.stats["n_lu"] += 2
        self._lu_h = h

    def _newton(self, x, t, h, Z, scale):
        """Simplified Newton on the stage increments; (Z, iterations, rate) or (None, iterations, rate)."""
        times = t + C * h
        rate, previous, faccon = 0.0, None, 1.0
        for it in range(1, self.MAX_NEWTON + 1):
            F = np.asarray(self.stages(x[:, None] + Z.T, times[None, :], self.p)).T
            self.stats["n_rhs"] += 3
            residual = (A_INV @ Z) / h - F
            rw = -(T_INV @ residual)
            dw0 = self.lu_real.solve(np.ascontiguousarray(rw[0].real))
            dw1 = self.lu_cplx.solve(np.ascontiguousarray(rw[1]))
            dZ = np.real(T @ np.vstack([dw0, dw1, np.conj(dw1)]))
            self.stats["n_newton"] += 1
            if not np.all(np.isfinite(dZ)):
                return None, it, math.inf
            norm = float(np.sqrt(np.mean((dZ / scale) ** 2)))
            if previous is not None:
                rate = norm / previous if previous > 0 else 0.0
                if rate >= 0.99:
                    return None, it, rate
                faccon = rate / (1.0 - rate)
                # the iterations left cannot reach the tolerance at this rate: give up early (radau5.f)
                if rate ** (self.MAX_NEWTON - it) / (1.0 - rate) * norm > self.newton_tol:
                    return None, it, rate
            Z = Z + dZ
            previous = max(norm, np.finfo(float).tiny)
            if faccon * norm <= self.newton_tol or norm == 0.0:
                return Z, it, rate
        return None, self.MAX_NEWTON, rate

    def _error(self, x, t, h, Z, scale, f0, refine):
        f1 = (DD @ Z) / h
        err_v = self.lu_real.solve(np.ascontiguousarray(f0 + f1))
        err = float(np.sqrt(np.mean((err_v / scale) ** 2)))
        if err >= 1.0 and refine:
            err_v = self.lu_real.solve(np.ascontiguousarray(self._f(x + err_v, t) + f1))
            err = float(np.sqrt(np.mean((err_v / scale) ** 2)))
        return err

    def integrate(self, x0, t0: float, t_out) -> np.ndarray:
        """The states at the times ``t_out`` (ascending, > t0), columns; raises RuntimeError on failure."""
        x = np.asarray(x0, dtype=float).copy()
        t = float(t0)
        t_out = np.asarray(t_out, dtype=float)
        t_end = float(t_out[-1])
        out = np.empty((x.size, t_out.size))
        k = 0
        if self.h is None:
            self.h = min(1e-3 * max(t_end - t0, 1e-6), self.h_max)
        h = to_kink(t, min(self.h, t_end - t, self.h_max), self.kinks)
        first, rejected = True, False
        f0 = self._f(x, t)
        steps = 0
        while k < t_out.size:
            if steps >= self.max_steps:
                raise RuntimeError(f"radau5-adaptive: more than {self.max_steps} steps before t = {t_end:g}")
            steps += 1
            if self._J is None:
                self._jacobian(x, t)
            if self._lu_h != h:
                self._factorise(h)
            scale = self.atol + self.rtol * np.abs(x)
            guess = np.zeros((3, x.size)) if self.Z is None else self._predict(h)
            Z, n_it, rate = self._newton(x, t, h, guess, scale)
            self.stats["n_steps"] += 1
            if Z is None:
                self.stats["n_newton_failures"] += 1
                if self._jac_fresh:
                    h *= 0.5  # Newton fails with a Jacobian of this very state: a smaller step
                self._J = None
                self.Z = None
                rejected = True
                if h < 1e-14 * max(1.0, abs(t)):
                    raise RuntimeError(f"radau5-adaptive: step size underflow at t = {t:g}")
                continue
            x_new = x + Z[2]
            scale = self.atol + self.rtol * np.maximum(np.abs(x), np.abs(x_new))
            err = self._error(x, t, h, Z, scale, f0, first or rejected)
            fac = 0.9 * (2 * self.MAX_NEWTON + 1) / (2 * self.MAX_NEWTON + n_it)
            quot = max(0.25, min(5.0, (max(err, 1e-10) ** 0.25) / fac))  # h_new = h / quot: grow at most 4x
            h_new = min(h / quot, self.h_max)
            if err < 1.0:
                # accepted: the outputs in (t, t + h] from the collocation polynomial
                t_next = t + h
                while k < t_out.size and t_out[k] <= t_next * (1 + 1e-14) + 1e-14:
                    theta = np.array([(t_out[k] - t) / h])
                    out[:, k] = x + (_dense_weights(theta) @ Z)[0]
                    k += 1
                self.stats["n_accepted"] += 1
                self._jac_fresh = False
                self._last = (h, Z)
                self.Z = Z
                x, t = x_new, t_next
                f0 = self._f(x, t)
                first, rejected = False, False
                if rate > self.jac_rate:
                    self._J = None  # slow convergence: a new Jacobian for the next step
                if self.keep_step[0] <= h_new / h <= self.keep_step[1] and self._J is not None:
                    h_new = h  # keep the factorisation
                if t < t_end:
                    keep = h if self._J is not None else 0.0
                    h = to_kink(t, min(h_new, t_end - t), self.kinks, keep, self.keep_step)
                else:
                    h = h_new
                if h <= 0:
                    break
            else:
                self.stats["n_rejected"] += 1
                rejected = True
                h = to_kink(t, h_new if not first else 0.1 * h, self.kinks)
                if h < 1e-14 * max(1.0, abs(t)):  # radau5.f's "step size too small": fail, never crawl
                    raise RuntimeError(f"radau5-adaptive: step size underflow at t = {t:g} (error {err:.3g})")
                self.Z = None
        self.h = max(h, 1e-12)
        return out

    def _predict(self, h):
        """The next stage increments from the last step's collocation polynomial (radau5.f's starting values)."""
        h_old, Z_old = self._last
        theta = 1.0 + C * h / h_old
        return _dense_weights(theta) @ Z_old - Z_old[2]
