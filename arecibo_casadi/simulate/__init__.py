"""Time-domain wind runs (chapter 6): ``simulate(config, wind, duration_s, integrator=...)``.

A run starts from the zero-wind equilibrium of the configuration (the
thesis's settled state) or a given state, applies the wind (a
:class:`~arecibo_casadi.model.wind.SteadyWind` is ramped from 0.1 s to 1.1 s
as in the thesis; pass a :class:`~arecibo_casadi.model.wind.WindField` for
other ramps or turbulence) and integrates in chunks of ``chunk_s`` with one
reused integrator. It returns a :class:`Simulation`: the time series of the
metrics (:mod:`arecibo_casadi.simulate.metrics`), their indicators, the solver
statistics and the wall time. A failed run raises
:class:`~arecibo_casadi.errors.IntegrationError` with the time reached.
"""

from __future__ import annotations

import time

import numpy as np

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import Equilibrium, solve_equilibrium
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.infra.interrupt import set_phase
from arecibo_casadi.model.assemble import structure_of
from arecibo_casadi.model.wind import CALM, SteadyWind, WindField
from arecibo_casadi.simulate.integrators import DEFAULT_INTEGRATOR, INTEGRATORS, SolverOptions, get_backend
from arecibo_casadi.simulate.metrics import INDICATOR_METRICS, indicator_values, time_series_columns
from arecibo_casadi.simulate.problem import ProblemShape, build_problem
from arecibo_casadi.simulate.result import Simulation, load_simulation
from arecibo_casadi.simulate.run import (
    RunLoop,
    as_wind_field,
    check_number,
    check_start,
    check_start_state,
    output_steps,
    run_parameters,
)


def _reference(config: AreciboConfig, reference: Equilibrium | None) -> Equilibrium:
    """The zero-wind equilibrium of ``config`` that defines the focal plane (ConfigError for one of another)."""
    if reference is None:
        return solve_equilibrium(config)
    if reference.config != config:
        raise ConfigError("reference", reference.config.name, "an equilibrium of the configuration being run")
    return reference


def _operation(config, reference, p, ramped, operation, x_start):
    """(the run's operation inputs or None, its start state): ``operation`` is (track, temperature_ramp, controller,
    jacks, sensors); jacks set before the run start it from that static state."""
    if not ramped:
        return None, x_start
    from arecibo_casadi.control.inputs import operation_inputs
    from arecibo_casadi.equilibrium import static_state

    inputs = operation_inputs(config, reference, p, ramped, *operation)
    if np.any(inputs.strokes_at(0.0)):
        q = static_state(config, inputs.parameters_at(0.0), reference.q)
        x_start = np.concatenate([q, np.zeros_like(q)])
    return inputs, x_start


def _simulation(
    config,
    wind_field,
    integrator,
    options,
    duration_s,
    output_step_s,
    times,
    states,
    loop,
    p,
    inputs,
    reference,
    structure,
    wall,
    start: str = "rest",
    statistics_from_s: float = 0.0,
    extra_damping_per_s: float = 0.0,
) -> Simulation:
    """The :class:`Simulation` of a finished run: its time series, indicators (after ``statistics_from_s``) and
    statistics."""
    p_run = loop.parameters_at(times, p) if inputs is not None else p
    data = time_series_columns(
        structure, times, states, wind_field.velocity(times), p_run, reference, compiled=loop.compiled
    )
    extras = {} if inputs is None else {"decisions": inputs.log, "operation": inputs.describe()}
    if inputs is not None and inputs.controller is not None:
        from arecibo_casadi.control.inputs import jack_moves

        extras["jack_moves"] = jack_moves(inputs.log, inputs.jacks.travel_m)
        if inputs.estimator is not None:
            extras["estimates"] = inputs.estimator.log
    if inputs is not None:
        data.update(inputs.columns(times, p_run))
    return Simulation(
        config=config,
        wind=wind_field,
        integrator=integrator,
        options=options,
        duration_s=float(duration_s),
        output_step_s=float(output_step_s),
        times_s=times,
        states=states,
        data=data,
        indicator_values=indicator_values(data, from_s=statistics_from_s),
        stats=loop.solver_stats(wall, duration_s),
        reference=reference,
        extras=extras,
        start=start,
        statistics_from_s=float(statistics_from_s),
        extra_damping_per_s=float(extra_damping_per_s),
    )


