"""A pointing schedule and the night's temperature (issue 26; docs/model.md N40).

:class:`Track`: waypoints (time, azimuth, dome zenith, carriage-house zenith), followed linearly between them,
within the observatory's slew rates (azimuth 0.4 deg/s, zenith 0.04 deg/s: NAIC's basic telescope figures,
docs/model.md N40). :func:`source_track`: the dome following a source across the sky at Arecibo's latitude.
:class:`TemperatureRamp`: the cables' temperature change over a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arecibo_casadi.config.fields import MAX_ZENITH_DEG
from arecibo_casadi.errors import ConfigError

#: the observatory's slew rates, deg/s (NAIC's basic telescope figures, docs/model.md N40)
AZIMUTH_RATE_DEG_S = 0.4
ZENITH_RATE_DEG_S = 0.04
#: Arecibo's latitude, deg (18 deg 20' 39" N: Cornell's ALFALFA pages, docs/model.md N40)
LATITUDE_DEG = 18.344
#: the sky turns 360 degrees per sidereal day
SIDEREAL_RATE_DEG_S = 360.0 / 86164.0905


@dataclass(frozen=True)
class Track:
    """Where the dome and the carriage house point over a run: waypoints, linear between them (degrees, seconds).

    ``azimuth_deg`` is the arm's direction in the model's plan frame (see ``instruments.azimuth_deg``); it is
    unwrapped (a turn through 360 is a rate, not a jump). Every segment keeps within the slew rates.
    """

    times_s: tuple[float, ...]
    azimuth_deg: tuple[float, ...]
    zenith_deg: tuple[float, ...]
    carriage_zenith_deg: tuple[float, ...] | None = None
    max_azimuth_rate_deg_s: float = AZIMUTH_RATE_DEG_S
    max_zenith_rate_deg_s: float = ZENITH_RATE_DEG_S

    def __post_init__(self):
        n = len(self.times_s)
        carriage = self.carriage_zenith_deg if self.carriage_zenith_deg is not None else (0.0,) * n
        object.__setattr__(self, "carriage_zenith_deg", tuple(float(v) for v in carriage))
        for name in ("times_s", "azimuth_deg", "zenith_deg"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        if n < 1 or not (len(self.azimuth_deg) == len(self.zenith_deg) == len(self.carriage_zenith_deg) == n):
            raise ConfigError("track", f"{n} times", "waypoints with a time, azimuth and zenith each")
        t = np.asarray(self.times_s)
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0) or t[0] < 0:
            raise ConfigError("track.times_s", self.times_s, "finite, increasing times >= 0")
        for name in ("zenith_deg", "carriage_zenith_deg"):
            z = np.asarray(getattr(self, name))
            if not np.all(np.isfinite(z)) or np.any(z < 0) or np.any(z > MAX_ZENITH_DEG):
                raise ConfigError(f"track.{name}", getattr(self, name), f"angles in [0, {MAX_ZENITH_DEG:g}] deg")
        if not np.all(np.isfinite(self.azimuth_deg)):
            raise ConfigError("track.azimuth_deg", self.azimuth_deg, "finite angles")
        if n > 1:
            dt = np.diff(t)
            for name, limit in (
                ("azimuth_deg", self.max_azimuth_rate_deg_s),
                ("zenith_deg", self.max_zenith_rate_deg_s),
                ("carriage_zenith_deg", self.max_zenith_rate_deg_s),
            ):
                rate = np.abs(np.diff(getattr(self, name))) / dt
                if np.any(rate > limit * (1 + 1e-9)):
                    k = int(np.argmax(rate))
                    raise ConfigError(
                        f"track.{name}",
                        f"{rate[k]:.4g} deg/s at {t[k]:g} s",
                        f"a slew within {limit:g} deg/s (the observatory's)",
                    )

    @property
    def duration_s(self) -> float:
        return self.times_s[-1]

    def at(self, t) -> np.ndarray:
        """(azimuth, zenith, carriage zenith) at ``t`` (deg; held before the first and after the last waypoint)."""
        return np.array(
            [np.interp(t, self.times_s, v) for v in (self.azimuth_deg, self.zenith_deg, self.carriage_zenith_deg)]
        )

    @classmethod
    def from_csv(cls, path) -> Track:
        """A track from a CSV with columns time_s, azimuth_deg, zenith_deg[, carriage_zenith_deg]."""
        import csv

        from arecibo_casadi.infra.paths import readable_file

        readable_file("--track", path, "CSV file")
        try:
            with open(path, newline="") as fh:
                rows = list(csv.DictReader(fh))
        except OSError as exc:
            raise ConfigError("--track", str(path), f"a readable CSV file ({exc.strerror})") from None
        need = ("time_s", "azimuth_deg", "zenith_deg")
        if not rows or any(k not in rows[0] for k in need):
            raise ConfigError("--track", str(path), "a CSV with columns time_s, azimuth_deg, zenith_deg")
        try:
            cols = {k: tuple(float(r[k]) for r in rows) for k in rows[0] if k in (*need, "carriage_zenith_deg")}
        except ValueError as exc:
            raise ConfigError("--track", str(path), f"numbers in every row ({exc})") from None
        return cls(cols["time_s"], cols["azimuth_deg"], cols["zenith_deg"], cols.get("carriage_zenith_deg"))


def source_track(declination_deg: float, duration_s: float, *, step_s: float = 60.0, north_deg: float = 90.0) -> Track:
    """The dome following a source of ``declination_deg`` through its transit, centred on the run (waypoints every
    ``step_s``), at Arecibo's latitude.

    The spherical reflector's beam runs from the feed through the dish's centre, so the dome sits opposite the
    source: its azimuth is the source's plus 180 deg. ``north_deg`` is the direction of north in the model's plan
    frame (counter-clockwise from +x): the thesis gives no bearing, so it is a choice of the caller.
    """
    phi, dec = math.radians(LATITUDE_DEG), math.radians(declination_deg)
    times = np.arange(0.0, duration_s + 0.5 * step_s, step_s)
    hour = np.radians(SIDEREAL_RATE_DEG_S * (times - duration_s / 2.0))
    # altitude-azimuth from hour angle (azimuth from north, through east)
    sin_alt = np.sin(phi) * np.sin(dec) + np.cos(phi) * np.cos(dec) * np.cos(hour)
    zenith = np.degrees(np.arccos(np.clip(sin_alt, -1, 1)))
    az_source = np.degrees(
        np.arctan2(-np.cos(dec) * np.sin(hour), np.sin(dec) * np.cos(phi) - np.cos(dec) * np.sin(phi) * np.cos(hour))
    )
    # the model's frame: counter-clockwise from +x, north at north_deg; east is clockwise from north
    dome = np.unwrap(np.radians(north_deg - az_source + 180.0))
    return Track(tuple(times), tuple(np.degrees(dome)), tuple(zenith))


@dataclass(frozen=True)
class TemperatureRamp:
    """The cables' temperature change from the configuration's, linear from ``start_s`` to ``end_s`` (K)."""

    change_k: float
    start_s: float = 0.0
    end_s: float = 3600.0

    def __post_init__(self):
        if not (math.isfinite(self.change_k) and abs(self.change_k) <= 60.0):
            raise ConfigError("temperature_ramp.change_k", self.change_k, "a change within [-60, 60] K")
        if not (math.isfinite(self.start_s) and math.isfinite(self.end_s) and 0 <= self.start_s < self.end_s):
            raise ConfigError("temperature_ramp.end_s", self.end_s, f"a finite time > start_s = {self.start_s:g}")

    def at(self, t) -> float:
        """The change at ``t``, K."""
        return float(self.change_k * np.clip((t - self.start_s) / (self.end_s - self.start_s), 0.0, 1.0))
