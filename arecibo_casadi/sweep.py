"""Sweeps: a table of cases in, a table of results out, on local processes or a Dask cluster, resumable.

A case is one row of a pandas DataFrame. Columns it understands:

* ``preset`` (default ``original``) and configuration overrides by dotted name
  (``platform.mass_kg``, ``cables.n_per_tower``, ``towers.k_eff_n_per_m``,
  ``tower_radius_m``, ``n_elements``, ...: anything ``AreciboConfig.replace`` takes);
* the wind: ``wind_speed_m_s``, ``wind_direction_deg``, ``turbulence_intensity``
  (NaN or absent: none), ``length_scale_m``, ``seed``, ``spectrum``, ``n_harmonics``,
  ``max_frequency_hz``, ``gust_synthesis`` (``auto``: harmonics where they do not repeat within the run, else a
  series; docs/model.md N39), ``coherence`` (``full``: one gust for the whole structure; ``davenport``: a gust
  series per point, docs/model.md N51), ``coherence_decay`` and ``gust_points_per_cable``;
* the run: ``dynamic`` (True: a wind run as well as the steady equilibrium),
  ``duration_s`` (70), ``output_step_s`` (0.1), ``integrator`` (``rk4``), ``rtol`` and ``atol`` (none: the
  integrator's defaults; adaptive integrators only), ``step_s`` (none: the integrator's; fixed-step integrators
  only), ``max_order`` (none; CVODES and IDAS only), ``jit`` (False: True compiles the
  integrator, for those that can be, see :class:`~arecibo_casadi.simulate.integrators.SolverOptions`),
  ``start`` (``rest``: the thesis's ramp from the zero-wind equilibrium; ``mean_wind``: from the steady-wind
  equilibrium under the full wind), ``outputs`` (``thesis``: :data:`RESULT_METRICS`; ``all``: every metric of the
  run, with its minimum), ``exceedance_limit_m`` (none; a distance: the fraction of the run's samples with
  |value| above it, of :data:`EXCEEDANCE_METRICS`) and ``statistics_from_s`` (0: every indicator, maximum and
  fraction over the samples after this time, so a spin-up is left out) and ``fatigue_curve`` (none; a name of
  :data:`~arecibo_casadi.fatigue.SN_CURVES`: Miner's damage per second of one real cable of every group, from
  the rainflow counts of its force after ``statistics_from_s``) and ``linear_twin`` (False; True with
  ``start = stationary``: the rms and maximum of the run's linear twin, ``twin_<metric>_rms|max``, the same gusts
  through the linearised model, :func:`~arecibo_casadi.spectral.linear_twin`) and ``extra_damping_per_s`` (0:
  mass-proportional damping added to the wind run, 1/s, as ``arecibo simulate --extra-damping``);
* labels (:data:`META_COLUMNS`, or any column starting with ``meta.``) are
  carried through untouched and do not enter the case's identity.

Any other column is an error naming it and the closest valid names (a typo such
as ``wind_sped_m_s`` must not run a calm case). A configuration value may be
``None`` (an object column) for "the preset's value"; a NaN there is an error,
as is a non-integer count. In the run columns NaN means the default
(``turbulence_intensity`` NaN: no turbulence). Every row's configuration is
built and validated before any case runs.

:func:`run_case` returns one flat dict: the steady-wind equilibrium figures
(``static_*``), the run's indicators (``<metric>_avg|rms|peak``, and ``_max``,
the signed maximum), solver
statistics, wall times, the peak memory of the worker that ran it
(``worker_peak_rss_mb``, Linux VmHWM over the cases it ran so far, and
``worker_pid``), and ``error`` (empty when the case succeeded). A case
that fails is recorded with its error and does not stop the sweep.

:func:`run_sweep` stores every finished case at once as a JSON file named by
the hash of its full configuration, the wind, the run settings, a fingerprint
of the package's source and the library versions, so an interrupted sweep resumes where it stopped and an
unchanged case is never run twice. Failed cases are not stored (a rerun
retries them); their number is in ``result.attrs["n_failed"]``. A store file
that cannot be read is reported by name and recomputed. Workers: local
processes (one per core by default) or, with ``scheduler="tcp://host:port"``, a
Dask distributed cluster (unreachable within ``scheduler_timeout_s``: a
ConfigError). Ctrl-C cancels the pending cases at once, keeps every finished
one and raises :class:`SweepInterrupted`; local workers ignore Ctrl-C and die
with their parent, even when it is killed.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi.config.fields import TOP_LEVEL_CONFIG, config_columns, integer_fields
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.infra.interrupt import (
    SweepInterrupted,  # defined there, where the CLI catches it without importing pandas
)
from arecibo_casadi.infra.process import peak_rss_mb
from arecibo_casadi.model.wind import DAVENPORT_DECAY
from arecibo_casadi.simulate.integrators import DEFAULT_INTEGRATORS

RUN_COLUMNS = {
    "preset": "original",
    "wind_speed_m_s": 0.0,
    "wind_direction_deg": 0.0,
    "turbulence_intensity": None,
    "length_scale_m": 150.0,
    "seed": 0,
    "spectrum": "von_karman",
    "n_harmonics": 200,
    "max_frequency_hz": 2.0,
    "gust_synthesis": "auto",
    "coherence": "full",
    "coherence_decay": DAVENPORT_DECAY,
    "gust_points_per_cable": 1,
    "dynamic": True,
    "duration_s": 70.0,
    "output_step_s": 0.1,
    "integrator": DEFAULT_INTEGRATORS["case table"],
    "rtol": None,
    "atol": None,
    "step_s": None,
    "max_order": None,
    "jit": False,
    "start": "rest",
    "outputs": "thesis",
    "exceedance_limit_m": None,
    "statistics_from_s": 0.0,
    "fatigue_curve": None,
    "linear_twin": False,
    "extra_damping_per_s": 0.0,
}
#: which outputs a wind run reports: the thesis's (RESULT_METRICS), or every metric of the run with its minimum too
OUTPUT_SETS = ("thesis", "all")
#: the metrics whose fraction of time beyond ``exceedance_limit_m`` a run reports (|value| > limit)
EXCEEDANCE_METRICS = ("error_in_fp_m", "error_out_fp_m", "pointing_accuracy_m")
#: labels carried through a sweep untouched (also any column starting with ``meta.``)
META_COLUMNS = ("label", "test", "variable", "case", "group", "note")
#: columns whose values must be whole numbers: the configuration's integer fields and three run settings
INTEGER_COLUMNS = integer_fields() | {"seed", "n_harmonics", "gust_points_per_cable", "max_order"}
RESULT_METRICS = (
    "error_in_fp_m",
    "error_out_fp_m",
    "tilt_rad",
    "pointing_accuracy_m",
    "first_element_tension_t1_n",
    "first_element_tension_t2_n",
    "first_element_tension_t3_n",
    "tower_top_tension_t1_n",
    "tower_top_tension_t2_n",
    "tower_top_tension_t3_n",
    "tower_deflection_t1_m",
    "tower_deflection_t2_m",
    "tower_deflection_t3_m",
)


def default_cache_dir() -> Path:
    """``$ARECIBO_CACHE_DIR`` or ``~/.cache/arecibo_casadi/cases``."""
    env = os.environ.get("ARECIBO_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "arecibo_casadi" / "cases"


#: how long a sweep waits for its Dask scheduler unless told, s
DEFAULT_SCHEDULER_TIMEOUT_S = 10.0
#: the file that marks a folder as a case store (``arecibo cache clear`` refuses a folder without it)
STORE_MARKER = ".arecibo-case-store"
#: the name of a stored case: the 24 hex digits of :func:`case_key` and ``.json``
CASE_FILE = re.compile(r"[0-9a-f]{24}\.json")


def stored_cases(folder: Path) -> list[Path]:
    """The files in ``folder`` that the store wrote (its own naming), never any other file."""
    return sorted(p for p in Path(folder).glob("*.json") if CASE_FILE.fullmatch(p.name)) if folder.is_dir() else []


def is_store(folder: Path) -> bool:
    """Whether ``folder`` is a case store: it has the marker, or (a store of older code) only stored cases."""
    folder = Path(folder)
    if (folder / STORE_MARKER).is_file():
        return True
    files = [p for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")] if folder.is_dir() else []
    return bool(files) and all(CASE_FILE.fullmatch(p.name) for p in files)


def _clean(value):
    """JSON-safe scalars (numpy types, NaN as None; 'True'/'False' of a column that mixes them with other text as
    booleans)."""
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return None if math.isnan(v) else v
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def case_spec(row: dict) -> dict:
    """The case's identity: run settings with defaults filled in, and the configuration overrides."""
    row = {k: _clean(v) for k, v in row.items()}
    spec = {k: (row.get(k) if row.get(k) is not None else default) for k, default in RUN_COLUMNS.items()}
    if row.get("turbulence_intensity") is None:
        spec["turbulence_intensity"] = None
    overrides = {
        k: v for k, v in row.items() if not _is_meta(k) and ("." in k or k in TOP_LEVEL_CONFIG) and v is not None
    }
    # an override equal to the preset's value is no change: the nominal case has one identity in every table
    preset = _preset(spec["preset"])
    overrides = {k: v for k, v in overrides.items() if _preset_value(preset, k) != v}
    spec["overrides"] = dict(sorted(overrides.items()))
    return spec


