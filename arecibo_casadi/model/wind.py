"""Wind: the air velocity that the model's right-hand side takes as an input (m/s, inertial).

The mean wind is uniform in space, as in the thesis, and so by default are the gusts (full coherence: one gust
velocity for the whole structure). With ``Turbulence(coherence="davenport")`` the gusts differ from point to point:
the platform's and ``points_per_cable`` along each cable each get a series, correlated by Davenport's coherence
through the Cholesky factor of the points' coherence matrix (Veers 1988), and the graph reads an air velocity per
point (docs/model.md N51). Direction 0 deg blows toward +X, 90 deg toward +Y (errata 15).

* :class:`SteadyWind` is a constant wind: the input of the static equilibrium
  (the mean response) and the mean of every time-varying wind.
* :class:`Ramp` scales the whole wind from 0 at ``start_s`` to 1 at ``end_s``
  (the thesis ramps from 0.1 s to 1.1 s, section 6.9).
* :class:`Turbulence` adds gusts with a von Karman or Kaimal spectrum, built
  by the spectral representation method (a sum of harmonics with random
  phases, Shinozuka and Deodatis 1991) from a seed: either as ``harmonics``
  in the graph (smooth; the history repeats after 1/df) or as a ``series``
  synthesised by FFT over the whole run (frequency step 1 / record, so it
  never repeats within it), sampled at 1 / (10 f_max) and fed to the graph
  window by window as a piecewise-linear input (docs/model.md N39).
* :class:`WindField` is the three together; :func:`wind_expression` turns its
  numbers into an SX expression of time, so the gust history is part of the
  CasADi graph (no Python callback inside an integrator). The expression's
  parameters are the vector of :meth:`WindField.parameters`; the number of
  harmonics (or of a series window's samples, and of the gust points) is the only thing that shapes the graph.

Why von Karman by default: the thesis's turbulence came from the LAR aerostat
model (its ref. [6]) and is not specified beyond "turbulence intensity, scale
length, and spectra". Von Karman's is the spectrum of isotropic turbulence
(one length scale gives consistent longitudinal, lateral and vertical
spectra, with the -5/3 inertial range); it is the form aeronautical
simulation uses. Kaimal's (IEC 61400-1 ed. 3 constants) fits measured
near-ground boundary-layer turbulence and is offered for that use.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from arecibo_casadi.config.fields import ConfigError, check_range

SPECTRA = ("von_karman", "kaimal")
#: how the gusts are made: "harmonics" in the graph, a "series" fed as an input, or "auto": harmonics where their
#: history does not repeat within the run (period 1/df >= duration), else a series
SYNTHESES = ("auto", "harmonics", "series")
#: the gusts' spatial coherence: "full" (one gust velocity for the whole structure, the thesis's) or "davenport"
#: (coh(d, f) = exp(-C f d / U) between points d apart: Davenport 1962, "The response of slender, line-like
#: structures to a gusty wind", Proc. ICE 23; docs/model.md N51)
COHERENCES = ("full", "davenport")
#: Davenport's decay constant C: IEC 61400-1 ed. 3's coherence of the longitudinal gusts, exp(-12 sqrt((f d / U)^2
#: + (0.12 d / L_c)^2)), without its low-frequency term (which only lowers the coherence below 0.01 Hz)
DAVENPORT_DECAY = 12.0
#: added to the coherence matrix's diagonal before its Cholesky factor: it is singular as f -> 0 (every point one
#: gust), and this adds 1e-12 of each point's variance as independent noise
COHERENCE_NUGGET = 1e-12
#: samples of a series before its first and after its last needed time (the window's margins)
SERIES_PAD = 4
#: samples a chunk's window holds beyond the chunk itself (the interpolation's neighbours at both ends)
WINDOW_MARGIN = 4
#: a series is one period of an FFT this many times its record long: its frequency step 1 / (8 record) resolves a
#: resonance narrower than 1 / record (a lightly damped mode), which a step of 1 / record would miss or hit by
#: chance (N39)
SERIES_OVERSAMPLING = 8
#: ... up to this many samples (3 components of 8 bytes: 200 MB); a longer record gets a step of 1 / record at most
SERIES_MAX_SAMPLES = 2**23


@dataclass(frozen=True, slots=True, kw_only=True)
class SteadyWind:
    """A constant horizontal wind of ``speed_m_s`` blowing toward ``direction_deg``."""

    speed_m_s: float = 0.0
    direction_deg: float = 0.0

    def __post_init__(self):
        check_range("wind.speed_m_s", self.speed_m_s, 0.0, 150.0, lo_open=False)
        check_range("wind.direction_deg", self.direction_deg, -360.0, 360.0, lo_open=False)

    def vector(self) -> np.ndarray:
        """Air velocity (3,), m/s."""
        a = math.radians(self.direction_deg)
        return np.array([self.speed_m_s * math.cos(a), self.speed_m_s * math.sin(a), 0.0])

    def axes(self) -> np.ndarray:
        """Rows: longitudinal (along the wind), lateral (horizontal, to its left), vertical unit vectors."""
        a = math.radians(self.direction_deg)
        return np.array([[math.cos(a), math.sin(a), 0.0], [-math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])


CALM = SteadyWind()


@dataclass(frozen=True, slots=True, kw_only=True)
class Ramp:
    """Linear ramp of the whole wind from zero at ``start_s`` to full at ``end_s`` (s)."""

    start_s: float = 0.1
    end_s: float = 1.1

    def __post_init__(self):
        check_range("ramp.start_s", self.start_s, 0.0, 1e6, lo_open=False)
        if not (math.isfinite(self.end_s) and self.end_s > self.start_s):
            raise ConfigError("ramp.end_s", self.end_s, f"a finite time > ramp.start_s = {self.start_s}")

    def factor(self, t):
        """Ramp factor at time(s) t, in [0, 1] (numpy)."""
        return np.clip((np.asarray(t, dtype=float) - self.start_s) / (self.end_s - self.start_s), 0.0, 1.0)


#: (lateral, vertical) over longitudinal ratios of standard deviation and of length scale, per spectrum
_SPECTRUM_RATIOS = {
    # isotropic: equal sigmas; lateral and vertical integral scales half the longitudinal one
    "von_karman": {"sigma": (1.0, 1.0), "length": (0.5, 0.5)},
    # IEC 61400-1 ed. 3: sigma_v = 0.8, sigma_w = 0.5 sigma_u; L_v = 2.7, L_w = 0.66 over L_u = 8.1 Lambda
    "kaimal": {"sigma": (0.8, 0.5), "length": (2.7 / 8.1, 0.66 / 8.1)},
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Turbulence:
    """Gusts on top of the mean wind.

    ``intensity`` is sigma_u over the mean speed; ``length_scale_m`` the
    longitudinal integral length scale L_u. The lateral and vertical standard
    deviations and length scales follow the spectrum's standard ratios unless
    ``lateral_ratio``/``vertical_ratio`` (of sigma) are given. The gusts are a
    sum of ``n_harmonics`` harmonics per component at frequencies
    (j - 1/2 + jitter) df up to ``max_frequency_hz``, with random phases from
    ``seed``; the history repeats after 1/df (see :meth:`frequencies_hz`).

    ``synthesis = "series"`` makes the gusts instead as one series over ``record_s`` seconds (the run's duration,
    set by :func:`~arecibo_casadi.simulate.simulate` when left out) at the frequencies k / record: no repetition
    within the run, at a graph cost that does not grow with it (:meth:`series`). ``"auto"`` (default) picks
    ``"harmonics"`` where their period covers the run, so runs up to 1/df keep their harmonics.
    """

    intensity: float = 0.1
    length_scale_m: float = 150.0
    spectrum: str = "von_karman"
    seed: int = 0
    n_harmonics: int = 200
    max_frequency_hz: float = 2.0
    lateral_ratio: float | None = None
    vertical_ratio: float | None = None
    synthesis: str = "auto"
    record_s: float | None = None
    coherence: str = "full"
    coherence_decay: float = DAVENPORT_DECAY
    points_per_cable: int = 1
    #: the gust points (inertial m, the platform's first) where coherence is "davenport": set for a configuration
    #: by :meth:`WindField.placed` (:func:`~arecibo_casadi.model.geometry.gust_points_m`)
    points_m: tuple = ()

    def __post_init__(self):
        # 0 is no turbulence: leave the gusts out (issue 38 item 9: a case table took 0, which the CLI refuses)
        check_range("turbulence.intensity", self.intensity, 0.0, 1.0)
        check_range("turbulence.length_scale_m", self.length_scale_m, 0.0, 1e5)
        if self.spectrum not in SPECTRA:
            raise ConfigError("turbulence.spectrum", self.spectrum, "one of " + ", ".join(SPECTRA))
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ConfigError("turbulence.seed", self.seed, "an integer >= 0")
        if not (isinstance(self.n_harmonics, int) and 1 <= self.n_harmonics <= 5000):
            raise ConfigError("turbulence.n_harmonics", self.n_harmonics, "an integer in [1, 5000]")
        check_range("turbulence.max_frequency_hz", self.max_frequency_hz, 0.0, 100.0)
        for name in ("lateral_ratio", "vertical_ratio"):
            value = getattr(self, name)
            if value is not None:
                check_range(f"turbulence.{name}", value, 0.0, 10.0, lo_open=False)
        if self.synthesis not in SYNTHESES:
            raise ConfigError("turbulence.synthesis", self.synthesis, "one of " + ", ".join(SYNTHESES))
        if self.record_s is not None:
            check_range("turbulence.record_s", self.record_s, 0.0, 1.0e7)
        if self.coherence not in COHERENCES:
            raise ConfigError("turbulence.coherence", self.coherence, "one of " + ", ".join(COHERENCES))
        check_range("turbulence.coherence_decay", self.coherence_decay, 0.0, 1000.0, lo_open=False)
        if not (isinstance(self.points_per_cable, int) and not isinstance(self.points_per_cable, bool)):
            raise ConfigError("turbulence.points_per_cable", self.points_per_cable, "an integer >= 1")
        check_range("turbulence.points_per_cable", self.points_per_cable, 1, 1000, lo_open=False)
        if self.coherence == "davenport" and self.synthesis == "harmonics":
            raise ConfigError(
                "turbulence.synthesis", self.synthesis, "series or auto with coherent gusts (a series per point)"
            )
        # read back from a file the points are lists: hashable tuples (the series are cached by turbulence)
        points = tuple(tuple(float(c) for c in point) for point in self.points_m)
        if any(len(point) != 3 for point in points):
            raise ConfigError("turbulence.points_m", self.points_m, "points of 3 coordinates, m")
        object.__setattr__(self, "points_m", points)

    @property
    def coherent(self) -> bool:
        """Whether the gusts differ from point to point (coherence "davenport")."""
        return self.coherence != "full"

    @property
    def n_points(self) -> int:
        """Gust points: 1 for full coherence, else those placed (0 until :meth:`WindField.placed`)."""
        return len(self.points_m) if self.coherent else 1

    @property
    def graph_points_per_cable(self) -> int:
        """Gust points along each chain in the graph: ``points_per_cable`` for coherent gusts, 0 (one gust for the
        whole structure) for full coherence, whatever ``points_per_cable`` says."""
        return self.points_per_cable if self.coherent else 0

    def coherence_factor(self, f_hz, mean_speed_m_s: float) -> np.ndarray:
        """Cholesky factors L (n_f, points, points) of the points' coherence matrices, coh = L L^T, at each
        frequency (the same for the three components; Veers 1988, SAND88-0152: point p's gust is
        sum_r L_pr of independent unit gusts r). coh_pq(f) = exp(-C f d_pq / U), d the points' distance."""
        if not self.points_m:
            raise ValueError("coherent gusts need their points: WindField.placed(config)")
        pts = np.asarray(self.points_m)
        d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        coh = np.exp(-self.coherence_decay * f[:, None, None] * d[None, :, :] / mean_speed_m_s)
        coh = coh + COHERENCE_NUGGET * np.eye(len(pts))[None, :, :]
        return np.linalg.cholesky(coh)

    def resolved(self, duration_s: float) -> Turbulence:
        """This turbulence for a run of ``duration_s``: "auto" decided, a series' record at least the run."""
        kind = self.synthesis
        if kind == "auto":
            covers = self.period_s >= duration_s * (1.0 - 1e-12)
            kind = "harmonics" if covers and not self.coherent else "series"
        if kind == "harmonics":
            return replace(self, synthesis=kind, record_s=None)
        if self.record_s is not None and self.record_s < duration_s * (1.0 - 1e-12):
            raise ConfigError("turbulence.record_s", self.record_s, f"at least the run's duration {duration_s:g} s")
        return replace(self, synthesis=kind, record_s=float(duration_s) if self.record_s is None else self.record_s)

    @property
    def sample_step_s(self) -> float:
        """The step of a series, s: 1 / (10 f_max), so linear interpolation keeps 97 % of the amplitude at f_max
        (sinc^2 (f h)) and the images above the Nyquist frequency 5 f_max carry none of the spectrum."""
        return 1.0 / (10.0 * self.max_frequency_hz)

    def series_frequencies(self) -> tuple[np.ndarray, np.ndarray, int]:
        """(frequencies k df (m,), their bins' edges (m + 1,), samples n) of the series: n h is
        :data:`SERIES_OVERSAMPLING` times the record and its margins, df = 1 / (n h); the first bin reaches down to
        0, the last is cut at f_max."""
        if self.record_s is None:
            raise ValueError("a series needs its record length: Turbulence.resolved(duration_s)")
        h = self.sample_step_s
        n_record = int(math.ceil(self.record_s / h - 1e-9)) + 2 * SERIES_PAD
        n = max(n_record, min(SERIES_OVERSAMPLING * n_record, SERIES_MAX_SAMPLES))
        n += n % 2
        df = 1.0 / (n * h)
        k = np.arange(1, min(n // 2, int(math.floor(self.max_frequency_hz / df + 1e-9)) + 1))
        edges = np.concatenate([[0.0], np.minimum((k + 0.5) * df, self.max_frequency_hz)])
        return k * df, edges, n

    def series(self, mean: SteadyWind) -> tuple[float, float, np.ndarray]:
        """(time of the first sample, step h, samples (3 points, n) in inertial axes, point-major, m/s) of the gust
        series (coherent gusts: one series per point, :meth:`lines`' amplitudes; else one, 3 rows).

        The same spectral representation as :meth:`harmonics`, on the FFT's grid: component k is
        sum_j A_kj cos(2 pi f_j (t - t_0) + phi_kj), f_j = j df, A_kj = sqrt(2 var_kj) (the exact variance of
        bin j), phases uniform from the seed, evaluated at every sample by one inverse FFT. Its variance over its
        period n h is the target's exactly; the run reads its first record_s seconds, an eighth of the period.
        """
        f, edges, n = self.series_frequencies()
        h = self.sample_step_s
        k = np.rint(f * n * h).astype(int)
        if self.coherent:
            local = self._local_amplitudes(mean, f, edges)  # (3, points, m)
            spectrum = np.zeros(local.shape[:2] + (n // 2 + 1,), dtype=complex)
            spectrum[:, :, k] = 0.5 * n * local
            local = np.fft.irfft(spectrum, n, axis=2)
            axes = mean.axes()
            return -SERIES_PAD * h, h, np.concatenate([axes.T @ local[:, q, :] for q in range(local.shape[1])])
        var = self.bin_variances(mean, edges)
        phases = self._series_phases(var.shape)
        spectrum = np.zeros((3, n // 2 + 1), dtype=complex)
        spectrum[:, k] = 0.5 * n * np.sqrt(2.0 * var) * np.exp(1j * phases)
        local = np.fft.irfft(spectrum, n, axis=1)  # x_m = sum_j A_j cos(2 pi j m / n + phi_j)
        return -SERIES_PAD * h, h, mean.axes().T @ local

    def _local_amplitudes(self, mean: SteadyWind, f: np.ndarray, edges: np.ndarray) -> np.ndarray:
        """The series' complex amplitudes A e^{i phi} at its first sample, (3 components, points, m) in the wind's
        axes. Point 0's independent gust r = 0 has the phases of full coherence (so a coherence that tends to 1
        tends to today's series); the other r draw theirs from a second stream."""
        var = self.bin_variances(mean, edges)
        first = np.sqrt(2.0 * var) * np.exp(1j * self._series_phases(var.shape))
        n_p = self.n_points
        rng = np.random.default_rng([self.seed, 4])
        rest = np.exp(1j * rng.uniform(0.0, 2.0 * math.pi, (3, n_p - 1, var.shape[1])))
        unit = np.concatenate([first[:, None, :], np.sqrt(2.0 * var)[:, None, :] * rest], axis=1)  # (3, r, m)
        factor = self.coherence_factor(f, mean.speed_m_s)  # (m, p, r)
        return np.einsum("jpr,krj->kpj", factor, unit)

    def _series_phases(self, shape) -> np.ndarray:
        return np.random.default_rng([self.seed, 3]).uniform(0.0, 2.0 * math.pi, shape)

    def lines(self, mean: SteadyWind) -> tuple[np.ndarray, np.ndarray]:
        """The gusts as spectral lines: (frequencies (m,) Hz, complex amplitudes (3 points, m) in inertial axes,
        point-major (3 rows for full coherence), m/s) with
        gust(t) = Re(sum_j W_j exp(2 pi i f_j t)), for either synthesis (a resolved one): the very history a run
        gets, as harmonics (its seed's frequencies and phases) or as the series' FFT lines (its phases, shifted to
        t = 0; the run interpolates the series linearly, which keeps sinc^2(f h) of a line's power, 97 % at f_max).
        """
        if self.synthesis == "harmonics":
            f, a, b = self.harmonics(mean)
            return f, a - 1j * b  # a cos wt + b sin wt = Re((a - i b) e^{iwt})
        if self.synthesis != "series":
            raise ValueError("the gusts' lines need a resolved synthesis: Turbulence.resolved(duration_s)")
        f, edges, _ = self.series_frequencies()
        t0 = -SERIES_PAD * self.sample_step_s  # the series' first sample: A cos(2 pi f (t - t0) + phi)
        if self.coherent:
            local = self._local_amplitudes(mean, f, edges) * np.exp(-2j * math.pi * f * t0)
            return f, np.concatenate([mean.axes().T @ local[:, q, :] for q in range(local.shape[1])])
        var = self.bin_variances(mean, edges)
        local = np.sqrt(2.0 * var) * np.exp(1j * (self._series_phases(var.shape) - 2.0 * math.pi * f[None, :] * t0))
        return f, mean.axes().T @ local

    def bin_variances(self, mean: SteadyWind, edges: np.ndarray) -> np.ndarray:
        """The spectrum's integral over each bin [edges_j, edges_j+1], (3, m), (m/s)^2 (trapezoid, 64 points).

        The same for every seed: computed once per (spectrum, mean speed, bins) and shared, read-only (a series
        of 600 s has 9600 bins: 74 ms a call, three calls a Monte Carlo seed)."""
        edges = np.ascontiguousarray(edges, dtype=float)
        return _bin_variances(replace(self, seed=0), float(mean.speed_m_s), edges.tobytes())

    def _bin_variances_now(self, speed_m_s: float, edges: np.ndarray) -> np.ndarray:
        fine = np.linspace(0.0, 1.0, 65)
        grid = edges[:-1, None] + np.diff(edges)[:, None] * fine[None, :]
        out = np.empty((3, len(edges) - 1))
        for c in range(3):
            # numpy's trapezoid: scipy.integrate would cost 0.3 s of start-up
            out[c] = np.trapezoid(self.spectrum_density(grid, speed_m_s, c), grid, axis=1)
        return out

    @property
    def sigma_ratios(self) -> tuple[float, float, float]:
        lat, ver = _SPECTRUM_RATIOS[self.spectrum]["sigma"]
        return (
            1.0,
            lat if self.lateral_ratio is None else self.lateral_ratio,
            ver if self.vertical_ratio is None else self.vertical_ratio,
        )

    @property
    def length_scales_m(self) -> tuple[float, float, float]:
        lat, ver = _SPECTRUM_RATIOS[self.spectrum]["length"]
        return (self.length_scale_m, lat * self.length_scale_m, ver * self.length_scale_m)

    @property
    def frequency_step_hz(self) -> float:
        return self.max_frequency_hz / self.n_harmonics

    @property
    def period_s(self) -> float:
        """The gust history's repeat period 1/df (the jitter makes it only nearly periodic), s."""
        return 1.0 / self.frequency_step_hz

    def spectrum_density(self, f_hz, mean_speed_m_s: float, component: int):
        """One-sided power spectral density S(f) of component 0 (u), 1 (v) or 2 (w), (m/s)^2/Hz.

        Von Karman: S_u = 4 s^2 (L/U) / (1 + 70.8 n^2)^(5/6),
        S_v,w = 4 s^2 (L/U) (1 + 755.2 n^2) / (1 + 283.2 n^2)^(11/6), n = f L / U.
        Kaimal: S = 4 s^2 (L/U) / (1 + 6 n)^(5/3). Each integrates to s^2 over 0..inf.
        """
        f = np.asarray(f_hz, dtype=float)
        if mean_speed_m_s <= 0.0:
            return np.zeros_like(f)
        sigma = self.intensity * mean_speed_m_s * self.sigma_ratios[component]
        length = self.length_scales_m[component]
        scale = length / mean_speed_m_s
        n = f * scale
        if self.spectrum == "kaimal":
            return 4.0 * sigma**2 * scale / (1.0 + 6.0 * n) ** (5.0 / 3.0)
        if component == 0:
            return 4.0 * sigma**2 * scale / (1.0 + 70.8 * n**2) ** (5.0 / 6.0)
        return 4.0 * sigma**2 * scale * (1.0 + 755.2 * n**2) / (1.0 + 283.2 * n**2) ** (11.0 / 6.0)

    def frequencies_hz(self) -> np.ndarray:
        """Harmonic frequencies (j - 1/2 + u_j) df, u_j uniform in (-1/4, 1/4) from the seed."""
        rng = np.random.default_rng([self.seed, 1])
        j = np.arange(1, self.n_harmonics + 1)
        return (j - 0.5 + rng.uniform(-0.25, 0.25, self.n_harmonics)) * self.frequency_step_hz

    def band_variances(self, mean: SteadyWind) -> np.ndarray:
        """Variance of each harmonic's frequency bin [(j-1) df, j df], (3, n), (m/s)^2.

        The exact band integral of the spectrum (trapezoid on 64 points per bin), not S(f_j) df: the von
        Karman and Kaimal spectra are peaked at f = 0 (half the variance lies below 0.01 Hz at 10 m/s and
        L = 150 m), so a midpoint value would make the variance depend on the seed's jitter.
        """
        return self.bin_variances(mean, np.arange(self.n_harmonics + 1) * self.frequency_step_hz)

    def harmonics(self, mean: SteadyWind) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(frequencies (n,), cosine and sine amplitudes (3, n) in inertial axes), m/s.

        Component k of the gust along the wind axes is sum_j A_kj cos(2 pi f_j t + phi_kj) with
        A_kj = sqrt(2 var_kj) (the bin's variance, :meth:`band_variances`), phases uniform from the seed.
        """
        f = self.frequencies_hz()
        rng = np.random.default_rng([self.seed, 2])
        phases = rng.uniform(0.0, 2.0 * math.pi, (3, self.n_harmonics))
        amp = np.sqrt(2.0 * self.band_variances(mean))
        a_local, b_local = amp * np.cos(phases), -amp * np.sin(phases)  # A cos(wt + phi) = a cos wt + b sin wt
        axes = mean.axes()  # rows: longitudinal, lateral, vertical in inertial coordinates
        return f, axes.T @ a_local, axes.T @ b_local

    def target_sigma_m_s(self, mean: SteadyWind) -> np.ndarray:
        """Standard deviation of each component (u, v, w) that the harmonics carry: sqrt(sum of A^2 / 2)."""
        return np.sqrt(self.band_variances(mean).sum(axis=1))


@dataclass(frozen=True, slots=True, kw_only=True)
class WindField:
    """Mean wind, optional ramp, optional turbulence: the wind of a time-domain run."""

    mean: SteadyWind = field(default_factory=SteadyWind)
    ramp: Ramp | None = field(default_factory=Ramp)
    turbulence: Turbulence | None = None

    @property
    def is_series(self) -> bool:
        """Whether the gusts are a series fed window by window (a field :meth:`resolved` for its run)."""
        return self.turbulence is not None and self.turbulence.synthesis == "series"

    @property
    def n_harmonics(self) -> int:
        """Gust harmonics in the graph (0 for a series)."""
        return 0 if self.turbulence is None or self.is_series else self.turbulence.n_harmonics

    def resolved(self, duration_s: float) -> WindField:
        """This field for a run of ``duration_s`` (:meth:`Turbulence.resolved`)."""
        if self.turbulence is None:
            return self
        return replace(self, turbulence=self.turbulence.resolved(duration_s))

    def placed(self, config) -> WindField:
        """This field with coherent gusts' points placed on ``config``'s structure
        (:func:`~arecibo_casadi.model.geometry.gust_points_m`); unchanged without them."""
        turbulence = placed(self.turbulence, config)
        return self if turbulence is self.turbulence else replace(self, turbulence=turbulence)

    @property
    def n_points(self) -> int:
        """Gust points the run's graph reads (1: one gust for the whole structure)."""
        return 1 if self.turbulence is None else self.turbulence.n_points

    @property
    def points_per_cable(self) -> int:
        """Gust points along each chain in the graph (0: one gust for the whole structure)."""
        return self.turbulence.graph_points_per_cable if self.turbulence is not None else 0

    def window_samples(self, chunk_s: float) -> int:
        """Samples of the series window that covers a chunk of ``chunk_s`` seconds (0 without a series)."""
        if not self.is_series:
            return 0
        return int(math.ceil(chunk_s / self.turbulence.sample_step_s - 1e-9)) + WINDOW_MARGIN

    def window_covers(self, n_window: int, chunk_s: float) -> bool:
        """Whether a window of ``n_window`` samples covers a chunk of ``chunk_s`` seconds (:meth:`window_samples`'s
        inverse)."""
        return chunk_s <= (n_window - WINDOW_MARGIN) * self.turbulence.sample_step_s * (1 + 1e-9)

    def kinks(self, t_offset_s: float = 0.0) -> tuple[float, float] | None:
        """(first, spacing) s of the times where the gusts' slope jumps, in the time of a chunk that starts at
        ``t_offset_s``: a series' samples, which the graph interpolates linearly; None for smooth gusts (harmonics,
        none). The ramp's two corners are left out: two rejected steps a run."""
        if not self.is_series:
            return None
        t0, h, _ = self._series
        return t0 - t_offset_s, h

    @property
    def _series(self) -> tuple[float, float, np.ndarray]:
        return _series_of(self.turbulence, self.mean)

    def parameters(self, t_start_s: float = 0.0, n_window: int = 0) -> np.ndarray:
        """The vector that :func:`wind_expression` takes: mean (3), ramp (start, end), then the harmonics, or for a
        series the window of ``n_window`` samples that covers ``t_start_s`` on (its first time, step, samples)."""
        ramp = (-2.0, -1.0) if self.ramp is None else (self.ramp.start_s, self.ramp.end_s)
        parts = [self.mean.vector(), np.array(ramp)]
        if self.is_series:
            t0, h, samples = self._series
            if n_window < 2:
                raise ValueError("a series is fed by windows: give n_window (WindField.window_samples)")
            first = max(0, int(math.floor((t_start_s - t0) / h)) - 1)
            if first + n_window > samples.shape[1]:
                raise ValueError(
                    f"the series ends at {t0 + (samples.shape[1] - 1) * h:g} s: a window from "
                    f"{t_start_s:g} s of {n_window} samples lies beyond it"
                )
            parts += [[t0 + first * h, h], samples[:, first : first + n_window].ravel()]
            if self.n_points > 1:  # the mean at every point: each point's air velocity is its own
                parts[0] = np.tile(parts[0], self.n_points)
        elif self.turbulence is not None:
            f, a, b = self.turbulence.harmonics(self.mean)
            parts += [f, a.ravel(), b.ravel()]
        return np.concatenate(parts)

    def velocity(self, t, point: int = 0) -> np.ndarray:
        """Air velocity at times t (numpy, shape (len(t), 3)): the same formula as the graph's, at gust ``point``
        (0: the platform's, and the whole structure's without coherent gusts)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = np.tile(self.mean.vector(), (len(t), 1))
        if self.is_series:
            t0, h, samples = self._series
            grid = t0 + h * np.arange(samples.shape[1])
            w = w + np.column_stack([np.interp(t, grid, samples[3 * point + c]) for c in range(3)])
        elif self.turbulence is not None:
            f, a, b = self.turbulence.harmonics(self.mean)
            arg = 2.0 * math.pi * np.outer(t, f)
            w = w + np.cos(arg) @ a.T + np.sin(arg) @ b.T
        if self.ramp is not None:
            w = w * self.ramp.factor(t)[:, None]
        return w


def coherence_text(turbulence: Turbulence | None) -> str:
    """The gusts' coherence in words, for a report's or a command's header."""
    if turbulence is None or not turbulence.coherent:
        return "one gust for the whole structure"
    return (
        f"Davenport coherence (C = {turbulence.coherence_decay:g}) over {turbulence.n_points} gust points "
        f"({turbulence.points_per_cable} per cable)"
    )


def placed(turbulence: Turbulence | None, config) -> Turbulence | None:
    """``turbulence`` with its coherent gusts' points on ``config``'s structure (unchanged for full coherence)."""
    if turbulence is None or not turbulence.coherent:
        return turbulence
    from arecibo_casadi.model.geometry import gust_points_m

    points = tuple(tuple(float(c) for c in pt) for pt in gust_points_m(config, turbulence.points_per_cable))
    return turbulence if points == turbulence.points_m else replace(turbulence, points_m=points)


@functools.lru_cache(maxsize=32)
def _bin_variances(turbulence: Turbulence, speed_m_s: float, edges: bytes) -> np.ndarray:
    """:meth:`Turbulence.bin_variances` of a seedless ``turbulence``, cached (read-only)."""
    out = turbulence._bin_variances_now(speed_m_s, np.frombuffer(edges, dtype=float))
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=8)
def _series_of(turbulence: Turbulence, mean: SteadyWind) -> tuple[float, float, np.ndarray]:
    """The series of a resolved turbulence, made once per (turbulence, mean) and process (an FFT of the record)."""
    return turbulence.series(mean)


def n_wind_parameters(n_harmonics: int, n_window: int = 0, n_points: int = 1) -> int:
    """The length of the wind parameters: mean (3 per gust point) and ramp, 7 per harmonic, a window's start, step
    and samples (3 per point)."""
    return 3 * n_points + 2 + (7 * n_harmonics if n_harmonics else 0) + (2 + 3 * n_points * n_window if n_window else 0)


@functools.lru_cache(maxsize=8)
def _window_interpolant(n_window: int, n_values: int = 3) -> ca.Function:
    """Piecewise-linear interpolation (``n_values`` components) on the grid 0..n_window-1, its values a parameter."""
    name = "gust_window" if n_values == 3 else f"gust_window_{n_values}"
    return ca.interpolant(name, "linear", [list(range(n_window))], n_values)


def wind_expression(t: ca.SX, theta: ca.SX, n_harmonics: int, n_window: int = 0, n_points: int = 1) -> ca.SX:
    """SX air velocity (3 per gust point, point-major) at time ``t`` from the parameters ``theta`` of
    :meth:`WindField.parameters` (``n_points`` > 1: coherent gusts, a series per point).

    The ramp factor is clip((t - start) / (end - start), 0, 1); a field without
    ramp stores (start, end) = (-2, -1), which gives 1 for every t >= 0. A series window (``n_window`` samples
    from time t_w at step h) is interpolated linearly in (t - t_w) / h, as ``numpy.interp`` in :meth:`velocity`.
    """
    m = 3 * n_points
    mean = theta[0:m]
    start, end = theta[m], theta[m + 1]
    w = mean
    o = m + 2
    if n_harmonics:
        n = n_harmonics
        f = theta[o : o + n]
        a = ca.reshape(theta[o + n : o + 4 * n], n, 3).T  # numpy's row-major (3, n) ravel, read back
        b = ca.reshape(theta[o + 4 * n : o + 7 * n], n, 3).T
        arg = 2.0 * math.pi * f * t
        w = w + ca.mtimes(a, ca.cos(arg)) + ca.mtimes(b, ca.sin(arg))
    if n_window:
        t_w, h = theta[o], theta[o + 1]
        # numpy's row-major (3 points, n) ravel, read back as the interpolant's values (a sample's rows first)
        values = ca.vec(ca.reshape(theta[o + 2 : o + 2 + m * n_window], n_window, m).T)
        w = w + _window_interpolant(n_window, m)((t - t_w) / h, values)
    ramp = ca.fmin(ca.fmax((t - start) / (end - start), 0.0), 1.0)
    return ramp * w
