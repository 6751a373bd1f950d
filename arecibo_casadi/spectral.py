"""Frequency-domain response to turbulent wind (issue 27): transfer functions, spectra, rms and expected extremes.

At the steady-wind equilibrium the model is linearised exactly by CasADi: ``dx/dt = A dx + B dw`` with outputs
``dy = C dx + D dw`` (A, B, C, D the Jacobians of the right-hand side and of the outputs in the state and the air
velocity). The gust ``dw = axes^T g``, ``g = (u, v, w)`` along, across and up from the mean wind, enters through
``B axes^T``. From the eigen-decomposition ``A = V diag(lambda) V^-1`` (once per case) the transfer function at any
frequency is

    H(i omega) = C V diag(1 / (i omega - lambda)) V^-1 B axes^T + D axes^T,

and an output's one-sided spectrum is ``S_y(f) = sum_k |H_yk(2 pi f)|^2 S_k(f)``.

Coherent gusts (``Turbulence(coherence="davenport")``, issue 37 item 4, docs/model.md N51) give each gust point
(the platform's and ``points_per_cable`` along each cable) its own air velocity: B and D are then per point, and
the cross-spectral matrix of the points' gusts, ``S_k(f) coh(f)`` with ``coh = L L^T``, enters through its Cholesky
factor: the transfer functions are taken to independent unit gusts r, ``H_eff[(r, k)] = sum_p H[(p, k)] L_pr``, so
every spectrum below stays a sum over independent inputs.

The assumptions about the gust field are those of the time-domain runs (:mod:`arecibo_casadi.model.wind`): one
gust velocity for the whole structure unless the gusts are coherent as above, the three components uncorrelated, each
with its von Karman or Kaimal spectrum (:meth:`~arecibo_casadi.model.wind.Turbulence.spectrum_density`), cut off at
``max_frequency_hz`` as the runs' harmonics are. The rms is the square root of the spectrum's integral; the
expected largest value over ``duration_s`` is ``mean + g sigma`` with Davenport's peak factor
``g = sqrt(2 ln(nu T)) + 0.5772 / sqrt(2 ln(nu T))``, ``nu = sqrt(m2 / m0)`` the mean up-crossing rate from the
spectral moments (a Gaussian response: what the linearisation gives).

The frequency grid (:func:`frequency_grid`): logarithmic over (f_max 1e-5, f_max], and around every mode below
f_max a grid fine within its half-power bandwidth and geometric out to 1e4 bandwidths, so that a resonance of
damping ratio 1e-4 is integrated as well as a broad one.

The linearisation cannot hold where a cable or tiedown would go slack within the gusts (its mean force minus 3.5
sigma below zero) or where the gusts are large against the mean wind (sigma_u / U above
:data:`DRAG_LINEAR_LIMIT`: the drag's square then adds a mean and harmonics the linear model does not see): such
cases carry a warning.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import Equilibrium, equilibrium_parameters, solve_equilibrium
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.model.assemble import Structure, build_system, build_zoned, structure_of
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.model.wind import SteadyWind, Turbulence, placed

#: Euler-Mascheroni constant of Davenport's peak factor
EULER_GAMMA = 0.5772156649015329
#: the fraction of a mean force the gusts may take away (3.5 sigma) before the case is flagged as non-linear
SLACK_SIGMAS = 3.5
#: sigma_u / U above which the linearised drag is flagged (its neglected square is then above 6 % of the mean)
DRAG_LINEAR_LIMIT = 0.25
#: points of the logarithmic grid; around each mode, of its uniform core and of each geometric wing
N_LOG = 1500
N_CORE = 41
N_WING = 60


def _wind_symbols(structure: Structure, per_cable: int):
    """(w, W, rhs, outputs): the mean air velocity's symbol (3), the one the model reads (w itself, or one per gust
    point for coherent gusts: ``per_cable`` > 0) and the model's rhs and outputs Functions of (x, W, p)."""
    w = ca.SX.sym("w", 3)
    if not per_cable:
        system = build_system(structure)
        return w, w, system.rhs, system.outputs
    zoned = build_zoned(structure, per_cable)
    return w, ca.SX.sym("W", 3 * zoned.n_points), zoned.rhs, zoned.outputs


def _at_mean(expressions, w, W):
    """``expressions`` with every gust point's air velocity ``W`` set to the mean ``w`` (the linearisation's
    point), unchanged where ``W`` is ``w``."""
    if W is w:
        return expressions
    n_points = W.numel() // 3
    return ca.substitute(expressions, W, ca.repmat(w, n_points, 1))


@functools.lru_cache(maxsize=16)
def linearisation(structure: Structure, per_cable: int = 0) -> ca.Function:
    """(x, w, p) -> A = d xdot/dx, B = d xdot/dw, C = dy/dx, D = dy/dw for the outputs of :func:`output_names`
    (centre of mass (3), Euler angles (3), every chain's force on its tower top, every tiedown's tension). With
    ``per_cable`` gust points along each chain (coherent gusts) B and D are per point's air velocity (3 columns
    per point, point-major), at every point's air velocity ``w``."""
    system = build_system(structure)
    lay = system.layout
    x = ca.SX.sym("x", system.nx)
    w, W, rhs, outputs = _wind_symbols(structure, per_cable)
    p = ca.SX.sym("p", structure.parameter_layout.size)
    xdot = rhs(x, W, p)
    out = outputs(x=x, w=W, p=p)
    y = ca.vertcat(x[lay.cm], x[lay.euler], out["tower_top_force"], out["tiedown_tension"])
    jacobians = [ca.jacobian(xdot, x), ca.jacobian(xdot, W), ca.jacobian(y, x), ca.jacobian(y, W)]
    return ca.Function(
        "spectral_linearisation",
        [x, w, p],
        [_at_mean(j, w, W) for j in jacobians],
        ["x", "w", "p"],
        ["A", "B", "C", "D"],
    )


def gust_axes(wind: SteadyWind, n_points: int = 1) -> np.ndarray:
    """(3 points, 3 points): the inertial air velocity of every gust point from its gusts along, across and up
    from the mean wind (block diagonal of the wind's axes transposed)."""
    return np.kron(np.eye(n_points), wind.axes().T)


def output_names(config: AreciboConfig) -> list[str]:
    """The raw outputs of :func:`linearisation`, in order (SI units in the names)."""
    d = derive(config)
    names = ["cm_x_m", "cm_y_m", "cm_z_m", "phi_rad", "theta_rad", "psi_rad"]
    names += [chain_output_name(config, j) for j in range(len(d.chains))]
    names += [tiedown_output_name(config, k) for k in range(len(d.tiedowns))]
    return names


def chain_output_name(config: AreciboConfig, j: int) -> str:
    """The output name of chain ``j``'s force on its tower top (``tower_top_force_t1_main_n``)."""
    return f"tower_top_force_{derive(config).chains[j].name.lower().replace(':', '_')}_n"


def tiedown_output_name(config: AreciboConfig, k: int) -> str:
    """The output name of tiedown group ``k``'s tension (``tiedown_tension_t1_tiedown_n``)."""
    return f"tiedown_tension_{derive(config).tiedowns[k].name.lower().replace(':', '_')}_n"