def _preset(name: str):
    from arecibo_casadi.config.presets import get_preset

    return get_preset(name)


def _preset_value(config, dotted: str):
    obj = config
    for part in dotted.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            return None
    return obj


def case_key(spec: dict) -> str:
    """sha256 of the case: run settings, the full resolved configuration, the code and the library versions.

    Hashing the resolved configuration (every number, not just the preset's name) means that a change to a
    preset's values makes new keys; hashing the package's source (:func:`~.provenance.code_fingerprint`)
    and the versions of CasADi, numpy, scipy and pandas means that a stored result is never handed back to code
    that did not compute it.
    """
    from arecibo_casadi.infra.provenance import code_fingerprint, library_versions

    try:
        config = json.loads(_config(spec).to_json())
    except Exception as exc:  # an invalid configuration still gets a key (its failure is recorded, not stored)
        config = f"invalid: {exc}"
    run = {k: v for k, v in spec.items() if k != "overrides"}
    blob = json.dumps(
        {"run": run, "config": config, "code": code_fingerprint(), "versions": library_versions()}, sort_keys=True
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _config(spec: dict):
    from arecibo_casadi.config.files import from_dotted
    from arecibo_casadi.config.presets import get_preset

    overrides = spec["overrides"]
    try:
        return from_dotted(get_preset(spec["preset"]), overrides)
    except ConfigError as exc:
        if exc.field == "remove-cables" and "network.removed" in overrides:
            raise ConfigError(
                "network.removed",
                exc.value,
                f"{exc.valid}; several removals in one cell are separated by spaces or ';' (T3:aux:1; T3:main:1)",
            ) from None
        raise


def _is_meta(column: str) -> bool:
    return column in META_COLUMNS or column.startswith("meta.")


def validate_cases(cases: pd.DataFrame) -> list[float]:
    """Refuse a case table with an unknown column, a NaN configuration value, a non-integer count or an invalid
    configuration (ConfigError naming the column and row) before anything runs; the estimated run time of each
    row, s (:mod:`~arecibo_casadi.simulate.budget`, rough; 0 for a static case)."""
    estimates: list[float] = []
    import difflib

    valid = list(RUN_COLUMNS) + config_columns()
    for col in cases.columns:
        if not isinstance(col, str) or not (col in valid or _is_meta(col)):
            close = difflib.get_close_matches(str(col), valid, n=3, cutoff=0.6)
            hint = f"did you mean {', '.join(close)}? " if close else ""
            raise ConfigError(
                f"cases column {col!r}",
                col,
                f"a known column ({hint}run settings: {', '.join(RUN_COLUMNS)}; configuration fields by dotted "
                f"name; labels: {', '.join(META_COLUMNS)} or meta.*)",
            )
    for i, row in enumerate(cases.to_dict(orient="records")):
        for col, value in row.items():
            if _is_meta(col) or col in RUN_COLUMNS and col not in INTEGER_COLUMNS:
                continue
            if isinstance(value, float) and math.isnan(value):
                if col in RUN_COLUMNS:
                    continue  # a run column's NaN is its default
                raise ConfigError(
                    f"cases row {i} column {col!r}", value, "a number, or None for the preset's value (NaN is refused)"
                )
            if col in INTEGER_COLUMNS and value is not None:
                if isinstance(value, bool) or not (isinstance(value, (int, np.integer)) or float(value).is_integer()):
                    raise ConfigError(f"cases row {i} column {col!r}", value, "a whole number")
        try:
            spec = case_spec(row)
            _config(spec)
            estimates.append(_check_run(spec, row))
        except ConfigError as exc:
            raise ConfigError(f"cases row {i}: {exc.field}", exc.value, exc.valid) from None
    return estimates


#: the run columns that shape the gusts (given without turbulence_intensity they would do nothing)
TURBULENCE_COLUMNS = (
    "length_scale_m",
    "seed",
    "spectrum",
    "n_harmonics",
    "max_frequency_hz",
    "gust_synthesis",
    "coherence",
    "coherence_decay",
    "gust_points_per_cable",
)
#: the run columns that are numbers
NUMBER_COLUMNS = (
    "wind_speed_m_s",
    "wind_direction_deg",
    "turbulence_intensity",
    "length_scale_m",
    "seed",
    "n_harmonics",
    "max_frequency_hz",
    "coherence_decay",
    "gust_points_per_cable",
    "duration_s",
    "output_step_s",
    "exceedance_limit_m",
    "statistics_from_s",
    "extra_damping_per_s",
    "rtol",
    "atol",
    "step_s",
    "max_order",
)


def _given(row: dict, column: str) -> bool:
    value = row.get(column)
    return value is not None and not (isinstance(value, float) and math.isnan(value))


def _gusts(spec: dict):
    """The case's :class:`~arecibo_casadi.model.wind.Turbulence` (its intensity given)."""
    from arecibo_casadi.model.wind import Turbulence

    return Turbulence(
        intensity=float(spec["turbulence_intensity"]),
        length_scale_m=float(spec["length_scale_m"]),
        seed=int(spec["seed"]),
        spectrum=spec["spectrum"],
        n_harmonics=int(spec["n_harmonics"]),
        max_frequency_hz=float(spec["max_frequency_hz"]),
        synthesis=str(spec["gust_synthesis"]),
        coherence=str(spec["coherence"]),
        coherence_decay=float(spec["coherence_decay"]),
        points_per_cable=int(spec["gust_points_per_cable"]),
    )


def _check_run(spec: dict, row: dict | None = None) -> float:
    """The run columns a case's simulation would refuse, or in which a value would do nothing, refused before any
    case runs (the same rules as the command line's flags), and a case above the size limits
    (:mod:`~arecibo_casadi.simulate.budget`); the case's estimated run time, s (0 for a static case)."""
    from arecibo_casadi.simulate import budget
    from arecibo_casadi.simulate.integrators import get_backend
    from arecibo_casadi.simulate.run import output_steps

    row = row if row is not None else {}
    _check_run_values(spec, row)
    gusts = _check_wind(spec, row)
    backend = get_backend(str(spec["integrator"]))
    if not spec["dynamic"]:
        return 0.0
    output_steps(float(spec["duration_s"]), float(spec["output_step_s"]))
    # the options' own ranges and the integrator's refusals (tolerances of a fixed-step integrator, a step of an
    # adaptive one, an order where there is none): the backend's own check, as simulate makes it
    backend.check_options(_solver_options(spec), float(spec["output_step_s"]))
    turbulent = gusts is not None
    estimate = budget.simulation(
        _config(spec),
        float(spec["duration_s"]),
        float(spec["output_step_s"]),
        backend.name,
        turbulent,
        n_harmonics=(0 if gusts.synthesis == "series" else gusts.n_harmonics) if turbulent else 0,
        compiled=bool(spec["jit"]),
        gusts=gusts,
    )
    over = estimate.over()
    if over:
        raise ConfigError(
            "duration_s",
            spec["duration_s"],
            f"a case within the size limits ({estimate.describe()}: {'; '.join(over)})",
        )
    return estimate.time_s


def _solver_options(spec: dict):
    """The case's :class:`~arecibo_casadi.simulate.integrators.SolverOptions` (its own ranges checked)."""
    from arecibo_casadi.simulate.integrators import SolverOptions

    given = {k: float(spec[k]) for k in ("rtol", "atol", "step_s") if spec[k] is not None}
    if spec["max_order"] is not None:
        given["max_order"] = int(spec["max_order"])
    return SolverOptions(jit=bool(spec["jit"]) or None, **given)


def _check_run_values(spec: dict, row: dict) -> None:
    """Each run column's type and range, and the wind run's columns left out of a static case."""
    for col in NUMBER_COLUMNS:
        value = spec[col]
        if value is None:
            continue
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ConfigError(col, value, "a number")
        if not math.isfinite(float(value)):
            raise ConfigError(col, value, "a finite number")
    for col in ("jit", "dynamic", "linear_twin"):
        if not isinstance(spec[col], (bool, np.bool_)):
            raise ConfigError(col, spec[col], "True or False")
    if spec["linear_twin"] and not (spec["dynamic"] and spec["start"] == "stationary"):
        raise ConfigError(
            "linear_twin", True, "False unless the run starts 'stationary' (its twin is the linear periodic state)"
        )
    if spec["outputs"] not in OUTPUT_SETS:
        raise ConfigError("outputs", spec["outputs"], "one of " + ", ".join(OUTPUT_SETS))
    limit = spec["exceedance_limit_m"]
    if limit is not None and not float(limit) > 0:
        raise ConfigError("exceedance_limit_m", limit, "a distance > 0 m")
    if spec["dynamic"]:  # the run's own length first: a bad duration is named as itself (issue 38 item 5)
        from arecibo_casadi.simulate.run import output_steps

        output_steps(float(spec["duration_s"]), float(spec["output_step_s"]))
    # the run's start and statistics window: simulate's own rule (one statement for every face)
    from arecibo_casadi.simulate.run import check_start

    check_start(
        spec["start"],
        float(spec["statistics_from_s"]),
        float(spec["duration_s"]),
        float(spec["wind_speed_m_s"]),
        spec["turbulence_intensity"] is not None,
    )
    from arecibo_casadi.simulate.run import check_number

    check_number("extra_damping_per_s", float(spec["extra_damping_per_s"]))  # simulate's rule
    if spec["fatigue_curve"] is not None:
        from arecibo_casadi.fatigue import sn_curve

        sn_curve(str(spec["fatigue_curve"]))
    for col in ("start", "outputs", "exceedance_limit_m", "statistics_from_s", "fatigue_curve"):
        if _given(row, col) and not spec["dynamic"]:
            raise ConfigError(col, row[col], "left out of a static case (it is the wind run's)")


def _check_wind(spec: dict, row: dict):
    """The wind columns checked together; the case's gusts resolved for its duration, or None without any."""
    from arecibo_casadi.model.wind import SteadyWind

    speed = float(spec["wind_speed_m_s"])
    SteadyWind(speed_m_s=speed, direction_deg=float(spec["wind_direction_deg"]))  # its own range checks
    if speed == 0 and _given(row, "wind_direction_deg") and float(spec["wind_direction_deg"]) != 0:
        raise ConfigError("wind_direction_deg", spec["wind_direction_deg"], "left out at 0 m/s (there is no wind)")
    if spec["turbulence_intensity"] is not None:
        if speed == 0:
            raise ConfigError(
                "turbulence_intensity", spec["turbulence_intensity"], "left out at 0 m/s (it is sigma_u / mean speed)"
            )
        if not spec["dynamic"]:
            raise ConfigError("turbulence_intensity", spec["turbulence_intensity"], "left out of a static case")
        for col in ("seed", "n_harmonics", "gust_points_per_cable"):
            if not float(spec[col]).is_integer():
                raise ConfigError(col, spec[col], "a whole number")
        if spec["coherence"] != "davenport":
            for col in ("coherence_decay", "gust_points_per_cable"):
                if _given(row, col):
                    raise ConfigError(col, row[col], "given with coherence = davenport only (the gusts are one)")
        from arecibo_casadi.model.wind import placed

        # coherent gusts' points on the case's structure (its n_elements bounds points_per_cable; placed() leaves
        # one gust for the whole structure as it is)
        return placed(_gusts(spec).resolved(float(spec["duration_s"])), _config(spec))
    for col in TURBULENCE_COLUMNS:
        if _given(row, col):
            raise ConfigError(col, row[col], "given with turbulence_intensity only (it shapes the gusts)")
    return None


def preset_where_missing(cases: pd.DataFrame) -> pd.DataFrame:
    """A sparse case table (each row sets only some configuration columns) with its gaps made explicit: the
    missing entries of every configuration column become None, "the preset's value" (a NaN there is refused)."""
    out = cases.copy()
    for col in out.columns:
        if col not in RUN_COLUMNS and not _is_meta(col):
            column = out[col].astype(object)
            out[col] = column.where(out[col].notna(), None)
    return out


def _worker_init() -> None:
    """Local sweep workers: Ctrl-C is the parent's to handle, and a worker never outlives its parent."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    try:  # Linux: the kernel kills us when the parent dies, even by SIGKILL
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass

    def watchdog():  # elsewhere (and as a second line): poll for a new parent
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watchdog, daemon=True).start()


def _check_scheduler_address(address: str) -> None:
    import re

    if not (isinstance(address, str) and re.fullmatch(r"(tcp|tls|ws|wss|inproc|ucx)://[^\s/:]+(:\d{1,5})?/?", address)):
        raise ConfigError("scheduler", address, "a Dask scheduler address such as tcp://127.0.0.1:8786")


def _load_stored(path: Path) -> dict | None:
    """A stored result, or None (with a line on stderr naming the file) when it cannot be read."""
    import sys

    try:
        data = json.loads(path.read_text())
        result = data["result"]
        if not isinstance(result, dict):
            raise ValueError("no result object")
        return result
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"sweep: stored case {path} is unreadable ({type(exc).__name__}: {exc}); recomputing", file=sys.stderr)
        try:
            path.unlink()
        except OSError:
            pass
        return None


def _static_results(static, eq0, share: float) -> dict:
    """The columns of a case's steady-wind equilibrium (``static``) against the zero-wind one (``eq0``)."""
    return {
        "static_cm_z_m": float(static.cm_position_m[2]),
        "static_error_in_fp_m": static.error_in_fp_m,
        "static_error_out_fp_m": static.error_out_fp_m,
        "static_tilt_rad": static.tilt_rad,
        "static_max_tension_per_cable_n": static.max_tension_per_cable_n,
        "static_tension_per_cable_t1_n": float(static.tension_per_cable_n[0]),
        "static_max_utilisation": static.max_utilisation["utilisation"],
        "static_max_utilisation_cable": static.max_utilisation["cable"],
        "static_depth_m": static.depth_below_tower_tops_m,
        **{
            f"static_tower_deflection_t{c + 1}_m": float(
                static.tower_top_deflection_m[c] - eq0.tower_top_deflection_m[c]
            )
            for c in range(3)
        },
        "tension_share_per_cable": share,
        "k_eff_n_per_m": float(np.mean(eq0.k_eff_per_tower_n_per_m)),
    }


def run_request(spec: dict, wind):
    """The :class:`~arecibo_casadi.simulate.request.RunRequest` of a case's wind run (issue 34): its run columns
    under the request's names, the mean wind ``wind`` (a SteadyWind)."""
    from arecibo_casadi.simulate.request import RunRequest

    gusts = {}
    if spec["turbulence_intensity"] is not None:
        g = _gusts(spec)
        gusts = {
            "turbulence_intensity": g.intensity,
            "length_scale_m": g.length_scale_m,
            "seed": g.seed,
            "spectrum": g.spectrum,
            "n_harmonics": g.n_harmonics,
            "max_frequency_hz": g.max_frequency_hz,
            "synthesis": g.synthesis,
        }
        if g.coherent:
            gusts.update(coherence=g.coherence, coherence_decay=g.coherence_decay, points_per_cable=g.points_per_cable)
    return RunRequest(
        duration_s=float(spec["duration_s"]),
        output_step_s=float(spec["output_step_s"]),
        start=spec["start"],
        statistics_from_s=float(spec["statistics_from_s"]),
        wind_speed_m_s=float(wind.speed_m_s),
        wind_direction_deg=float(wind.direction_deg),
        integrator=spec["integrator"],
        rtol=None if spec["rtol"] is None else float(spec["rtol"]),
        atol=None if spec["atol"] is None else float(spec["atol"]),
        step_s=None if spec["step_s"] is None else float(spec["step_s"]),
        max_order=None if spec["max_order"] is None else int(spec["max_order"]),
        jit=bool(spec["jit"]),
        extra_damping_per_s=float(spec["extra_damping_per_s"]),
        **gusts,
    )


def _dynamic_results(spec: dict, cfg, wind, static, eq0) -> dict:
    """The columns of a case's wind run: its indicators (after ``statistics_from_s``), signed extremes, fatigue
    rates, time beyond the exceedance limit and solver counters."""
    out: dict = {}
    later = float(spec["statistics_from_s"])
    # the row as a run request: its wind field and simulate's keywords are the command line's and a run file's
    sim = run_request(spec, wind).run(cfg, reference=eq0)
    samples = sim.frame[sim.frame.time_s > later]
    every = spec["outputs"] == "all"
    indicators = sim.indicator_values
    for metric in tuple(sim.indicators.index) if every else RESULT_METRICS:
        for ind in ("avg", "rms", "peak"):
            out[f"{metric}_{ind}"] = float(indicators[metric][ind])
        # the signed maximum: the thesis's "peak" of a tower deflection (positive toward the centre)
        out[f"{metric}_max"] = float(samples[metric].max())
        if every:
            out[f"{metric}_min"] = float(samples[metric].min())
    if spec["fatigue_curve"] is not None:
        out.update(_fatigue_rates(cfg, samples, str(spec["fatigue_curve"])))
    if spec["exceedance_limit_m"] is not None:
        for metric in EXCEEDANCE_METRICS:
            beyond = np.abs(samples[metric].to_numpy()) > float(spec["exceedance_limit_m"])
            out[f"{metric}_exceedance"] = float(np.mean(beyond))
    if spec["linear_twin"]:
        # the same gusts through the linearised model (issue 37 item 3): its statistics over the same samples, so
        # that the nonlinear minus the linear is a paired difference, seed by seed
        from arecibo_casadi.spectral import linear_twin

        keep = sim.times_s > later
        for metric, x in linear_twin(sim, static).items():
            y = x[keep]
            out[f"twin_{metric}_rms"] = float(np.sqrt(np.mean((y - np.mean(y)) ** 2)))
            out[f"twin_{metric}_max"] = float(np.max(y))
    for k in ("n_steps", "n_rhs_evals", "wall_time_s", "build_time_s"):
        out[f"solver_{k}"] = sim.stats[k]
    return out


def run_case(row: dict) -> dict:
    """Run one case (see the module docstring); never raises: a failure is reported in ``error``."""
    t0 = time.perf_counter()
    spec = case_spec(row)
    out: dict = {"key": case_key(spec), "error": ""}
    try:
        from arecibo_casadi.equilibrium import solve_equilibrium
        from arecibo_casadi.model.loads import chain_shares
        from arecibo_casadi.model.wind import SteadyWind

        cfg = _config(spec)
        share = float(chain_shares(cfg)[0][0])
        eq0 = solve_equilibrium(cfg)
        wind = SteadyWind(speed_m_s=spec["wind_speed_m_s"], direction_deg=spec["wind_direction_deg"])
        static = solve_equilibrium(cfg, wind, reference=eq0) if wind.speed_m_s > 0 else eq0
        out.update(_static_results(static, eq0, share))
        if spec["dynamic"]:
            out.update(_dynamic_results(spec, cfg, wind, static, eq0))
    except Exception as exc:  # recorded, not raised: one bad case must not stop a sweep
        out["error"] = f"{type(exc).__name__}: {exc}"
        out["traceback"] = traceback.format_exc(limit=3)
    out["case_wall_time_s"] = time.perf_counter() - t0
    # the peak memory of the process that ran the case (a sweep worker), over every case it ran so far, MB
    out["worker_pid"] = os.getpid()
    out["worker_peak_rss_mb"] = peak_rss_mb()
    return out


def _fatigue_rates(config, samples, curve_name: str) -> dict:
    """``fatigue_<group>_per_s``: Miner's damage per second of one real cable of each group (rainflow counts of
    its force over ``samples``; :mod:`arecibo_casadi.fatigue`)."""
    from arecibo_casadi.fatigue import rainflow_damage, sn_curve
    from arecibo_casadi.model.loads import group_index
    from arecibo_casadi.simulate.metrics import chain_label

    curve = sn_curve(curve_name)
    t = samples["time_s"].to_numpy()
    span = float(t[-1] - t[0]) if len(t) > 1 else math.nan
    out = {}
    for g in group_index(config):
        label = chain_label(g["cable"])
        force = samples[f"tension_per_real_cable_{label}_n"].to_numpy()
        out[f"fatigue_{label}_per_s"] = rainflow_damage(force, g["strength"], curve) / span
    return out


def _store(cache: Path, key: str, spec: dict, result: dict) -> None:
    tmp = cache / f".{key}.tmp"
    tmp.write_text(json.dumps({"spec": spec, "result": result}))
    tmp.replace(cache / f"{key}.json")  # atomic: a killed sweep never leaves half a file


def _check_sweep_options(cases, workers, scheduler, scheduler_timeout_s) -> float:
    """ConfigError for a bad option of :func:`run_sweep`; the scheduler timeout to use (s)."""
    if not isinstance(cases, pd.DataFrame) or cases.empty:
        raise ConfigError("cases", type(cases).__name__, "a non-empty pandas DataFrame, one row per case")
    if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise ConfigError("workers", workers, "an integer >= 1")
    if scheduler is None and scheduler_timeout_s is not None:
        raise ConfigError(
            "scheduler-timeout", scheduler_timeout_s, "given with a scheduler only (it is the wait for --scheduler)"
        )
    if scheduler is not None and workers is not None:
        raise ConfigError("workers", workers, "left out with a scheduler (the cluster's workers run the cases)")
    if scheduler_timeout_s is None:
        scheduler_timeout_s = DEFAULT_SCHEDULER_TIMEOUT_S
    if not (isinstance(scheduler_timeout_s, (int, float)) and 0 < scheduler_timeout_s <= 3600):
        raise ConfigError("scheduler_timeout_s", scheduler_timeout_s, "a number of seconds in (0, 3600]")
    if scheduler is not None:
        _check_scheduler_address(scheduler)
    return scheduler_timeout_s


def _stored_results(cache: Path, keys: list[str]) -> tuple[dict[int, dict], list[int]]:
    """(the stored results by case index, the indices of the cases still to run)."""
    results: dict[int, dict] = {}
    todo = []
    for i, key in enumerate(keys):
        path = cache / f"{key}.json"
        stored = _load_stored(path) if path.exists() else None
        if stored is not None:
            results[i] = dict(stored, cached=True)
        else:
            todo.append(i)

    return results, todo


def _client(scheduler: str | None, scheduler_timeout_s: float, description: str, todo: list):
    """The Dask client of ``scheduler`` when there are cases to run (ConfigError when it does not answer), or None."""
    client = None
    if scheduler is not None and not todo:
        import sys

        print(f"{description}: every case was in the store; the scheduler {scheduler} was not used", file=sys.stderr)
    if scheduler is not None and todo:
        from dask.distributed import Client

        try:
            client = Client(scheduler, timeout=f"{scheduler_timeout_s}s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(
                "scheduler",
                scheduler,
                f"a reachable Dask scheduler (none answered within {scheduler_timeout_s:g} s: {type(exc).__name__}; "
                "start one with `dask scheduler` and `dask worker ADDRESS`)",
            ) from None

    return client


def _store_dir(cache_dir) -> Path:
    """The case store (``cache_dir`` or :func:`default_cache_dir`), checked writable and marked as a store."""
    from arecibo_casadi.report.folders import ensure_writable_dir

    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    ensure_writable_dir("cache_dir", cache)
    (cache / STORE_MARKER).touch()
    return cache


def _bar(total: int, initial: int, description: str):
    """The sweep's progress bar on stderr (shown at once: a sweep's cases take seconds each)."""
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=description, unit="case")