def simulate(
    config: AreciboConfig,
    wind: SteadyWind | WindField = CALM,
    duration_s: float = 70.0,
    *,
    integrator: str = DEFAULT_INTEGRATOR,
    output_step_s: float = 0.1,
    rtol: float | None = None,
    atol: float | None = None,
    step_s: float | None = None,
    max_order: int | None = None,
    jit: bool | None = None,
    max_steps: int = 50_000_000,
    x0: np.ndarray | None = None,
    reference: Equilibrium | None = None,
    chunk_s: float = 10.0,
    progress: bool = False,
    extra_damping_per_s: float = 0.0,
    track=None,
    temperature_ramp=None,
    controller=None,
    jacks=None,
    sensors=None,
    start: str = "rest",
    statistics_from_s: float = 0.0,
) -> Simulation:
    """Integrate ``config`` under ``wind`` for ``duration_s`` and return a :class:`Simulation`.

    ``integrator`` is a name of :data:`~arecibo_casadi.simulate.integrators.INTEGRATORS`;
    ``rtol``/``atol`` (adaptive) or ``step_s`` (fixed-step) override its defaults;
    ``max_steps`` bounds the steps per output step (SUNDIALS) or per chunk (scipy).
    ``x0`` (absolute state, default the zero-wind equilibrium) starts the run;
    ``reference`` is the zero-wind equilibrium that defines the focal plane
    (solved when not given). ``progress`` prints a bar on stderr for runs
    longer than two seconds. ``extra_damping_per_s`` adds the settle's
    mass-proportional damping (zero at rest, so it moves no equilibrium; see
    :mod:`arecibo_casadi.simulate.settle`); the thesis's runs have none.

    The telescope in operation (issue 26, :mod:`arecibo_casadi.control`): ``track`` (a
    :class:`~arecibo_casadi.control.track.Track`) moves the dome and the arm (the run starts from the equilibrium
    at its first waypoint), ``temperature_ramp`` (a :class:`~arecibo_casadi.control.track.TemperatureRamp`)
    warms or cools the cables, ``controller`` (a name of :data:`~arecibo_casadi.control.registry.CONTROLLERS`,
    'tietrk' or 'mpc', or an object keeping its contract) moves the jacks of locked tiedowns within ``jacks``
    (:class:`~arecibo_casadi.control.jacks.Jacks`); the
    decisions are in ``extras["decisions"]``. ``sensors`` is what the controller reads: None or 'perfect' (the mean
    true outputs since its last decision, the reference), 'observatory' (the distomats and load cells through a
    Kalman filter, :mod:`arecibo_casadi.control.estimator`; the filter's log in ``extras["estimates"]``), or a
    :class:`~arecibo_casadi.control.estimator.Sensors` or ``Estimator``.

    ``start`` (:data:`~arecibo_casadi.simulate.run.STARTS`): ``'rest'``, the zero-wind equilibrium (or ``x0``);
    ``'mean_wind'``, the steady-wind equilibrium of the wind's mean, for a wind without a ramp: what is left to
    build up is the gusts' response; ``'stationary'``, that equilibrium plus the linearised model's periodic response
    to the run's own gusts at t = 0 (:func:`~arecibo_casadi.spectral.periodic_response`): nothing left to build up
    in the linear part (issue 37 item 1). ``statistics_from_s``: the indicators are over the samples after it (a
    spin-up left out), as a case table's column of the same name.
    """
    # every check before any graph is built
    from arecibo_casadi.equilibrium import check_inputs

    check_inputs(config)
    n_out = output_steps(duration_s, output_step_s)
    # "auto" gusts decided for this run: harmonics where they do not repeat within it, else a series
    # coherent gusts' points placed on this configuration's structure
    wind_field = as_wind_field(wind).resolved(duration_s).placed(config)
    backend = get_backend(integrator)
    options = SolverOptions(rtol=rtol, atol=atol, step_s=step_s, max_order=max_order, jit=jit, max_steps=max_steps)
    backend.check_options(options, output_step_s)
    check_number("chunk_s", chunk_s, strict=True)
    check_number("extra_damping_per_s", extra_damping_per_s)
    x0 = check_start_state(config, x0)
    config = _operation_checks(config, track, temperature_ramp, controller, jacks, x0, reference)
    _check_sensors(sensors, controller)
    _check_start(start, statistics_from_s, duration_s, wind_field, x0, track, controller)

    set_phase("building the graph")
    reference = _reference(config, reference)
    x_start = reference.state if x0 is None else x0
    if start in ("mean_wind", "stationary"):
        steady = solve_equilibrium(config, wind_field.mean, reference=reference)
        x_start = steady.state
        if start == "stationary":
            from arecibo_casadi.spectral import periodic_response

            x_start = periodic_response(config, wind_field, steady, [0.0], extra_damping_per_s=extra_damping_per_s)[
                :, 0
            ]
    structure = structure_of(config)
    chunk_outputs = int(round(chunk_s / output_step_s))
    # a gust series is fed window by window: the window covers the longest chunk
    n_window = wind_field.window_samples(max(1, min(n_out, chunk_outputs)) * output_step_s)
    from arecibo_casadi.control.inputs import ramped_parameters
    from arecibo_casadi.equilibrium import temperature_direction

    heated = temperature_direction(config)[0] if temperature_ramp is not None else ()
    ramped = ramped_parameters(structure.parameter_layout, track is not None, heated, controller is not None)
    problem = build_problem(
        ProblemShape(
            structure,
            wind_field.n_harmonics,
            n_window=n_window,
            ramped=ramped,
            points_per_cable=wind_field.points_per_cable,
        )
    )
    # the parameters the reference holds at: the 'height' jacks keep the tension it solved (they act slowly)
    p = run_parameters(reference, extra_damping_per_s)
    inputs, x_start = _operation(
        config, reference, p, ramped, (track, temperature_ramp, controller, jacks, sensors), x_start
    )
    P = problem.parameters(x_start, 0.0, wind_field.parameters(0.0, n_window), p)
    loop = RunLoop(problem, backend, options, P, f"{integrator} run", wind=wind_field, inputs=inputs)
    loop.prepare(n_out, output_step_s, chunk_outputs)  # built before the clock starts: build time is counted apart
    set_phase("integration")
    t_wall = time.perf_counter()
    progress_bar = f"{integrator} {duration_s:g} s" if progress else None
    Z = loop.chunks(np.zeros(problem.nx), n_out, output_step_s, chunk_outputs, progress=progress_bar)
    wall = time.perf_counter() - t_wall

    set_phase(f"post-processing (the {duration_s:g} s run was complete)")
    times = output_step_s * np.arange(n_out + 1)
    states = Z + x_start[:, None]
    return _simulation(
        config,
        wind_field,
        integrator,
        options,
        duration_s,
        output_step_s,
        times,
        states,
        loop,
        p,
        inputs,
        reference,
        structure,
        wall,
        start,
        statistics_from_s,
        extra_damping_per_s,
    )


