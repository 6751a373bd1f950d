"""Validation against MoorDyn v2 (issue 16): the same discrete lumped-mass system, integrated by the peer.

MoorDyn (optional: ``pip install -e ".[validation]"``) is the field's lumped-mass line code. With rigid tower tops
and no wind it expresses the discrete system we integrate, element for element:

- each chain is a MoorDyn line of ``n_elements`` segments from a fixed point (its tower top) to a point of a free
  body (its attachment), with the chain's unstretched length, EA, mass per length;
- the element dashpot: given as MoorDyn's own damping ratio (``BA/-zeta`` negative), from which MoorDyn builds
  BA = zeta l_e sqrt(EA m) on the strain rate, i.e. a dashpot C = BA / l_e = zeta sqrt(EA m) on the rate of
  stretch. The thesis's C = 2 xi A sqrt(rho E) = 2 xi sqrt(EA m) (errata 3) is zeta = 2 xi; the material law's
  is 2 xi N / 5. Written from the configuration here, not from the model's damping code, so the comparison checks
  that code;
- the platform is a free body of the platform's mass and principal inertia (the line end masses MoorDyn lumps at
  the attachment points, as we do);
- fluid density zero (no buoyancy, no drag, no added mass), the seabed far below, the system shifted down under
  MoorDyn's free surface; coordinates written with 17 significant digits.

MoorDyn has no tower-top springs, air drag or wind, and its seabed and surface must be kept out of the way: the
configurations it can express are those of :func:`.moorpy.check_expressible` with the air density set
to zero (:func:`expressible_config`).

The peer's own state is written in its binary state format (the format of its ``moorpy_export``): the body's
position, unit quaternion (x, y, z, w) and velocities, a placeholder per point, and each line's internal nodes
(position and velocity). So a run starts exactly where we say: at our equilibrium (the static check: does
MoorDyn stay there?), or displaced along one of our modes (free decay: frequency and damping of that mode).

MoorDyn's Python extension can abort when the interpreter exits, so every run is a subprocess
(:func:`run_moordyn`) that writes its results to a file and leaves with ``os._exit``.
"""

from __future__ import annotations

import json
import math
import os
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.errors import AreciboError, ConfigError
from arecibo_casadi.model.cables import MATERIAL_CALIBRATION_ELEMENTS
from arecibo_casadi.model.geometry import derive

#: MoorDyn's z: everything is shifted down by this, m (its free surface is z = 0)
Z_SHIFT_M = -500.0
#: its water depth (the seabed), m: far below everything
DEPTH_M = 10000.0
#: the MoorDyn state format version we write (MoorDyn 2.7)
STATE_VERSION = (2, 7)


def available() -> bool:
    try:
        import moordyn  # noqa: F401
    except ImportError:
        return False
    return True


def version() -> str:
    from importlib.metadata import version as _v

    return _v("moordyn")


def expressible_config(config: AreciboConfig) -> AreciboConfig:
    """``config`` as MoorDyn can express it: rigid tower tops and no air (checked), ConfigError otherwise."""
    from arecibo_casadi.peers.moorpy import check_expressible

    check_expressible(config)
    if config.aero.air_density_kg_m3 != 0.0:
        raise ConfigError("aero.air_density_kg_m3", config.aero.air_density_kg_m3, "0 (MoorDyn's fluid is off)")
    if config.cables.damping_law == "literal":
        raise ConfigError("cables.damping_law", "literal", "thesis or material (a constant dashpot per element)")
    return config


@dataclass(frozen=True)
class MoorDynLine:
    """One chain as a MoorDyn line: tower top (our z), attachment (body frame), and the line-type numbers."""

    name: str
    tower_top_m: np.ndarray
    attach_body_m: np.ndarray
    unstretched_length_m: float
    ea_n: float
    mass_per_length_kg_m: float
    zeta: float  #: MoorDyn's line damping ratio (its BA = zeta l_e sqrt(EA m))


def moordyn_lines(config: AreciboConfig) -> list[MoorDynLine]:
    """The chains of ``config`` as MoorDyn lines (numbers from the project's derived values)."""
    from arecibo_casadi.peers.moorpy import line_numbers

    n = config.n_elements
    law = config.cables.damping_law
    if law not in ("thesis", "material"):
        raise ConfigError("cables.damping_law", law, "thesis or material (a constant dashpot per element)")
    zeta = 2.0 * config.cables.damping_ratio * (n / MATERIAL_CALIBRATION_ELEMENTS if law == "material" else 1.0)
    out = []
    for ln in line_numbers(config):
        out.append(
            MoorDynLine(
                ln["name"],
                ln["tower_top_m"],
                ln["attach_body_m"],
                ln["unstretched_length_m"],
                ln["ea_n"],
                ln["mass_per_length_kg_m"],
                zeta,
            )
        )
    return out