def run_sweep(
    cases: pd.DataFrame,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    scheduler_timeout_s: float | None = None,
    cache_dir: str | Path | None = None,
    progress: bool = True,
    description: str = "sweep",
    batch: int | None = None,
) -> pd.DataFrame:
    """Run every case of ``cases`` (rows) and return the cases joined with their results.

    ``workers`` local processes (default: one per core; 1 runs in this process),
    or the Dask cluster at ``scheduler`` (reached within ``scheduler_timeout_s``).
    Finished cases are read from and written to ``cache_dir`` (default
    :func:`default_cache_dir`); the result has a ``cached`` column saying which
    were reused, and ``attrs["n_failed"]`` counts the failed cases. Ctrl-C raises
    :class:`SweepInterrupted` once the pending cases are cancelled.

    ``batch``: the cases one task carries (issue 37 item 5: a scheduler handed 1e5 tasks of a second each spends
    more on the tasks than on the runs); default :func:`batch_size`, about 16 tasks per worker. A task's cases are
    stored as the task returns: an interrupted sweep loses the cases of its unfinished tasks. The results do not
    depend on it.
    """
    scheduler_timeout_s = _check_sweep_options(cases, workers, scheduler, scheduler_timeout_s)
    if batch is not None and not (isinstance(batch, int) and not isinstance(batch, bool) and batch >= 1):
        raise ConfigError("batch", batch, "an integer >= 1 (cases per task)")
    estimates = validate_cases(cases)
    cache = _store_dir(cache_dir)
    rows = cases.to_dict(orient="records")
    specs = [case_spec(r) for r in rows]
    keys = [case_key(s) for s in specs]
    results, todo = _stored_results(cache, keys)
    todo, repeats = _computed_once(keys, todo, description)
    local = None if scheduler is not None else workers if workers is not None else (os.cpu_count() or 1)
    _say_how_long(description, [estimates[i] for i in todo], local)
    client = _client(scheduler, scheduler_timeout_s, description, todo)
    bar = _bar(len(rows), len(rows) - len(todo), description) if progress and todo else None

    def finish(i: int, res: dict) -> None:
        res = dict(res, cached=False)
        if not res.get("error"):
            _store(cache, keys[i], specs[i], res)
        results[i] = res
        if bar is not None:
            bar.update(1)

    pool = None
    futures: list = []
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if client is not None:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    size = batch if batch is not None else batch_size(len(todo), n_workers)
    tasks = [todo[a : a + size] for a in range(0, len(todo), size)]
    try:
        if todo and client is not None:
            from dask.distributed import as_completed as dask_completed

            futures = client.map(run_cases, [[rows[i] for i in task] for task in tasks], pure=False)
            index = {f.key: task for f, task in zip(futures, tasks, strict=True)}
            for fut in dask_completed(futures):
                for i, res in zip(index[fut.key], fut.result(), strict=True):
                    finish(i, res)
        elif todo and (n_workers == 1 or len(todo) == 1):
            for i in todo:
                finish(i, run_case(rows[i]))
        elif todo:
            pool = ProcessPoolExecutor(max_workers=min(n_workers, len(tasks)), initializer=_worker_init)
            pending = {pool.submit(run_cases, [rows[i] for i in task]): task for task in tasks}
            for fut in as_completed(pending):
                for i, res in zip(pending[fut], fut.result(), strict=True):
                    finish(i, res)
    except KeyboardInterrupt:
        if client is not None:
            client.cancel(futures)
        if pool is not None:
            _kill_pool(pool)
            pool = None
        kept = sum(1 for r in results.values() if not r.get("error"))
        raise SweepInterrupted(kept, len(rows), cache) from None
    finally:
        if pool is not None:
            pool.shutdown(wait=True)
        if client is not None:
            client.close()
        if bar is not None:
            bar.close()
    for i, first in repeats.items():
        results[i] = dict(results[first])
    res = pd.DataFrame([results[i] for i in range(len(rows))])
    out = pd.concat([cases.reset_index(drop=True), res], axis=1)
    out.attrs["n_failed"] = int((res.error != "").sum())
    return out