def frequency_grid(eigenvalues: np.ndarray, f_max_hz: float) -> np.ndarray:
    """Logarithmic over (f_max 1e-5, f_max], and around every mode below f_max a grid uniform within two
    half-bandwidths b of its frequency and geometric beyond, out to 1e4 b on each side: the trapezoidal rule then
    integrates a resonance of any damping to 0.3 % (tests/test_spectral.py), Hz."""
    parts = [np.geomspace(f_max_hz * 1e-5, f_max_hz, N_LOG)]
    wing = np.geomspace(2.0, 1.0e4, N_WING)
    offsets = np.concatenate([-wing[::-1], np.linspace(-2.0, 2.0, N_CORE)[1:-1], wing])
    for lam in eigenvalues:
        if lam.imag <= 0:
            continue
        f_n, b = lam.imag / (2 * math.pi), max(-lam.real, 1e-12) / (2 * math.pi)
        if f_n > f_max_hz:
            continue
        band = f_n + b * offsets
        parts.append(band[(band > 0) & (band <= f_max_hz)])
    return np.unique(np.concatenate(parts))


def transfer(eigenvalues, left, right, D, frequencies_hz) -> np.ndarray:
    """H[f, y, k] = sum_m left[y, m] right[m, k] / (i 2 pi f - lambda_m) + D[y, k] (complex)."""
    iw = 2j * math.pi * np.asarray(frequencies_hz)[:, None]
    resolvent = 1.0 / (iw - eigenvalues[None, :])  # (n_f, n)
    return np.einsum("ym,fm,mk->fyk", left, resolvent, right, optimize=True) + D[None, :, :]


def _mixed(turbulence: Turbulence, wind: SteadyWind, H: np.ndarray, f_hz) -> np.ndarray:
    """Transfer functions per gust point's gusts (…, 3 points) to the independent gust inputs of coherent gusts:
    input (r, k), component k of independent unit gust r, reaches point p as L_pr(f)
    (:meth:`~arecibo_casadi.model.wind.Turbulence.coherence_factor`), so H_eff[.., (r, k)] = sum_p H[.., (p, k)]
    L_pr. Unchanged for full coherence (one point, three inputs)."""
    if not turbulence.coherent:
        return H
    factor = turbulence.coherence_factor(f_hz, wind.speed_m_s)  # (n_f, p, r)
    n_f, n_y, n_in = H.shape
    n_p = n_in // 3
    out = np.einsum("fypk,fpr->fyrk", H.reshape(n_f, n_y, n_p, 3), factor, optimize=True)
    return out.reshape(n_f, n_y, n_in)


def gust_input_spectra(turbulence: Turbulence, wind: SteadyWind, f_hz) -> np.ndarray:
    """(inputs, n_f) one-sided spectra of the independent gust inputs, (m/s)^2/Hz: u, v, w, and for coherent gusts
    u, v, w of each independent unit gust in turn (:func:`_mixed`'s order)."""
    spectra = np.array([turbulence.spectrum_density(f_hz, wind.speed_m_s, k) for k in range(3)])
    return np.tile(spectra, (turbulence.n_points, 1)) if turbulence.coherent else spectra