def _f(x: float) -> str:
    return f"{float(x):.17g}"


def moordyn_input(config: AreciboConfig, cm_z_m: float, dt_s: float) -> str:
    """The MoorDyn input file of ``config`` (body at (0, 0, ``cm_z_m``) in our z; time step ``dt_s``)."""
    config = expressible_config(config)
    d = derive(config)
    lines = moordyn_lines(config)
    inertia = d.platform_inertia_kg_m2
    txt = [
        "Arecibo platform (arecibo_casadi.peers.moordyn)",
        "---------------------- LINE TYPES -----------------------------------",
        "TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx",
        "(name) (m) (kg/m) (N) (N-s/-) (N-m^2) (-) (-) (-) (-)",
    ]
    for j, ln in enumerate(lines):
        txt.append(f"chain{j} 0.1 {_f(ln.mass_per_length_kg_m)} {_f(ln.ea_n)} {_f(-ln.zeta)} 0 0 0 0 0")
    txt += [
        "---------------------- BODIES -----------------------------------",
        "ID Attachment X0 Y0 Z0 r0 p0 y0 Mass CG* I* Volume CdA* Ca*",
        "(#) (word) (m) (m) (m) (deg) (deg) (deg) (kg) (m) (kg-m^2) (m^3) (m^2) (-)",
        f"1 free 0 0 {_f(cm_z_m + Z_SHIFT_M)} 0 0 0 {_f(config.platform.mass_kg)} 0 "
        f"{'|'.join(_f(x) for x in inertia)} 0 0 0",
        "---------------------- POINTS -----------------------------------",
        "ID Attachment X Y Z Mass Volume CdA Ca",
        "(#) (word) (m) (m) (m) (kg) (m^3) (m^2) (-)",
    ]
    for j, ln in enumerate(lines):
        t = ln.tower_top_m + np.array([0.0, 0.0, Z_SHIFT_M])
        a = ln.attach_body_m
        txt.append(f"{2 * j + 1} fixed {_f(t[0])} {_f(t[1])} {_f(t[2])} 0 0 0 0")
        txt.append(f"{2 * j + 2} body1 {_f(a[0])} {_f(a[1])} {_f(a[2])} 0 0 0 0")
    txt += [
        "---------------------- LINES -----------------------------------",
        "ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs",
        "(#) (name) (#) (#) (m) (-) (-)",
    ]
    for j, ln in enumerate(lines):
        txt.append(f"{j + 1} chain{j} {2 * j + 1} {2 * j + 2} {_f(ln.unstretched_length_m)} {config.n_elements} -")
    txt += [
        "---------------------- OPTIONS -----------------------------------",
        "0 writeLog",
        f"{_f(dt_s)} dtM",
        f"{_f(config.gravity_m_s2)} g",
        "0 rho",
        f"{_f(DEPTH_M)} WtrDpth",
        "0 kBot",
        "0 cBot",
        "1 disableOutput",
        "1 disableOutTime",
        "------------------------- need this line -------------------------------------",
    ]
    return "\n".join(txt) + "\n"