def _check_sensors(sensors, controller) -> None:
    """``sensors`` names a known kind (:func:`~arecibo_casadi.control.estimator.estimator_for` refuses others) and
    has a controller to read them."""
    from arecibo_casadi.control.estimator import estimator_for

    if estimator_for(sensors) is not None and controller is None:
        raise ConfigError("sensors", "given", "left out without a controller (nobody reads them)")


def _check_start(start, statistics_from_s, duration_s, wind_field, x0, track, controller) -> None:
    """The run's start and statistics window (:func:`~arecibo_casadi.simulate.run.check_start`), and what a start
    in the mean wind excludes: a ramp, a start state, a track or a controller (each sets the start itself)."""
    check_start(start, statistics_from_s, duration_s, wind_field.mean.speed_m_s, wind_field.turbulence is not None)
    if start == "rest":
        return
    if wind_field.ramp is not None:
        raise ConfigError(
            "start",
            start,
            "'rest' with a ramp (a run from the mean wind is at full wind from t = 0: WindField(ramp=None))",
        )
    for name, given in (("x0", x0), ("track", track), ("controller", controller)):
        if given is not None:
            raise ConfigError(name, "given", f"left out with start={start!r} (the run starts in the mean wind)")


def _operation_checks(config, track, temperature_ramp, controller, jacks, x0, reference) -> AreciboConfig:
    """Refusals of the operating inputs before any graph is built; the configuration at the track's start."""
    from arecibo_casadi.control.jacks import Jacks
    from arecibo_casadi.control.track import TemperatureRamp, Track

    if track is not None and not isinstance(track, Track):
        raise ConfigError("track", type(track).__name__, "a Track (arecibo_casadi.control.Track)")
    if temperature_ramp is not None:
        if not isinstance(temperature_ramp, TemperatureRamp):
            raise ConfigError("temperature_ramp", type(temperature_ramp).__name__, "a TemperatureRamp")
    if jacks is not None and not isinstance(jacks, Jacks):
        raise ConfigError("jacks", type(jacks).__name__, "a Jacks (arecibo_casadi.control.Jacks)")
    if jacks is not None and controller is None:
        raise ConfigError("jacks", "given", "left out without a controller (nothing moves the jacks)")
    if controller is not None:
        from arecibo_casadi.control.registry import controller_names, is_controller

        if isinstance(controller, str) and controller not in controller_names():
            raise ConfigError(
                "controller", controller, f"one of {', '.join(controller_names())} or a controller object"
            )
        if not isinstance(controller, str) and not is_controller(controller):
            raise ConfigError(
                "controller",
                type(controller).__name__,
                "an object with period_s, prepare and decide (control.registry)",
            )
        if config.network.tiedowns != "locked":
            raise ConfigError(
                "network.tiedowns",
                config.network.tiedowns,
                "'locked' with a controller (the jacks hold their length between moves)",
            )
    if (track is not None or controller is not None) and (x0 is not None or reference is not None):
        raise ConfigError("x0", "given", "left out with a track or a controller (the run starts at its equilibrium)")
    if track is not None:
        az, za, cza = track.at(0.0)
        config = config.replace(
            **{
                "instruments.azimuth_deg": float(((az + 360.0) % 720.0) - 360.0),
                "instruments.dome_zenith_deg": float(za),
                "instruments.carriage_zenith_deg": float(cza),
            }
        )
    return config


__all__ = ["INDICATOR_METRICS", "INTEGRATORS", "Simulation", "SolverOptions", "load_simulation", "simulate"]
