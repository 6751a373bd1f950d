"""The result of a wind run: :class:`Simulation` (time series, indicators, solver statistics; save and load)."""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd  # imported where used: pandas costs 0.26 s of every command's start-up

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import Equilibrium
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.infra.provenance import dumps, provenance
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.model.wind import Ramp, SteadyWind, WindField
from arecibo_casadi.simulate.integrators import SolverOptions


@dataclass(frozen=True)
class Simulation:
    """A wind run: time series, indicators and solver statistics (SI units, see :mod:`.metrics`)."""

    config: AreciboConfig
    wind: WindField
    integrator: str
    options: SolverOptions
    duration_s: float
    output_step_s: float
    times_s: np.ndarray  #: (n + 1,) from 0
    states: np.ndarray  #: (nx, n + 1) absolute states x = [q; v]
    data: dict  #: metric name -> its values at the output times (the columns of :attr:`frame`)
    indicator_values: dict  #: metric -> {"avg", "rms", "peak"} (the rows of :attr:`indicators`)
    stats: dict  #: solver counters, wall and build time
    reference: Equilibrium | None  #: the zero-wind equilibrium (None for a run restored by :meth:`load`)
    extras: dict = field(default_factory=dict)
    #: where the run started ('rest', 'mean_wind' or 'stationary', :data:`~arecibo_casadi.simulate.run.STARTS`)
    start: str = "rest"
    #: the indicators are over the samples after this time, s (a spin-up left out; 0: every sample)
    statistics_from_s: float = 0.0
    #: the mass-proportional damping added to the model, 1/s (0: the model's own damping alone)
    extra_damping_per_s: float = 0.0

    @functools.cached_property
    def frame(self) -> pd.DataFrame:
        """The time series, one row per output time (built on first use: pandas costs 0.5 s of a start-up)."""
        import pandas as pd

        return pd.DataFrame(self.data)

    @functools.cached_property
    def indicators(self) -> pd.DataFrame:
        """Index metric; columns avg, rms, peak (section 6.4)."""
        import pandas as pd

        return pd.DataFrame.from_dict(self.indicator_values, orient="index")

    @property
    def wall_time_s(self) -> float:
        return self.stats["wall_time_s"]

    @property
    def final_state(self) -> np.ndarray:
        return self.states[:, -1]

    def indicator_dict(self) -> dict:
        return {m: dict(row) for m, row in self.indicator_values.items()}

    def summary(self) -> dict:
        """JSON-ready: configuration, wind, ``indicators`` keyed by metric, ``solver`` statistics."""
        w = self.wind
        return {
            "preset": self.config.name,
            "n_elements": self.config.n_elements,
            "wind_speed_m_s": w.mean.speed_m_s,
            "wind_direction_deg": w.mean.direction_deg,
            "ramp": None if w.ramp is None else asdict(w.ramp),
            "turbulence": None if w.turbulence is None else asdict(w.turbulence),
            "duration_s": self.duration_s,
            "output_step_s": self.output_step_s,
            "start": self.start,
            "statistics_from_s": self.statistics_from_s,
            "extra_damping_per_s": self.extra_damping_per_s,
            "integrator": self.integrator,
            "indicators": self.indicator_dict(),
            "solver": dict(self.stats),
            # what moved the instruments and the jacks (issue 26), and every decision of the controller
            **(
                {"operation": self.extras["operation"], "decisions": self.extras["decisions"]}
                if "operation" in self.extras
                else {}
            ),
            # what the jacks did, counted (issue 38 item 6): a controller that never moved says so
            **({"jack_moves": self.extras["jack_moves"]} if "jack_moves" in self.extras else {}),
            "warnings": self.warnings,
            "provenance": provenance(
                self.config,
                integrator=self.integrator,
                options=asdict(self.options),
                duration_s=self.duration_s,
                output_step_s=self.output_step_s,
                start=self.start,
                statistics_from_s=self.statistics_from_s,
                extra_damping_per_s=self.extra_damping_per_s,
            ),
        }

    @property
    def warnings(self) -> list[str]:
        """A real cable above its breaking strength at any output time (the peak force at its tower top)."""
        from arecibo_casadi.report.checks import cable_warnings

        return cable_warnings(self.cable_peaks(), when=" at its peak")

    def cable_peaks(self) -> list[dict]:
        """Every cable group at its largest force over the run (force per real cable, N; utilisation; time, s)."""
        from arecibo_casadi.model.loads import cable_groups
        from arecibo_casadi.simulate.metrics import chain_label

        d = derive(self.config)
        groups = cable_groups(self.config, np.zeros(len(d.chains)), np.zeros(len(d.tiedowns)))
        out = []
        for g in groups:
            column = np.asarray(self.data[f"tension_per_real_cable_{chain_label(g['cable'])}_n"])
            i = int(column.argmax())
            peak = float(column[i])
            out.append(
                {
                    **g,
                    "tension_per_real_cable_n": peak,
                    "utilisation": peak / g["breaking_strength_n"],
                    "time_s": float(self.data["time_s"][i]),
                }
            )
        return out

    def save(self, out_dir: str | Path, fmt: str = "csv") -> list[Path]:
        """Write the time series (``timeseries.csv`` or ``.parquet``), ``indicators.csv`` and ``summary.json``
        (with the configuration) into ``out_dir``."""
        if fmt not in ("csv", "parquet"):
            raise ConfigError("format", fmt, "csv or parquet")
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        from arecibo_casadi.report.folders import file_done

        paths = []
        if fmt == "parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError as exc:
                raise ConfigError("format", fmt, "csv, or parquet after `pip install pyarrow`") from exc
            paths.append(out / "timeseries.parquet")
            self.frame.to_parquet(paths[-1], index=False)
        else:
            paths.append(out / "timeseries.csv")
            self.frame.to_csv(paths[-1], index=False)
        file_done(paths[-1])
        paths.append(out / "indicators.csv")
        self.indicators.to_csv(paths[-1], index_label="metric")
        file_done(paths[-1])
        paths.append(out / "states.npz")
        np.savez_compressed(paths[-1], times_s=self.times_s, states=self.states)
        file_done(paths[-1])
        paths.append(out / "summary.json")
        paths[-1].write_text(dumps(self.summary(), indent=2))
        file_done(paths[-1])
        return paths

    @classmethod
    def load(cls, folder: str | Path) -> Simulation:
        """The run :meth:`save` wrote into ``folder``: frame, indicators, states, configuration, wind, solver
        settings and statistics, exactly. The reference equilibrium is not stored (``reference`` is None;
        ``solve_equilibrium(sim.config)`` gives it)."""
        import json

        import pandas as pd

        from arecibo_casadi.model.wind import Turbulence

        folder = Path(folder)
        summary_path = folder / "summary.json"
        if not summary_path.is_file():
            raise ConfigError("folder", str(folder), "a folder written by Simulation.save (with summary.json)")
        summary = json.loads(summary_path.read_text())
        if "events" in summary or not (folder / "indicators.csv").is_file():
            what = (
                "a failure run's folder (its timeseries.csv and cables.csv read with pandas)"
                if "events" in summary
                else "incomplete (no indicators.csv)"
            )
            raise ConfigError(
                "folder", str(folder), f"a folder written by Simulation.save (with indicators.csv); this one is {what}"
            )
        prov = summary["provenance"]
        config = AreciboConfig.from_dict(prov["config"])
        if (folder / "timeseries.parquet").is_file():
            frame = pd.read_parquet(folder / "timeseries.parquet")
        else:
            frame = pd.read_csv(folder / "timeseries.csv")
        indicators_ = pd.read_csv(folder / "indicators.csv", index_col="metric")
        indicators_.index.name = None
        arrays = np.load(folder / "states.npz")
        turb = summary.get("turbulence")
        wind = WindField(
            mean=SteadyWind(speed_m_s=summary["wind_speed_m_s"], direction_deg=summary["wind_direction_deg"]),
            ramp=None if summary.get("ramp") is None else Ramp(**summary["ramp"]),
            turbulence=None if turb is None else Turbulence(**turb),
        )
        options = SolverOptions(**prov["settings"]["options"])
        return cls(
            config=config,
            wind=wind,
            integrator=summary["integrator"],
            options=options,
            duration_s=float(summary["duration_s"]),
            output_step_s=float(summary["output_step_s"]),
            times_s=arrays["times_s"],
            states=arrays["states"],
            data={name: frame[name].to_numpy() for name in frame.columns},
            indicator_values={m: {k: float(v) for k, v in row.items()} for m, row in indicators_.iterrows()},
            stats=dict(summary["solver"]),
            reference=None,
            extras={"loaded_from": str(folder)},
            start=summary.get("start", "rest"),
            statistics_from_s=float(summary.get("statistics_from_s", 0.0)),
            extra_damping_per_s=float(summary.get("extra_damping_per_s", 0.0)),
        )

    def plot(self, out_dir: str | Path | None = None):
        """Figures like figures 6.11 to 6.17: with no ``out_dir`` a dict name -> matplotlib Figure (nothing is
        written); with ``out_dir`` the PNG files written there (a list of paths; the figures are closed)."""
        from arecibo_casadi.report.plotting import plot_simulation, simulation_figures

        return simulation_figures(self) if out_dir is None else plot_simulation(self, out_dir)


def load_simulation(folder: str | Path) -> Simulation:
    """The run that :meth:`Simulation.save` wrote into ``folder`` (see :meth:`Simulation.load`)."""
    return Simulation.load(folder)