def state_bytes(config: AreciboConfig, state: np.ndarray) -> bytes:
    """Our state x = [q; v] in MoorDyn's binary state format (body, a placeholder per point, line nodes)."""
    from scipy.spatial.transform import Rotation

    from arecibo_casadi.model.state import StateLayout

    lay = StateLayout(config.n_elements, len(derive(config).chains))
    q, v = state[: lay.nq], state[lay.nq :]
    shift = np.array([0.0, 0.0, Z_SHIFT_M])
    phi, theta, psi = q[lay.euler]
    quat = Rotation.from_euler("ZYX", [psi, theta, phi]).as_quat()  # R = Rz Ry Rx, (x, y, z, w)
    omega = Rotation.from_euler("ZYX", [psi, theta, phi]).apply(v[lay.euler])  # our v: body rates; MoorDyn's: inertial
    data = struct.pack("<QQ", 1, 13) + struct.pack("<13d", *(q[lay.cm] + shift), *quat, *v[lay.cm], *omega)
    n_inst = 1
    n_chains = len(derive(config).chains)
    for _ in range(2 * n_chains):
        data += struct.pack("<QQ", 1, 6) + struct.pack("<6d", *([0.0] * 6))
        n_inst += 1
    for j in range(n_chains):
        data += struct.pack("<QQ", config.n_elements - 1, 6)
        for k in range(1, config.n_elements):
            idx = lay.node(j, k)
            data += struct.pack("<6d", *(q[idx] + shift), *v[idx])
        n_inst += 1
    header = b"MoorDyn" + struct.pack("<BB", *STATE_VERSION)
    return header + struct.pack("<QQ", len(data) // 8 + 1, n_inst) + data


def mode_state(modal, mode: int, amplitude_m: float) -> np.ndarray:
    """The state of ``modal``'s linear solution Re(phi e^(lambda t)) at t = 0 for ``mode`` (0-based): displaced along
    the mode and moving with it, so a damped (complex) mode starts pure, not only its real part at rest.

    Scaled so that the largest node or centre-of-mass displacement is ``amplitude_m`` (m).
    """
    lay = modal.layout
    dq = modal.coordinate_map @ modal.shapes[:, mode]
    dq = dq / dq[np.argmax(np.abs(dq[: lay.euler.start]))]  # real at the largest translation
    dq = dq * amplitude_m
    x = modal.equilibrium.state.copy()
    x[: lay.nq] += np.real(dq)
    # v = d q / dt except for the rotations, whose v is the body rate: equal to the Euler rates at level rest
    x[lay.nq :] += np.real(modal.eigenvalues[mode] * dq)
    return x


def run_moordyn(
    config: AreciboConfig,
    state: np.ndarray,
    duration_s: float,
    output_step_s: float,
    *,
    dt_s: float = 1e-4,
    breaks: tuple[tuple[float, int], ...] = (),
    timeout_s: float = 600.0,
) -> dict:
    """Integrate ``config`` in MoorDyn from our ``state`` for ``duration_s``.

    ``state`` is one of our absolute states: an equilibrium at rest, or a moving one such as :func:`mode_state`'s
    (its node velocities and body rates are written into MoorDyn's state file by :func:`state_bytes`).

    ``breaks`` are (time s, chain index): the chain is detached from the platform at that time (MoorDyn's
    ``BreakLine`` at the attachment point; the freed line keeps swinging from its tower top). Returns times (s),
    the body's position (our z, m) and MoorDyn's body angles (rad) and velocities at each output time, the largest
    distance of any line node from its start over the run (m), and the wall time of the integration (s).
    """
    config = expressible_config(config)
    if not (math.isfinite(duration_s) and duration_s > 0 and 0 < output_step_s <= duration_s):
        raise ConfigError("duration_s", duration_s, "a duration > 0 s and an output step in (0, duration]")
    from arecibo_casadi.model.state import StateLayout

    lay = StateLayout(config.n_elements, len(derive(config).chains))
    with tempfile.TemporaryDirectory(prefix="arecibo-moordyn-") as tmp:
        folder = Path(tmp)
        (folder / "input.txt").write_text(moordyn_input(config, float(state[lay.cm][2]), dt_s))
        (folder / "state.bin").write_bytes(state_bytes(config, state))
        n_chains = len(derive(config).chains)
        nodes0 = np.array(
            [[state[lay.node(j, k)] for k in range(1, config.n_elements)] for j in range(n_chains)]
        ).reshape(n_chains, config.n_elements - 1, 3) + np.array([0.0, 0.0, Z_SHIFT_M])
        np.save(folder / "nodes0.npy", nodes0)
        job = {
            "n_lines": len(derive(config).chains),
            "n_elements": config.n_elements,
            "duration_s": duration_s,
            "output_step_s": output_step_s,
            "breaks": [[float(t), int(j)] for t, j in breaks],
        }
        (folder / "job.json").write_text(json.dumps(job))
        code = f"from arecibo_casadi.peers.moordyn import _worker; _worker({str(folder)!r})"
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout_s, cwd=folder
        )
        result = folder / "result.npz"
        if proc.returncode != 0 or not result.is_file():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
            raise AreciboError(f"MoorDyn run failed (exit {proc.returncode}): " + " | ".join(tail))
        with np.load(result) as r:
            out = {k: r[k] for k in r.files}
    # the first sample is our start (MoorDyn reports a loaded state only after its first step)
    nq = lay.nq
    out["times_s"] = np.concatenate([[0.0], out["times_s"]])
    out["body_position_m"] = np.vstack([state[lay.cm], out["body_position_m"] - np.array([0.0, 0.0, Z_SHIFT_M])])
    out["body_angles_rad"] = np.vstack([state[lay.euler], out["body_angles_rad"]])
    out["body_velocity"] = np.vstack([np.concatenate([state[nq:][lay.cm], np.zeros(3)]), out["body_velocity"]])
    out["wall_time_s"] = float(out["wall_time_s"])
    out["max_node_motion_m"] = float(out["max_node_motion_m"])
    return out