def fejer_kernel(f_hz, samples: int, step_s: float) -> np.ndarray:
    """(sin(pi f N dt) / (N sin(pi f dt)))^2: the fraction of a line's power at ``f_hz`` that the mean of ``samples``
    samples ``step_s`` apart keeps (1 at f = 0), so a window's rms about its own mean (eq. 6.9) keeps 1 minus it."""
    f = np.asarray(f_hz, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        fejer = (np.sin(math.pi * f * samples * step_s) / (samples * np.sin(math.pi * f * step_s))) ** 2
    return np.where(f * step_s < 1e-12, 1.0, fejer)


def peak_factor(nu_hz: float, duration_s: float) -> float:
    """Davenport's expected peak factor of a stationary Gaussian process with up-crossing rate ``nu_hz`` over
    ``duration_s`` (the formula needs nu T > 1; below that the peak factor is taken as 1)."""
    nt = nu_hz * duration_s
    if not nt > math.e:
        return 1.0
    a = math.sqrt(2.0 * math.log(nt))
    return a + EULER_GAMMA / a


#: Davenport's peak factor assumes independent up-crossings; Vanmarcke's criterion calls them independent where at
#: least this fraction of the up-crossings of its level are (:func:`clump_fraction`). On this structure the criterion
#: is met only by the upwind tower's force (0.900-0.904 at 5-20 m/s), where Davenport is still 16-24 % above the
#: Gaussian synthesis and 18-26 % above 200 linear twins' maxima, so the extremes use the synthesis throughout and
#: report this flag beside Davenport's value (docs/model.md N44)
DAVENPORT_CLUMP_FRACTION = 0.9


def clump_fraction(q: float, level: float) -> float:
    """The fraction of a stationary Gaussian process's up-crossings of ``level`` standard deviations that start an
    excursion of their own rather than follow one in the same clump, by Vanmarcke's envelope correction:
    1 - exp(-sqrt(pi / 2) q^1.2 level), ``q`` = sqrt(1 - m1^2 / (m0 m2)) the spectral bandwidth (E. H. Vanmarcke,
    'On the distribution of the first-passage time for normal stationary random processes', J. Appl. Mech. 42,
    215-220, 1975). Near 1 a wide-band process, whose crossings Davenport takes as independent; near 0 a
    narrow-band one, whose crossings come in clumps (its envelope correlated for longer)."""
    return 1.0 - math.exp(-math.sqrt(math.pi / 2.0) * max(q, 0.0) ** 1.2 * level)


@dataclass(frozen=True)
class SpectralResponse:
    """The frequency-domain response of one wind case (SI units; see the module docstring)."""

    config: AreciboConfig
    wind: SteadyWind
    turbulence: Turbulence
    duration_s: float
    frequencies_hz: np.ndarray  #: (n_f,)
    outputs: tuple[str, ...]  #: the output names
    #: (n_f, outputs, inputs) complex, per m/s of each independent gust input: u, v, w (full coherence), or u, v, w
    #: of each independent unit gust of coherent gusts (:func:`_mixed`)
    transfer_functions: np.ndarray
    gust_spectra: np.ndarray  #: (inputs, n_f) one-sided, (m/s)^2/Hz (:func:`gust_input_spectra`)
    mean: np.ndarray  #: (outputs,) the steady-wind equilibrium's values
    equilibrium: Equilibrium
    eigenvalues: np.ndarray
    solve_time_s: float  #: linearisation, eigen-decomposition and spectra (the equilibrium not included)
    #: (eigenvalues, C V, V^-1 B axes^T, D axes^T) in the output order: H at any frequency (:func:`transfer`; per
    #: gust point's gusts for coherent gusts, :meth:`transfer_at` mixes them to the independent inputs)
    modal_form: tuple = ()
    warnings: list[str] = field(default_factory=list)
    #: (state, wind velocity, parameters, eigenvectors V) of the linearisation: the run's metrics' rows from it
    linear_point: tuple = field(default=(), repr=False, compare=False)

    def transfer_at(self, f_hz, form: tuple | None = None) -> np.ndarray:
        """The transfer functions (n_f, outputs, inputs) of ``form`` (default :attr:`modal_form`) at ``f_hz``, per
        independent gust input (as :attr:`transfer_functions`)."""
        f = np.asarray(f_hz, dtype=float)
        return _mixed(self.turbulence, self.wind, transfer(*(self.modal_form if form is None else form), f), f)

    @functools.cached_property
    def output_spectra(self) -> np.ndarray:
        """(outputs, n_f): S_y(f) = sum_k |H_yk|^2 S_k(f), one-sided, (unit)^2/Hz."""
        return np.einsum("fyk,kf->yf", np.abs(self.transfer_functions) ** 2, self.gust_spectra)

    def moment(self, j: int) -> np.ndarray:
        """The j-th spectral moment of every output, integral of f^j S_y(f) df (f in Hz)."""
        return np.trapezoid(self.frequencies_hz**j * self.output_spectra, self.frequencies_hz, axis=1)

    @property
    def rms(self) -> np.ndarray:
        """Standard deviation of every output about its mean."""
        return np.sqrt(self.moment(0))

    def harmonic_rms(
        self,
        turbulence: Turbulence | None = None,
        *,
        phases: bool = True,
        window_s: float | None = None,
        step_s: float = 0.1,
    ) -> np.ndarray:
        """The rms of every output under the discrete gust harmonics of a run (``turbulence``, default this case's).

        With ``phases`` (default) the exact long-time variance of that very gust history's steady state,
        ``sum_j |sum_k H_yk(f_j) c_kj|^2 / 2`` (``c_kj`` the complex amplitude of harmonic j of component k, its seed's
        phase included: the components share each frequency, so their phases matter); without, its expectation over
        the phases, ``sum_jk |H_yk(f_j)|^2 var_kj``. Both differ from :attr:`rms` where the harmonics' frequency step
        is coarse against a resonance's width (a lightly damped mode falls between harmonics, or on one).

        A resolved gust *series* (``synthesis="series"``) has lines too, on a grid df = 1 / (n h) that every seed
        shares (only the phases are the seed's): its lines are taken the same way, so ``phases=False`` is what the
        seeds of a Monte Carlo on that series have in expectation. ``window_s``: the rms a window of that length
        sampled every ``step_s`` reports (about its own mean, eq. 6.9; each line through the Fejer kernel).
        """
        turb = self.turbulence if turbulence is None else placed(turbulence, self.config)
        if turb.n_points != self.turbulence.n_points:
            raise ConfigError(
                "turbulence", turb.coherence, f"gusts of this case's coherence ({self.turbulence.coherence})"
            )
        if turb.synthesis == "series":
            f, W = turb.lines(self.wind)
            c = gust_axes(self.wind, turb.n_points).T @ W  # in the wind's axes (per point), as H takes them
            H = transfer(*self.modal_form, f)
            if phases:
                power = 0.5 * np.abs(np.einsum("fyk,kf->fy", H, c)) ** 2
            elif turb.coherent:  # the expectation over the independent gusts' phases: each input has the bin's var
                _, edges, _ = turb.series_frequencies()
                var = np.tile(turb.bin_variances(self.wind, edges), (turb.n_points, 1))
                power = np.einsum("fyk,kf->fy", np.abs(_mixed(turb, self.wind, H, f)) ** 2, var)
            else:
                power = 0.5 * np.einsum("fyk,kf->fy", np.abs(H) ** 2, np.abs(c) ** 2)
            if window_s is not None:
                per = int(round(window_s / step_s))
                power = power * (1.0 - fejer_kernel(f, per, step_s))[:, None]
            return np.sqrt(np.sum(power, axis=0))
        if window_s is not None:
            raise ConfigError("window_s", window_s, "left out for harmonics (a window of a series' lines)")
        f = turb.frequencies_hz()
        H = transfer(*self.modal_form, f)  # (n, y, 3), per m/s along, across, up
        if not phases:
            return np.sqrt(np.einsum("fyk,kf->y", np.abs(H) ** 2, turb.band_variances(self.wind)))
        _, a, b = turb.harmonics(self.wind)  # inertial cosine and sine amplitudes (3, n)
        c = self.wind.axes() @ (a - 1j * b)  # a cos wt + b sin wt = Re((a - i b) e^{iwt}), in the wind's axes
        y = np.einsum("fyk,kf->fy", H, c)
        return np.sqrt(0.5 * np.sum(np.abs(y) ** 2, axis=0))

    @property
    def statistics(self):
        """DataFrame, one row per output: mean, rms, moments, up-crossing rate, Davenport's peak factor and expected
        extremes, and whether Vanmarcke's criterion calls its up-crossings independent (``davenport_holds``,
        :func:`clump_fraction`; met, it still leaves Davenport high here: :data:`DAVENPORT_CLUMP_FRACTION`)."""
        import pandas as pd

        m0, m1, m2 = self.moment(0), self.moment(1), self.moment(2)
        rows = []
        for i, name in enumerate(self.outputs):
            sigma = math.sqrt(m0[i])
            nu = math.sqrt(m2[i] / m0[i]) if m0[i] > 0 else 0.0
            g = peak_factor(nu, self.duration_s)
            q = math.sqrt(max(1.0 - m1[i] ** 2 / (m0[i] * m2[i]), 0.0)) if m0[i] > 0 and m2[i] > 0 else 0.0
            clumps = clump_fraction(q, g)
            rows.append(
                {
                    "output": name,
                    "mean": float(self.mean[i]),
                    "rms": sigma,
                    "m0": float(m0[i]),
                    "m2": float(m2[i]),
                    "upcrossing_rate_hz": nu,
                    "peak_factor": g,
                    "expected_max": float(self.mean[i]) + g * sigma,
                    "expected_min": float(self.mean[i]) - g * sigma,
                    "bandwidth_q": q,
                    "clump_fraction": clumps,
                    "davenport_holds": bool(clumps >= DAVENPORT_CLUMP_FRACTION),
                }
            )
        return pd.DataFrame(rows).set_index("output")

    def synthesised_maxima(self, output_step_s: float, *, records: int = 64, windows: int = 8, seed: int = 0):
        """The expected maximum excursion above the mean over :attr:`duration_s` of every output, from Gaussian
        records synthesised from its own spectrum (issue 37 item 2): for a narrow-band response whose envelope
        stays correlated over the duration Davenport's independent up-crossings overstate it; a synthesis keeps
        each mode's bandwidth.

        Each record is one inverse FFT of ``windows`` durations on the grid df = 1 / (windows T), every bin's
        variance the exact integral of the output's spectrum over it, random phases, sampled every
        ``output_step_s`` as a run's output is; its ``windows`` consecutive durations are ``windows`` samples of
        the maximum over T (correlated with each other, which leaves their mean unbiased). Columns per output:
        ``expected_max_excursion`` (the mean of the ``records x windows`` maxima less the mean), its
        ``standard_error``, and the number of maxima."""
        import pandas as pd

        T, dt = self.duration_s, float(output_step_s)
        n = int(round(windows * T / dt))
        per = int(round(T / dt))
        df = 1.0 / (n * dt)
        k = np.arange(n // 2 + 1)
        edges = np.clip((k[:, None] + np.array([-0.5, 0.5])[None, :]) * df, 0.0, None)
        f = self.frequencies_hz
        rng = np.random.default_rng(seed)
        rows = []
        for i, name in enumerate(self.outputs):
            spectrum = self.output_spectra[i]
            cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (spectrum[1:] + spectrum[:-1]) * np.diff(f))])
            var = np.diff(np.interp(edges, f, cumulative, left=0.0, right=cumulative[-1]), axis=1)[:, 0]
            var[0] = 0.0  # the mean is the equilibrium's
            phases = np.exp(2j * math.pi * rng.random((records, k.size)))
            x = np.fft.irfft(np.sqrt(2.0 * var)[None, :] * phases * (n / 2.0), n=n, axis=1)
            maxima = x[:, : windows * per].reshape(records, windows, per).max(axis=2).ravel()
            rows.append(
                {
                    "output": name,
                    "expected_max_excursion": float(np.mean(maxima)),
                    "standard_error": float(np.std(maxima, ddof=1) / math.sqrt(maxima.size)),
                    "maxima": int(maxima.size),
                }
            )
        return pd.DataFrame(rows).set_index("output")

    def extremes(self, output_step_s: float = 0.1, *, records: int = 64):
        """:attr:`statistics` with both expected maxima side by side (issue 37 item 2, in every face): Davenport's
        (``expected_max``) and the Gaussian synthesis's (``synthesised_max``, the mean plus
        :meth:`synthesised_maxima`'s excursion sampled every ``output_step_s``, with its ``synthesis_standard_error``),
        and the one to use (``extreme_max``, ``extreme_method``): the synthesis's for every output. The synthesis is
        exact for a stationary Gaussian response of any bandwidth, up to its standard error; Davenport's value and
        Vanmarcke's criterion for it (``davenport_holds``) stay beside it, because the criterion, where it is met on
        this structure, still leaves Davenport 16-24 % high (:data:`DAVENPORT_CLUMP_FRACTION`)."""
        if not (math.isfinite(output_step_s) and 0 < output_step_s <= self.duration_s):
            raise ConfigError("output_step_s", output_step_s, f"a sampling step in (0, {self.duration_s:g}] s")
        stats = self.statistics
        synth = self.synthesised_maxima(output_step_s, records=records)
        stats["synthesised_max"] = stats["mean"] + synth["expected_max_excursion"]
        stats["synthesis_standard_error"] = synth["standard_error"]
        stats["extreme_max"] = stats["synthesised_max"]
        stats["extreme_method"] = "synthesis"
        return stats

    def metrics(self, output_step_s: float = 0.1, *, records: int = 16, windows: int = 4, seed: int = 0):
        """Every metric a run of this case reports, under the run's names (issue 34 item 4: the thesis's focal-plane
        errors, tilt and pointing accuracy, the feed's focus and pointing, the forces per chain, per real cable and
        their utilisation), about the steady-wind equilibrium, as a DataFrame indexed by metric: ``mean``, ``rms``
        (about the stationary mean), ``rms_windowed`` (the expectation of the rms a run of :attr:`duration_s`
        sampled every ``output_step_s`` reports, about its own mean: eq. 6.9), ``expected_max`` over
        :attr:`duration_s`, its ``max_standard_error`` (the synthesis's sampling), ``max_method`` and
        ``treatment``.

        A metric linear in the state (a position, an angle, a force, a utilisation) is treated exactly to first
        order: its transfer function is the linear map of its raw rows' (:func:`metric_linearisation`), its rms
        the spectral integral (windowed: less the window mean's variance, the spectrum through the Fejer kernel of
        the run's samples), its maximum the Gaussian synthesis's (:meth:`extremes`). A magnitude or a maximum
        (:data:`MAGNITUDE_METRICS`: the in-plane error, the tilt, the pointing errors, the feed's offset, the
        largest utilisation) has no first-order response where its mean is near zero: its raw rows are synthesised
        jointly (``records`` Gaussian records of ``windows`` durations, each gust component's phases random and
        shared by every row, sampled every ``output_step_s``) and the metric evaluated on them as a run evaluates
        it: its mean, rms (pooled, and window by window about each window's mean) and expected maximum are sample
        statistics (the maximum's standard error given). The
        focal plane and the towers' rest are the zero-wind equilibrium's, as in a run (docs/model.md N48)."""
        import pandas as pd

        from arecibo_casadi.simulate.metrics import indicator_metrics

        if not (math.isfinite(output_step_s) and 0 < output_step_s <= self.duration_s):
            raise ConfigError("output_step_s", output_step_s, f"a sampling step in (0, {self.duration_s:g}] s")
        for name, v in (("records", records), ("windows", windows)):
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 2):
                raise ConfigError(name, v, "an integer >= 2")
        cfg = self.config
        state, w, p, V = self.linear_point
        per_cable = self.turbulence.graph_points_per_cable
        y0, C, D = (np.asarray(m) for m in metric_linearisation(structure_of(cfg), per_cable)(state, w, p))
        y0 = y0.ravel()
        lam, _, right, _ = self.modal_form
        left, Dg = C @ V, D @ gust_axes(self.wind, self.turbulence.n_points)
        reference = solve_equilibrium(cfg)  # zero wind: the focal plane and the towers' rest, as in a run
        names, L, c, util = _linear_metrics(cfg, reference, y0.size)
        form = (lam, L @ left, right, L @ Dg)
        linear = dataclasses.replace(
            self,
            outputs=tuple(names),
            transfer_functions=self.transfer_at(self.frequencies_hz, form),
            mean=L @ y0 + c,
            modal_form=form,
            warnings=[],
        )
        st = linear.extremes(output_step_s)
        # the rms a run reports (eq. 6.9: about its own mean over its N samples): the variance less the variance of
        # the window's sample mean, the spectrum through the Fejer kernel (sin(pi f N dt) / (N sin(pi f dt)))^2
        T, dt = self.duration_s, float(output_step_s)
        per = int(round(T / dt))
        f = self.frequencies_hz
        mean_var = np.trapezoid(linear.output_spectra * fejer_kernel(f, per, dt)[None, :], f, axis=1)
        table = pd.DataFrame(
            {
                "mean": st["mean"],
                "rms": st["rms"],
                "rms_windowed": np.sqrt(np.maximum(np.asarray(st["rms"]) ** 2 - mean_var, 0.0)),
                "expected_max": st["extreme_max"],
                "max_standard_error": st["synthesis_standard_error"],
                "max_method": st["extreme_method"],
                "treatment": "linear",
            }
        )
        # the magnitudes: the raw rows synthesised jointly on df = 1 / (windows T), each bin's gust variance the
        # spectrum's integral over it
        n = windows * per
        k = np.arange(n // 2 + 1)
        f = self.frequencies_hz
        edges = np.clip((k[:, None] + np.array([-0.5, 0.5])[None, :]) / (n * dt), 0.0, None)
        var = np.empty((len(self.gust_spectra), k.size))
        for j in range(len(self.gust_spectra)):
            s = self.gust_spectra[j]
            cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(f))])
            var[j] = np.diff(np.interp(edges, f, cumulative, left=0.0, right=cumulative[-1]), axis=1)[:, 0]
        var[:, 0] = 0.0  # the mean is the equilibrium's
        live = np.flatnonzero(var.max(axis=0) > 0)
        H = self.transfer_at(k[live] / (n * dt), (lam, left, right, Dg))  # (bins, rows, inputs)
        amplitude = np.sqrt(2.0 * var[:, live]) * (n / 2.0)
        rng = np.random.default_rng(seed)
        sums = {m: [0.0, 0.0] for m in MAGNITUDE_METRICS}
        maxima = {m: [] for m in MAGNITUDE_METRICS}
        window_vars = {m: [] for m in MAGNITUDE_METRICS}
        r = _row_slices(cfg)
        for _ in range(records):
            phases = np.exp(2j * math.pi * rng.random((len(var), live.size)))
            spectrum = np.zeros((y0.size, k.size), dtype=complex)
            spectrum[:, live] = np.einsum("fyk,kf->yf", H, amplitude * phases)
            raw = y0[:, None] + np.fft.irfft(spectrum, n=n, axis=1)
            utilisations = L[util] @ raw + c[util][:, None]
            for m, series in _magnitudes(raw, r, reference, utilisations).items():
                sums[m][0] += float(series.sum())
                sums[m][1] += float(np.sum(series**2))
                maxima[m].extend(series[: windows * per].reshape(windows, per).max(axis=1))
                window_vars[m].extend(series[: windows * per].reshape(windows, per).var(axis=1))
        count = records * n
        for m in MAGNITUDE_METRICS:
            mean = sums[m][0] / count
            highs = np.asarray(maxima[m])
            table.loc[m] = {
                "mean": mean,
                "rms": math.sqrt(max(sums[m][1] / count - mean**2, 0.0)),
                "rms_windowed": math.sqrt(float(np.mean(window_vars[m]))),
                "expected_max": float(highs.mean()),
                "max_standard_error": float(highs.std(ddof=1) / math.sqrt(highs.size)),
                "max_method": "synthesis",
                "treatment": "magnitude: its rows synthesised",
            }
        table.index.name = "metric"
        return table.loc[list(indicator_metrics(dict.fromkeys(table.index)))]

    def transfer_frame(self):
        """Long DataFrame: frequency_hz, output, gust (u, v, w), real, imag, magnitude."""
        import pandas as pd

        n_f, n_y, _ = self.transfer_functions.shape
        f = np.repeat(self.frequencies_hz, n_y * 3)
        out = np.tile(np.repeat(np.array(self.outputs), 3), n_f)
        gust = np.tile(np.array(["u", "v", "w"]), n_f * n_y)
        h = self.transfer_functions.reshape(-1)
        return pd.DataFrame(
            {"frequency_hz": f, "output": out, "gust": gust, "real": h.real, "imag": h.imag, "magnitude": np.abs(h)}
        )

    def spectra_frame(self):
        """Wide DataFrame: frequency_hz, the three gust spectra, then every output's spectrum."""
        import pandas as pd

        data = {"frequency_hz": self.frequencies_hz}
        for k, c in enumerate("uvw"):
            data[f"gust_{c}_m2_s2_per_hz"] = self.gust_spectra[k]
        for i, name in enumerate(self.outputs):
            data[f"{name}_psd"] = self.output_spectra[i]
        return pd.DataFrame(data)

    def save(self, out_dir, output_step_s: float | None = None, *, metrics=None) -> list:
        """Write ``statistics.csv``, ``spectra.csv``, ``transfer.csv``, ``spectra.png`` and ``summary.json`` into
        ``out_dir``; the paths. With ``output_step_s`` the statistics carry :meth:`extremes`; with ``metrics`` (the
        table of :meth:`metrics`) also ``metrics.csv``, and the summary carries it."""
        from pathlib import Path

        import matplotlib.pyplot as plt

        from arecibo_casadi.infra.provenance import dumps
        from arecibo_casadi.report.folders import file_done
        from arecibo_casadi.report.plotting import spectral_figure

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "statistics.csv", out / "spectra.csv", out / "transfer.csv", out / "spectra.png"]
        stats = self.statistics if output_step_s is None else self.extremes(output_step_s)
        stats.to_csv(paths[0])
        file_done(paths[0])
        self.spectra_frame().to_csv(paths[1], index=False)
        file_done(paths[1])
        self.transfer_frame().to_csv(paths[2], index=False)
        file_done(paths[2])
        fig = spectral_figure(self)
        fig.savefig(paths[3], dpi=110)
        plt.close(fig)
        file_done(paths[3])
        if metrics is not None:
            paths.append(out / "metrics.csv")
            metrics.to_csv(paths[-1])
            file_done(paths[-1])
        paths.append(out / "summary.json")
        paths[-1].write_text(dumps(self.summary(output_step_s, stats=stats, metrics=metrics), indent=2))
        file_done(paths[-1])
        return paths

    def summary(self, output_step_s: float | None = None, *, stats=None, metrics=None) -> dict:
        """The response as a JSON-ready dict; with ``output_step_s`` the statistics carry :meth:`extremes`; with
        ``metrics`` (the table of :meth:`metrics`) the run's metrics under ``"metrics"``."""
        from arecibo_casadi.infra.provenance import provenance

        if stats is None:
            stats = self.statistics if output_step_s is None else self.extremes(output_step_s)
        return {
            "preset": self.config.name,
            "wind_speed_m_s": self.wind.speed_m_s,
            "wind_direction_deg": self.wind.direction_deg,
            "turbulence": {
                "intensity": self.turbulence.intensity,
                "length_scale_m": self.turbulence.length_scale_m,
                "spectrum": self.turbulence.spectrum,
                "max_frequency_hz": self.turbulence.max_frequency_hz,
                "coherence": self.turbulence.coherence,
                **(
                    {
                        "coherence_decay": self.turbulence.coherence_decay,
                        "points_per_cable": self.turbulence.points_per_cable,
                        "points_m": [list(pt) for pt in self.turbulence.points_m],
                    }
                    if self.turbulence.coherent
                    else {}
                ),
            },
            "duration_s": self.duration_s,
            "n_frequencies": len(self.frequencies_hz),
            "extremes_sampled_every_s": output_step_s,
            "statistics": _json_rows(stats),
            **({} if metrics is None else {"metrics": _json_rows(metrics)}),
            "solve_time_s": self.solve_time_s,
            "warnings": self.warnings,
            "provenance": provenance(
                self.config,
                wind={"speed_m_s": self.wind.speed_m_s, "direction_deg": self.wind.direction_deg},
                duration_s=self.duration_s,
            ),
        }


