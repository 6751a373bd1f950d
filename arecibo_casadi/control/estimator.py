"""What the observatory's sensors read, and the Kalman filter that gives a controller its state from them (issue 36
item 3; docs/model.md N46).

The perfect-state reference (no estimator) hands a controller the mean of the true outputs since its last decision.
With an :class:`Estimator` the controller reads instead what the observatory could read:

* the **distomats**: the heights of the platform's three corners (the tiedowns' tops), one reading every
  ``distomat_period_s`` (2 minutes), each with a random error of ``distomat_sigma_m`` (about 1 mm: issue 36's
  figures for the observatory's laser rangefinders);
* the **load cells**: each corner's tiedown tension at every output time of the run (the observatory's about once
  a second), each with a random error of ``load_cell_sigma_n`` (no figure was found: 0.1 kips is an assumption);
* the temperature and the commanded pointing, as known inputs (the run's schedule).

The filter's state is the vector of :func:`estimate_vector` (focus error, roll, pitch, each corner's tension, the
centre's height, the pointing error, each corner's height). Its prediction is the quasi-static model's: between
decisions the state moves as the model's static state moves with the known schedule and the jacks' strokes,

    v_k^- = v_{k-1} + [v_model(p(t_k)) - v_model(p(t_{k-1}))],     P_k^- = P_{k-1} + Q (t_k - t_{k-1}),

and what the model does not know is a random walk along physical directions: a drift of the cables' temperature
(``temperature_walk_k``, K per root hour, along the configuration's per-kelvin direction) and of each corner's
cable length (``length_walk_m``, m per root hour, along that corner's stroke), ``Q = Gamma S Gamma^T`` with
``Gamma`` the static outputs' sensitivities to them (central differences at the start). The update is the
textbook Kalman filter's (Joseph form) with the load cells' mean over the period (variance sigma^2 / n) and the
latest distomat reading, if one was taken in the period; each reading is older than the decision (the load cells'
mean by half a period, the distomats' by its age), and the model's change over the period, taken as linear in
time, brings it to the decision's time.

In wind the platform vibrates (0.1-0.5 Hz, millimetres): a distomat reading is an instant of it, and the load
cells' mean over a period keeps its slow part, errors that neither sensor's own figure contains and that the
filter cannot know beforehand. Each channel's error variance is therefore matched to its innovations (covariance
matching, Mehra 1970, IEEE Trans. Autom. Control 15(2)): over the last ``adapt_window`` updates of a channel, where
the innovations' normalised square sum exceeds its chi-square 99 % quantile (the filter's own expectation, sensor
errors alone), the channel's variance gains the excess, mean(e^2 - H P H^T - R_sensor); otherwise nothing (in calm
air the filter is the textbook one). Docs/model.md N50.

The estimate is of the quasi-static state (what a controller of jacks that move over minutes can act on), so its
error is logged against the true state's mean over the period brought to the decision's time (by half the
model's change over the period, as the load cells' mean is), and, apart, against the instantaneous truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from arecibo_casadi.control.jacks import KIP_N, measure, output_vector
from arecibo_casadi.errors import ConfigError

HOUR_S = 3600.0
#: the innovations' chi-square quantile above which a channel's variance is matched to them (N50)
ADAPT_QUANTILE = 0.99


@dataclass(frozen=True)
class Sensors:
    """The observatory's sensors (see the module docstring): the distomats' period (s) and error (m, one sigma),
    the load cells' error (N, one sigma, per reading per corner); ``seed`` draws the readings' errors."""

    distomat_period_s: float = 120.0
    distomat_sigma_m: float = 1.0e-3
    load_cell_sigma_n: float = 0.1 * KIP_N
    seed: int = 0

    def __post_init__(self):
        for name, hi in (("distomat_period_s", 86400.0), ("distomat_sigma_m", 1.0), ("load_cell_sigma_n", 1e6)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and 0 < v <= hi):
                raise ConfigError(f"sensors.{name}", v, f"a finite number in (0, {hi:g}]")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError("sensors.seed", self.seed, "an integer >= 0")


def estimate_vector(system, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The filter's state of a state ``x`` at parameters ``p``: :func:`~.jacks.output_vector` (focus error m, roll
    and pitch rad, each corner's tension N), then the centre's height (m), the pointing error (rad) and each
    corner's height (m)."""
    seen = measure(system, x, p)
    corners = np.asarray(system.outputs(x=x, w=np.zeros(3), p=p)["tiedown_top_position"]).reshape(-1, 3)
    return np.concatenate([output_vector(seen), [seen["height_m"], seen["pointing_rad"]], corners[:, 2]])