def _worker(folder: str) -> None:  # pragma: no cover - runs in the subprocess of run_moordyn
    """Run one MoorDyn job in ``folder`` (input.txt, state.bin, job.json) and write result.npz; then os._exit."""
    import contextlib
    import io
    import time

    import moordyn

    path = Path(folder)
    job = json.loads((path / "job.json").read_text())
    with contextlib.redirect_stdout(io.StringIO()):
        system = moordyn.Create(str(path / "input.txt"))
        moordyn.Init_NoIC(system, [], [])
        moordyn.LoadState(system, str(path / "state.bin"))
    body = moordyn.GetBody(system, 1)
    lines = [moordyn.GetLine(system, j + 1) for j in range(job["n_lines"])]
    n = job["n_elements"]
    # MoorDyn's getters report the loaded state only after a step: the start is the state we wrote
    start = np.load(path / "nodes0.npy")  # (lines, n - 1, 3), MoorDyn's z
    step = job["output_step_s"]
    n_out = int(round(job["duration_s"] / step))
    breaks = sorted(job["breaks"])
    times, pos, ang, vel = [], [], [], []
    moved = 0.0
    t = 0.0
    wall = time.perf_counter()
    for i in range(n_out):
        t_next = (i + 1) * step
        while breaks and breaks[0][0] <= t_next + 1e-12:
            t_break, chain = breaks.pop(0)
            if t_break > t + 1e-12:
                moordyn.Step(system, [], [], t, t_break - t)
                t = t_break
            # detach the chain from its attachment point on the body (point 2 j + 2; line j + 1)
            moordyn.BreakLine(system, moordyn.GetPoint(system, 2 * chain + 2), lines[chain])
        moordyn.Step(system, [], [], t, t_next - t)
        t = t_next
        r, v = moordyn.GetBodyState(body)
        times.append(t)
        pos.append(r[:3])
        ang.append(r[3:])
        vel.append(v)
        if not job["breaks"]:
            for line, ref in zip(lines, start, strict=True):
                for k in range(1, n):
                    moved = max(moved, float(np.linalg.norm(np.array(moordyn.GetLineNodePos(line, k)) - ref[k - 1])))
    wall = time.perf_counter() - wall
    np.savez(
        path / "result.npz",
        times_s=np.array(times),
        body_position_m=np.array(pos),
        body_angles_rad=np.array(ang),
        body_velocity=np.array(vel),
        max_node_motion_m=moved,
        wall_time_s=wall,
    )
    sys.stdout.flush()
    os._exit(0)  # MoorDyn's extension can abort at interpreter exit: leave before it runs


def fit_damped_mode(times_s: np.ndarray, signal: np.ndarray, guess_hz: float) -> tuple[float, float, float]:
    """(natural frequency Hz, damping ratio, rms residual / amplitude) of y = c + A e^(-s t) cos(w t + p).

    A least-squares fit started at ``guess_hz`` with no damping; the residual says how pure the decay is.
    """
    from scipy.optimize import least_squares

    y = np.asarray(signal, dtype=float)
    t = np.asarray(times_s, dtype=float)
    c0 = float(np.mean(y))
    amp = float(np.max(np.abs(y - c0)))
    w0 = 2 * math.pi * guess_hz
    # phase and amplitude guess from a projection on cos and sin at the guessed frequency
    basis = np.column_stack([np.cos(w0 * t), np.sin(w0 * t), np.ones_like(t)])
    a, b, c = np.linalg.lstsq(basis, y, rcond=None)[0]

    def residual(p):
        ca_, cb, cc, s, w = p
        return (cc + np.exp(-s * t) * (ca_ * np.cos(w * t) + cb * np.sin(w * t)) - y) / amp

    fit = least_squares(residual, [a, b, c, 0.0, w0], x_scale=[amp, amp, amp, 1e-3, w0], xtol=1e-14, ftol=1e-14)
    _, _, _, s, w = fit.x
    wn = math.hypot(s, w)
    return wn / (2 * math.pi), s / wn, float(np.sqrt(np.mean(fit.fun**2)))


__all__ = [
    "available",
    "expressible_config",
    "fit_damped_mode",
    "moordyn_input",
    "moordyn_lines",
    "run_moordyn",
    "state_bytes",
    "version",
]