#: the tasks per worker a sweep aims at by default: enough to balance uneven cases, few enough for a scheduler
TASKS_PER_WORKER = 16


def batch_size(n_cases: int, n_workers: int) -> int:
    """The cases per task by default: about :data:`TASKS_PER_WORKER` tasks per worker, at least one case each."""
    return max(1, n_cases // (max(1, n_workers) * TASKS_PER_WORKER))


def run_cases(rows: list[dict]) -> list[dict]:
    """:func:`run_case` of each row in turn: one task of a sweep (``batch`` cases)."""
    return [run_case(row) for row in rows]


#: a sweep estimated to run longer than this says so before it starts, s
SAY_FROM_S = 60.0


def _say_how_long(description: str, estimates: list[float], workers: int | None) -> None:
    """One line on stderr before a long sweep (issue 38 item 8: `study monte_carlo --seeds 20` ran 35-60 minutes
    with no word before it): the cases to compute and their estimated time (the size estimate: rough)."""
    from arecibo_casadi.simulate.budget import duration_text

    total = float(sum(estimates))
    if total <= SAY_FROM_S:
        return
    n = max(1, min(workers or 1, len(estimates)))
    where = f"about {duration_text(total / n)} on {n} local worker(s)" if workers is not None else ""
    print(
        f"{description}: {len(estimates)} case(s) to compute, about {duration_text(total)} of runs by the size "
        f"estimate (rough){': ' + where if where else ''}; finished cases are kept (Ctrl-C and rerun to resume)",
        file=sys.stderr,
    )


def _computed_once(keys: list[str], todo: list[int], description: str) -> tuple[list[int], dict[int, int]]:
    """(the rows to compute, {a repeated row: the row it repeats}): two rows of one case are computed once and
    said (issue 38 item 4: a sweep computed two identical rows twice)."""
    first: dict[str, int] = {}
    repeats: dict[int, int] = {}
    for i in todo:
        if keys[i] in first:
            repeats[i] = first[keys[i]]
        else:
            first[keys[i]] = i
    if repeats:
        pairs = ", ".join(f"row {i} = row {j}" for i, j in repeats.items())
        print(f"{description}: {len(repeats)} repeated case(s) computed once ({pairs})", file=sys.stderr)
    return [i for i in todo if i not in repeats], repeats


def _kill_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a process pool now: cancel what is queued, kill the workers (a running case is lost, not stored)."""
    processes = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        try:
            proc.kill()
        except (OSError, AttributeError):
            pass
    for proc in processes:
        proc.join(timeout=5)


__all__ = [
    "RESULT_METRICS",
    "SweepInterrupted",
    "case_key",
    "case_spec",
    "default_cache_dir",
    "batch_size",
    "run_case",
    "run_cases",
    "run_sweep",
    "validate_cases",
]