def as_seen(v: np.ndarray, n: int) -> dict:
    """A filter state as a controller reads a :func:`~.jacks.measure` dict."""
    return {
        "height_m": float(v[3 + n]),
        "focus_m": float(v[0]),
        "pointing_rad": float(v[4 + n]),
        "roll_rad": float(v[1]),
        "pitch_rad": float(v[2]),
        "tiedown_n": np.asarray(v[3 : 3 + n], dtype=float),
    }


def kalman_update(v: np.ndarray, P: np.ndarray, H: np.ndarray, R: np.ndarray, y: np.ndarray):
    """The Kalman filter's measurement update of (v, P) by readings ``y = H v + e``, ``e ~ N(0, R)``, in Joseph
    form (P stays symmetric and positive semi-definite): (v, P) after."""
    S = H @ P @ H.T + R
    K = np.linalg.solve(S, H @ P).T
    v = v + K @ (y - H @ v)
    IKH = np.eye(len(v)) - K @ H
    P = IKH @ P @ IKH.T + K @ R @ K.T
    return v, 0.5 * (P + P.T)


@dataclass
class Estimator:
    """The filter (see the module docstring); :meth:`prepare` before a run, then :meth:`observe` at every output
    time and :meth:`estimate` at every decision."""

    sensors: Sensors = field(default_factory=Sensors)
    #: the random walk of the cables' temperature that the model does not know, K per root hour
    temperature_walk_k: float = 0.5
    #: the random walk of each corner's cable length that the model does not know, m per root hour
    length_walk_m: float = 1.0e-3
    #: the start's uncertainty: of the temperature (K) and of each corner's length (m), one sigma
    initial_temperature_k: float = 0.5
    initial_length_m: float = 1.0e-3
    #: the updates over which each channel's variance is matched to its innovations (0: the sensors' figures only)
    adapt_window: int = 10
    # set by prepare
    Gamma: np.ndarray | None = None
    H: np.ndarray | None = None
    log: list = field(default_factory=list)

    def __post_init__(self):
        a = self.adapt_window
        if not (isinstance(a, int) and not isinstance(a, bool) and 0 <= a <= 10000):
            raise ConfigError("estimator.adapt_window", a, "an integer in [0, 10000] (0: the sensors' figures only)")

    def prepare(self, inputs, config, step: float = 1.0) -> Estimator:
        """The disturbance directions (Gamma), the readings' rows (H), the start's estimate and covariance."""
        from arecibo_casadi.equilibrium import temperature_direction

        n = inputs.n_corners
        self._system, self._config, self._n = inputs.system, config, n
        self._q = inputs.q0
        p0 = inputs.parameters_at(0.0)
        per_kelvin = temperature_direction(config)[1]
        dirs = [per_kelvin * step]
        scales = [1.0 / step]
        for k in range(n):
            d = np.zeros_like(p0)
            d[inputs.stroke_index[k]] = 1e-3 * step
            dirs.append(d)
            scales.append(1.0 / (1e-3 * step))
        cols = [(self._model(p0 + d) - self._model(p0 - d)) * s / 2 for d, s in zip(dirs, scales, strict=True)]
        self.Gamma = np.column_stack(cols)  # per kelvin, then per metre of each corner's length
        walk = np.array([self.temperature_walk_k] + [self.length_walk_m] * n) ** 2 / HOUR_S
        self.Q = self.Gamma @ np.diag(walk) @ self.Gamma.T  # per second
        start = np.array([self.initial_temperature_k] + [self.initial_length_m] * n) ** 2
        self.P = self.Gamma @ np.diag(start) @ self.Gamma.T
        m = len(cols[0])
        tensions = np.eye(m)[3 : 3 + n]
        heights = np.eye(m)[5 + n : 5 + 2 * n]
        self.H_load, self.H_distomat = tensions, heights
        self.H = np.vstack([tensions, heights])
        self._model_prev = self._model(p0)
        self.v = self._model_prev.copy()
        self._t_prev = 0.0
        self._rng = np.random.default_rng(self.sensors.seed)
        self._loads: list = []
        self._truth: list = []
        # each channel's innovations (squares, and what the filter expected of them with the sensors' errors alone)
        self._innovations: dict = {"load": [], "distomat": []}
        self.extra_variance = {"load": 0.0, "distomat": 0.0}
        self._distomat: np.ndarray | None = None
        self._next_distomat_s = 0.0
        return self

    def _model(self, p: np.ndarray) -> np.ndarray:
        """The quasi-static model's filter state at parameters ``p`` (the still-air static state)."""
        from arecibo_casadi.equilibrium import static_state

        q = static_state(self._config, p, self._q)
        self._q = q  # the next solve's guess
        return estimate_vector(self._system, np.concatenate([q, np.zeros_like(q)]), p)

    def observe(self, t: float, x: np.ndarray, p: np.ndarray) -> None:
        """The sensors' readings of the true state ``x`` at ``t`` (parameters ``p``), with their errors drawn."""
        n, s = self._n, self.sensors
        truth = estimate_vector(self._system, x, p)
        self._truth.append(truth)  # the period's truth: the estimate's error is logged against it at the decision
        self._loads.append(truth[3 : 3 + n] + s.load_cell_sigma_n * self._rng.standard_normal(n))
        if t >= self._next_distomat_s - 1e-9:
            self._distomat = (t, truth[5 + n : 5 + 2 * n] + s.distomat_sigma_m * self._rng.standard_normal(n))
            self._next_distomat_s += s.distomat_period_s * max(
                1, math.floor((t - self._next_distomat_s) / s.distomat_period_s) + 1
            )

    def estimate(self, t: float, p: np.ndarray) -> dict:
        """The filter's estimate at the decision time ``t`` (parameters ``p``, the jacks where they are), as a
        controller reads a measurement; its error against the true state at ``t`` (the run's last sample) and the
        filter's sigma are logged."""
        n = self._n
        model = self._model(p)
        change, dt = model - self._model_prev, t - self._t_prev
        self.predict(change, dt)
        self._model_prev, self._t_prev = model, t
        # the readings are older than the decision: the load cells' mean is the state half a period back, the
        # distomats' reading the state at its time; the model's change since then (linear over the period) brings
        # each to the decision's time
        loads = [r + 0.5 * change[3 : 3 + n] for r in self._loads]
        distomat = None
        if self._distomat is not None:
            t_d, reading = self._distomat
            age = (t - t_d) / dt if dt > 0 else 0.0
            distomat = reading + age * change[5 + n : 5 + 2 * n]
        self.update(loads, distomat)
        entry = {"time_s": t, "readings_load": len(self._loads), "reading_distomat": self._distomat is not None}
        if self._truth:
            # the quasi-static truth: the period's mean brought to the decision's time; and the last sample's
            truth = np.mean(self._truth, axis=0) + 0.5 * change
            instant = self._truth[-1]
            entry.update(
                focus_error_of_estimate_m=float(self.v[0] - truth[0]),
                roll_error_of_estimate_rad=float(self.v[1] - truth[1]),
                pitch_error_of_estimate_rad=float(self.v[2] - truth[2]),
                focus_error_of_estimate_instant_m=float(self.v[0] - instant[0]),
            )
        entry.update(
            focus_sigma_m=float(math.sqrt(max(self.P[0, 0], 0.0))),
            load_extra_sigma_n=math.sqrt(self.extra_variance["load"]),
            distomat_extra_sigma_m=math.sqrt(self.extra_variance["distomat"]),
        )
        self.log.append(entry)
        self._loads, self._truth, self._distomat = [], [], None
        return as_seen(self.v, n)

    def predict(self, change: np.ndarray, dt_s: float) -> None:
        """The prediction over ``dt_s``: the model's static change ``change`` of the filter state, and the
        unmodelled random walk's covariance ``Q dt``."""
        self.v = self.v + change
        self.P = self.P + self.Q * dt_s

    def update(self, loads: list, distomat: np.ndarray | None) -> None:
        """The update by the load cells' readings since the last decision (their mean, variance sigma^2 / n) and the
        distomats' latest reading (or None)."""
        n, s = self._n, self.sensors
        rows, R, y = [], [], []
        channels = []
        if len(loads):
            channels.append(("load", self.H_load, s.load_cell_sigma_n**2 / len(loads), np.mean(loads, axis=0)))
        if distomat is not None:
            channels.append(("distomat", self.H_distomat, s.distomat_sigma_m**2, np.asarray(distomat)))
        for name, H, r_sensor, reading in channels:
            self._match(name, reading - H @ self.v, np.diag(H @ self.P @ H.T) + r_sensor)
            rows.append(H)
            R += [r_sensor + self.extra_variance[name]] * n
            y.append(reading)
        if rows:
            self.v, self.P = kalman_update(self.v, self.P, np.vstack(rows), np.diag(R), np.concatenate(y))

    def _match(self, channel: str, innovation: np.ndarray, expected: np.ndarray) -> None:
        """Covariance matching of ``channel`` (see the module docstring): its innovation before the update and the
        variance the filter expected of it with the sensors' errors alone; the channel's extra variance after."""
        if not self.adapt_window:
            return
        from scipy.stats import chi2

        kept = self._innovations[channel]
        kept.append((innovation**2, expected))
        del kept[: -self.adapt_window]
        squares = np.array([k[0] for k in kept])
        expect = np.array([k[1] for k in kept])
        # the excess is taken only where the innovations say the sensors' figures are too small (ADAPT_QUANTILE)
        if np.sum(squares / expect) > chi2.ppf(ADAPT_QUANTILE, squares.size):
            self.extra_variance[channel] = max(0.0, float(np.mean(squares - expect)))
        else:
            self.extra_variance[channel] = 0.0

    def describe(self) -> dict:
        """The filter's settings, JSON-ready."""
        from dataclasses import asdict

        return {
            "sensors": asdict(self.sensors),
            "temperature_walk_k_per_root_hour": self.temperature_walk_k,
            "length_walk_m_per_root_hour": self.length_walk_m,
            "initial_temperature_k": self.initial_temperature_k,
            "initial_length_m": self.initial_length_m,
            "adapt_window": self.adapt_window,
        }


#: the names ``sensors`` takes in every face: the perfect-state reference, or the observatory's sensors and filter
SENSORS = ("perfect", "observatory")


def estimator_for(sensors) -> Estimator | None:
    """The estimator of a run's ``sensors``: None or 'perfect' (none), 'observatory' (:class:`Estimator` with the
    default :class:`Sensors`), a :class:`Sensors` (the filter on them) or an :class:`Estimator` (itself)."""
    if sensors is None or sensors == "perfect":
        return None
    if sensors == "observatory":
        return Estimator()
    if isinstance(sensors, Sensors):
        return Estimator(sensors=sensors)
    if isinstance(sensors, Estimator):
        return sensors
    raise ConfigError(
        "sensors",
        sensors if isinstance(sensors, str) else type(sensors).__name__,
        "'perfect', 'observatory', a Sensors or an Estimator",
    )