def _json_rows(table) -> dict:
    """A table's rows as JSON-ready dicts (strings kept, booleans and numbers converted; NaN stays NaN for the
    strict writer to refuse or null, as the provenance module does)."""
    return {
        name: {
            k: (v if isinstance(v, str) else bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
            for k, v in row.items()
        }
        for name, row in table.iterrows()
    }


def spectral_response(
    config: AreciboConfig,
    wind: SteadyWind,
    turbulence: Turbulence | None = None,
    *,
    duration_s: float = 600.0,
    equilibrium: Equilibrium | None = None,
    extra_damping_per_s: float = 0.0,
) -> SpectralResponse:
    """The frequency-domain response of ``config`` to ``turbulence`` (default: intensity 0.1, von Karman) about the
    steady ``wind`` (a mean speed > 0), with expected extremes over ``duration_s`` (see the module docstring).
    ``equilibrium`` is the steady-wind equilibrium if already solved; ``extra_damping_per_s`` adds the
    mass-proportional damping of :func:`~arecibo_casadi.simulate.simulate` (zero at rest: the same equilibrium)."""
    from arecibo_casadi.equilibrium import check_inputs

    check_inputs(config, wind)
    if not wind.speed_m_s > 0:
        raise ConfigError("wind.speed_m_s", wind.speed_m_s, "a mean wind > 0 m/s (the gusts scale with it)")
    turbulence = Turbulence() if turbulence is None else turbulence
    if not isinstance(turbulence, Turbulence):
        raise ConfigError("turbulence", type(turbulence).__name__, "a Turbulence")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError("duration_s", duration_s, "a finite duration > 0 s")
    if not (math.isfinite(extra_damping_per_s) and extra_damping_per_s >= 0):
        raise ConfigError("extra_damping_per_s", extra_damping_per_s, "a finite number >= 0")
    eq = solve_equilibrium(config, wind) if equilibrium is None else equilibrium
    if eq.config != config or eq.wind != wind:
        raise ConfigError("equilibrium", eq.config.name, "the steady-wind equilibrium of this configuration and wind")
    t0 = time.perf_counter()
    structure = structure_of(config)
    turbulence = placed(turbulence, config)  # coherent gusts: their points on this structure
    per_cable = turbulence.graph_points_per_cable
    p = np.array(equilibrium_parameters(eq), dtype=float)
    p[structure.parameter_layout.index["extra_damping_per_s"]] = extra_damping_per_s
    A, B, C, D = (np.asarray(m) for m in linearisation(structure, per_cable)(eq.state, wind.vector(), p))
    lam, V = np.linalg.eig(A)
    axes = wind.axes()  # rows: along, across, up, in inertial coordinates
    to_inertial = gust_axes(wind, turbulence.n_points)
    right = np.linalg.solve(V, B @ to_inertial)  # V^-1 B axes^T, (n, 3 per gust point)
    left = C @ V
    D_g = D @ to_inertial
    f = frequency_grid(lam, turbulence.max_frequency_hz)
    H = _mixed(turbulence, wind, transfer(lam, left, right, D_g, f), f)
    spectra = gust_input_spectra(turbulence, wind, f)
    names = output_names(config)
    y0 = np.concatenate([eq.cm_position_m, eq.euler_rad, eq.tower_top_tension_n, eq.tiedown_tension_n])
    # along and across the mean wind: the horizontal centre-of-mass motion in the wind's axes
    rot = np.eye(len(names))
    rot[:2, :2] = axes[:2, :2]
    H = np.einsum("zy,fyk->fzk", rot, H)
    y0 = rot @ y0
    names[:2] = ["cm_along_m", "cm_across_m"]
    elapsed = time.perf_counter() - t0
    result = SpectralResponse(
        config=config,
        wind=wind,
        turbulence=turbulence,
        duration_s=float(duration_s),
        frequencies_hz=f,
        outputs=tuple(names),
        transfer_functions=H,
        gust_spectra=spectra,
        mean=y0,
        equilibrium=eq,
        eigenvalues=lam,
        solve_time_s=elapsed,
        modal_form=(lam, rot @ left, right, rot @ D_g),
        linear_point=(eq.state, wind.vector(), p, V),
    )
    result.warnings.extend(_linearity_warnings(result))
    return result


# ---- the run's metrics in the frequency domain (issue 34 item 4) ------------------------------------------------

#: the raw rows of :func:`metric_linearisation`, in order, with their lengths ("chains", "tiedowns": one per chain
#: or tiedown group): the quantities every metric of a run is a function of
METRIC_ROWS = (
    ("cm", 3),
    ("euler", 3),
    ("focus", 1),
    ("pointing_cross", 3),
    ("pointing_dot", 1),
    ("feed_offset", 3),
    ("body_z", 3),
    ("deflection", 3),
    ("first_tension", "chains"),
    ("top_force", "chains"),
    ("tiedown", "tiedowns"),
)
#: the run's metrics that are a magnitude (a norm, an angle between directions) or a maximum of their raw rows: no
#: first-order response where their mean is zero, so their statistics are taken from a Gaussian synthesis of the
#: raw rows (jointly, the gusts' phases shared) and the metric evaluated on it exactly (docs/model.md N48)
MAGNITUDE_METRICS = (
    "error_in_fp_m",
    "tilt_rad",
    "pointing_accuracy_m",
    "pointing_error_arcsec",
    "feed_position_error_m",
    "max_utilisation",
)


@functools.lru_cache(maxsize=16)
def metric_linearisation(structure: Structure, per_cable: int = 0) -> ca.Function:
    """(x, w, p) -> y, C = dy/dx, D = dy/dw of the raw rows of a run's metrics (:data:`METRIC_ROWS`): the centre of
    mass (m), the Euler angles (rad), the feed's focus error (m), the cross and dot products of the feed's direction
    from the dish's centre with its commanded direction (m: the pointing error is their angle), the feed's offset
    (m, 3), the platform's body Z axis (its horizontal part's length is the tilt's sine), each tower's deflection
    (m), each chain's first element's tension and force on its tower top and each tiedown group's tension (N).
    With ``per_cable`` > 0 (coherent gusts) D is per gust point's air velocity, as :func:`linearisation`'s."""
    from arecibo_casadi.model.instruments import arc_direction

    system = build_system(structure)
    lay, idx = system.layout, structure.parameter_layout.index
    x = ca.SX.sym("x", system.nx)
    w, W, _, outputs = _wind_symbols(structure, per_cable)
    p = ca.SX.sym("p", structure.parameter_layout.size)
    out = outputs(x=x, w=W, p=p)
    d = out["feed_position"] - ca.vertcat(0, 0, p[idx["dish_centre_z_m"]])
    command = arc_direction(p[idx["azimuth_rad"]], p[idx["dome_zenith_rad"]], 1.0)
    phi, theta = x[lay.euler.start], x[lay.euler.start + 1]
    body_z = ca.vertcat(ca.cos(phi) * ca.sin(theta), ca.sin(phi), ca.cos(theta) * ca.cos(phi))
    first = [out["tensions"][c * structure.n_elements] for c in range(lay.n_chains)]
    y = ca.vertcat(
        x[lay.cm],
        x[lay.euler],
        out["focus_error"],
        ca.cross(d, command),
        ca.dot(d, command),
        out["feed_offset"],
        body_z,
        out["tower_deflection"],
        *first,
        out["tower_top_force"],
        out["tiedown_tension"],
    )
    return ca.Function(
        "spectral_metric_linearisation",
        [x, w, p],
        [_at_mean(e, w, W) for e in (y, ca.jacobian(y, x), ca.jacobian(y, W))],
        ["x", "w", "p"],
        ["y", "C", "D"],
    )


def _row_slices(config: AreciboConfig) -> dict[str, slice]:
    d = derive(config)
    sizes = {"chains": len(d.chains), "tiedowns": len(d.tiedowns)}
    out, start = {}, 0
    for name, size in METRIC_ROWS:
        n = sizes.get(size, size)
        out[name] = slice(start, start + n)
        start += n
    return out


def _linear_metrics(config: AreciboConfig, reference: Equilibrium, n_rows: int):
    """The run's metrics that are linear in the raw rows: names, L (metrics, rows) and offsets c, metric = L y + c
    (the definitions of :func:`arecibo_casadi.simulate.metrics.time_series_columns`, in its names)."""
    from arecibo_casadi.model.loads import group_index
    from arecibo_casadi.simulate.metrics import TOWERS, chain_label

    r = _row_slices(config)
    d = derive(config)
    names, rows, offsets = [], [], []

    def add(name, coefficients: dict, offset=0.0):
        row = np.zeros(n_rows)
        for i, v in coefficients.items():
            row[i] += v
        names.append(name)
        rows.append(row)
        offsets.append(offset)

    cm, eu = r["cm"].start, r["euler"].start
    add("error_out_fp_m", {cm + 2: 1.0}, -float(reference.cm_position_m[2]))
    for i, name in enumerate(("cm_x_m", "cm_y_m", "cm_z_m")):
        add(name, {cm + i: 1.0})
    for i, name in enumerate(("phi_rad", "theta_rad", "psi_rad")):
        add(name, {eu + i: 1.0})
    add("focus_error_m", {r["focus"].start: 1.0})
    for c, ch in enumerate(d.chains):  # in the run's column order
        add(f"first_element_tension_{chain_label(ch.name)}_n", {r["first_tension"].start + c: 1.0})
        add(f"tower_top_tension_{chain_label(ch.name)}_n", {r["top_force"].start + c: 1.0})
    for c, t in enumerate(TOWERS):
        add(f"tower_deflection_{t}_m", {r["deflection"].start + c: 1.0}, -float(reference.tower_top_deflection_m[c]))
    for k, td in enumerate(d.tiedowns):
        add(f"tiedown_tension_{chain_label(td.name)}_n", {r["tiedown"].start + k: 1.0})
    utilisation = []
    for g in group_index(config):
        kind_of, i = g["source"]
        row = (r["top_force"] if kind_of == "chain" else r["tiedown"]).start + i
        label = chain_label(g["cable"])
        add(f"tension_per_real_cable_{label}_n", {row: g["share"]})
        add(f"utilisation_{label}", {row: g["share"] / g["strength"]})
        utilisation.append(len(names) - 1)
    return names, np.array(rows), np.array(offsets), utilisation


def _magnitudes(raw: np.ndarray, r: dict, reference: Equilibrium, utilisations: np.ndarray) -> dict:
    """The magnitude metrics of :data:`MAGNITUDE_METRICS` from raw rows (rows, samples), exactly as a run computes
    them (:func:`arecibo_casadi.simulate.metrics.time_series_columns`); ``utilisations`` (groups, samples)."""
    cm = raw[r["cm"]]
    bz = raw[r["body_z"]]
    tilt = np.arctan2(np.hypot(bz[0], bz[1]), bz[2])
    cross = raw[r["pointing_cross"]]
    return {
        "error_in_fp_m": np.hypot(cm[0] - reference.cm_position_m[0], cm[1] - reference.cm_position_m[1]),
        "tilt_rad": tilt,
        "pointing_accuracy_m": cm[2] * np.tan(tilt),
        "pointing_error_arcsec": np.degrees(np.arctan2(np.linalg.norm(cross, axis=0), raw[r["pointing_dot"]][0]))
        * 3600.0,
        "feed_position_error_m": np.linalg.norm(raw[r["feed_offset"]], axis=0),
        "max_utilisation": utilisations.max(axis=0) if len(utilisations) else np.zeros(raw.shape[1]),
    }


def _linearity_warnings(res: SpectralResponse) -> list[str]:
    out = []
    sigma_u = res.turbulence.intensity * res.turbulence.sigma_ratios[0]
    if sigma_u > DRAG_LINEAR_LIMIT:
        out.append(
            f"gusts of sigma_u / U = {sigma_u:.2f} > {DRAG_LINEAR_LIMIT}: the drag's square, which the linearisation "
            "leaves out, is no longer small"
        )
    rms = res.rms
    for i, name in enumerate(res.outputs):
        if name.startswith(("tower_top_force_", "tiedown_tension_")) and res.mean[i] - SLACK_SIGMAS * rms[i] <= 0:
            out.append(
                f"{name}: mean {res.mean[i]:.4g} N - {SLACK_SIGMAS} sigma ({rms[i]:.4g} N) reaches zero: the cable "
                "goes slack within the gusts, where the linearisation cannot hold"
            )
    return out


__all__ = [
    "SpectralResponse",
    "clump_fraction",
    "linear_twin",
    "linearisation",
    "peak_factor",
    "periodic_response",
    "spectral_response",
    "transfer",
]


def periodic_response(
    config: AreciboConfig,
    field,
    equilibrium: Equilibrium,
    times_s,
    *,
    extra_damping_per_s: float = 0.0,
    rows=None,
    chunk: int = 256,
) -> np.ndarray:
    """The linearised model's periodic response to a run's own gusts, as absolute states (nx, len(times_s)), or
    only the state rows ``rows`` (a list of indices), summed ``chunk`` times at a time (the lines times the times
    would not fit in memory for a long run).

    ``field`` is the run's :class:`~arecibo_casadi.model.wind.WindField` (resolved for its duration, no ramp) and
    ``equilibrium`` its steady-wind equilibrium. With the gusts as lines, gust(t) = Re(sum_j W_j e^{i w_j t})
    (:meth:`~arecibo_casadi.model.wind.Turbulence.lines`), the linearisation dx/dt = A dx + B gust has the periodic
    solution dx(t) = Re(sum_j (i w_j - A)^-1 B W_j e^{i w_j t}), summed through A's eigen-decomposition. It is the
    state the linear part would reach after an infinite spin-up in the very same gust history (both syntheses
    repeat: the harmonics after 1/df, the series after its FFT length), so a run started at ``times_s = [0]``'s
    state has no spin-up to wait for in its linear part (issue 37 item 1): exact for a linear model, and the
    linear twin of the run in time (item 3).
    """
    lines = _gust_lines(config, field, equilibrium, extra_damping_per_s)
    picked = slice(None) if rows is None else np.asarray(rows, dtype=int)
    coefficients = lines.V[picked] @ lines.modal  # (rows, m): each line's complex amplitude in each state row
    return equilibrium.state[picked][:, None] + _sum_lines(coefficients, lines.omega, times_s, chunk)


@dataclass(frozen=True)
class _GustLines:
    """The linearisation about a steady-wind equilibrium and a run's gust lines in its modes (one eigen-solve)."""

    V: np.ndarray  #: A's eigenvectors
    modal: np.ndarray  #: (n, m): each line's complex amplitude in each mode
    omega: np.ndarray  #: the lines' angular frequencies, rad/s
    W: np.ndarray  #: (3 points, m): the lines' complex gust amplitudes (inertial, point-major)
    C: np.ndarray  #: outputs per state (output_names)
    D: np.ndarray  #: outputs per gust velocity


def _gust_lines(config, field, equilibrium, extra_damping_per_s: float = 0.0) -> _GustLines:
    field = field.placed(config)
    lam, V, VB, C, D = _modes_about(
        config, equilibrium, field.mean.vector(), extra_damping_per_s, field.points_per_cable
    )
    f, W = field.turbulence.lines(field.mean)
    omega = 2.0 * math.pi * f
    modal = (VB @ W) / (1j * omega[None, :] - lam[:, None])
    return _GustLines(V, modal, omega, W, C, D)


#: the last linearisations' modes, keyed by what they depend on (the seeds of a Monte Carlo case share one)
_MODES: dict = {}


def _modes_about(config, equilibrium, mean_vector: np.ndarray, extra_damping_per_s: float, per_cable: int = 0):
    """(eigenvalues, eigenvectors V, V^-1 B, C, D) of the linearisation about ``equilibrium`` in the mean wind
    (B and D per gust point's air velocity with ``per_cable`` points along each chain): the same for every seed of
    a case, so computed once and kept (the last few; read-only)."""
    structure = structure_of(config)
    p = np.array(equilibrium_parameters(equilibrium), dtype=float)
    p[structure.parameter_layout.index["extra_damping_per_s"]] = extra_damping_per_s
    state = np.asarray(equilibrium.state, dtype=float)
    key = (structure, per_cable, state.tobytes(), np.asarray(mean_vector, dtype=float).tobytes(), p.tobytes())
    found = _MODES.get(key)
    if found is None:
        A, B, C, D = (np.asarray(m) for m in linearisation(structure, per_cable)(state, mean_vector, p))
        lam, V = np.linalg.eig(A)
        # V^-1 B (3 columns) once, not V^-1 (B W) with a column per line (9600 for a 600 s series)
        found = (lam, V, np.linalg.solve(V, B), C, D)
        for a in found:
            a.flags.writeable = False
        if len(_MODES) >= 8:
            _MODES.pop(next(iter(_MODES)))
        _MODES[key] = found
    return found


def _sum_lines(coefficients: np.ndarray, omega: np.ndarray, times_s, chunk: int = 256) -> np.ndarray:
    """Re(sum_j c_j e^{i w_j t}) for each row of ``coefficients`` at each time, ``chunk`` times at a time; by one
    inverse FFT where the lines and the times sit on commensurate uniform grids (:func:`_sum_lines_fft`)."""
    times = np.atleast_1d(np.asarray(times_s, dtype=float))
    fast = _sum_lines_fft(coefficients, omega, times)
    if fast is not None:
        return fast
    out = np.empty((coefficients.shape[0], times.size))
    for a in range(0, times.size, chunk):
        out[:, a : a + chunk] = (coefficients @ np.exp(1j * np.outer(omega, times[a : a + chunk]))).real
    return out


def _sum_lines_fft(coefficients: np.ndarray, omega: np.ndarray, times: np.ndarray) -> np.ndarray | None:
    """The sum of :func:`_sum_lines` by one inverse FFT, or None where it does not apply.

    A gust series' lines sit at f_j = k_j df and a run's outputs at t_m = t_0 + m dt; where N = 1 / (df dt) is an
    integer, e^{2 pi i k_j df t_m} = e^{2 pi i f_j t_0} w^{k_j m} with w = e^{2 pi i / N}, so the sum over the lines
    is N times the inverse DFT of the lines' amplitudes placed at k_j mod N, read at m mod N: O(N log N) instead of
    the lines times the samples complex exponentials (6 s of a 600 s Monte Carlo run's 8 s went to those)."""
    if times.size < 64 or omega.size < 2:
        return None
    dt = float(times[1] - times[0])
    if not (dt > 0 and np.allclose(np.diff(times), dt, rtol=0.0, atol=1e-9 * dt)):
        return None
    f = omega / (2.0 * math.pi)
    df = float(np.min(np.diff(np.sort(f))))
    if not df > 0:
        return None
    k = np.rint(f / df)
    df = float(np.dot(f, k) / np.dot(k, k))  # the grid's step from every line (the smallest gap alone is rough)
    n = 1.0 / (df * dt)
    if not (np.allclose(f / df, k, rtol=0.0, atol=1e-7) and abs(n - round(n)) <= 1e-7 * n and 1 <= n <= 2**24):
        return None
    n = int(round(n))
    bins = (k.astype(np.int64)) % n
    spectrum = np.zeros((coefficients.shape[0], n), dtype=complex)
    np.add.at(spectrum.T, bins, (coefficients * np.exp(1j * omega * times[0])[None, :]).T)
    # only the real part is wanted: Re(sum_k X_k w^km) is the inverse DFT of the Hermitian (X_k + conj X_{n-k}) / 2,
    # whose half-spectrum one real inverse FFT takes (half the work of the complex one)
    half = n // 2 + 1
    hermitian = 0.5 * (spectrum[:, :half] + np.conj(spectrum[:, (n - np.arange(half)) % n]))
    full = np.fft.irfft(hermitian, n=n, axis=1) * n
    return full[:, np.arange(times.size) % n]


def linear_twin(simulation, equilibrium: Equilibrium) -> dict[str, np.ndarray]:
    """The run's linear twin (issue 37 item 3): the same gust lines through the linearised model about the run's
    steady-wind ``equilibrium``, at the run's output times, for every metric of the frequency-domain metric table
    (:meth:`SpectralResponse.metrics`, the run's names): the raw rows linearised, y0 + C dx + D gust, and each metric
    from them as :meth:`SpectralResponse.metrics` takes it (a linear metric its linear map, a magnitude evaluated on
    them as a run evaluates it; the focal plane and the towers' rest the zero-wind equilibrium's) (metric -> values).
    Exact for a linear model started in its periodic state (``start='stationary'``): the nonlinear run and its twin
    then differ by the nonlinear terms alone, seed by seed."""
    config = simulation.config
    structure = structure_of(config)
    # the run's own added damping (the twin is the run's linearisation, its periodic start the run's)
    damping = float(getattr(simulation, "extra_damping_per_s", 0.0))
    lines = _gust_lines(config, simulation.wind, equilibrium, damping)
    p = np.array(equilibrium_parameters(equilibrium), dtype=float)
    p[structure.parameter_layout.index["extra_damping_per_s"]] = damping
    mean_wind = simulation.wind.mean.vector()
    per_cable = simulation.wind.placed(config).points_per_cable
    y0, C, D = (np.asarray(m) for m in metric_linearisation(structure, per_cable)(equilibrium.state, mean_wind, p))
    # the raw rows' lines: through the states (C V modal) and straight from the gusts (D W)
    coefficients = C @ lines.V @ lines.modal + D @ lines.W
    raw = y0.ravel()[:, None] + _sum_lines(coefficients, lines.omega, simulation.times_s)
    reference = solve_equilibrium(config)  # zero wind: the focal plane and the towers' rest, as in a run
    names, L, c, util = _linear_metrics(config, reference, raw.shape[0])
    linear = L @ raw + c[:, None]
    out = dict(zip(names, linear, strict=True))
    out.update(_magnitudes(raw, _row_slices(config), reference, linear[util]))
    return out
