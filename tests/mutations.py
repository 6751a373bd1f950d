"""Mutation check: apply, one at a time, changes that make the physics wrong, and see which tests catch each.

    python tests/mutations.py              # writes docs/mutations.md
    python tests/mutations.py --out DIR
    python tests/mutations.py --only gust  # rerun the mutations whose name matches, keep the report's other rows

A mutation may name its own tests (a fifth entry): the ones that check its term, so that a later part of the model
does not pay for the whole targeted suite.

Each mutation is applied to a copy of the package in a temporary folder (the working tree is never touched);
the targeted tests run against the copy. A mutation that no test catches is a hole in the test suite.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = [
    "tests/test_physics_checks.py",
    "tests/test_wind.py",
    "tests/test_modal.py",
    "tests/test_equilibrium.py",
    "tests/test_model.py",
    "tests/test_network.py",
    "tests/test_failure.py",
    "tests/test_radau.py",
    "tests/test_moordyn.py",
]

#: the targeted tests take about 70 s a mutation (14 in 16 minutes here); one that makes them run past this is caught
TIMEOUT_S = 420.0

#: (name, file, text, replacement): the changes of issue 12 and a few more
MUTATIONS = [
    (
        "cable damping halved",
        "arecibo_casadi/model/cables.py",
        "return 2.0 * damping_ratio * area * ca.sqrt(density * modulus)",
        "return 1.0 * damping_ratio * area * ca.sqrt(density * modulus)",
    ),
    (
        "Ablow-Schechter normal loading +10 %",
        "arecibo_casadi/model/aero.py",
        "return 0.5 - 0.1 * ca.cos(phi) + 0.1 * ca.sin(phi) - 0.4 * ca.cos(2 * phi) - 0.011 * ca.sin(2 * phi)",
        "return 1.1 * (0.5 - 0.1 * ca.cos(phi) + 0.1 * ca.sin(phi) - 0.4 * ca.cos(2 * phi) - 0.011 * ca.sin(2 * phi))",
    ),
    (
        "tangential cable drag's sign flipped",
        "arecibo_casadi/model/aero.py",
        "tangential = k_drag * loading_tangential(phi)",
        "tangential = -k_drag * loading_tangential(phi)",
    ),
    (
        "von Karman lateral and vertical length scales doubled and quadrupled",
        "arecibo_casadi/model/wind.py",
        '"von_karman": {"sigma": (1.0, 1.0), "length": (0.5, 0.5)}',
        '"von_karman": {"sigma": (1.0, 1.0), "length": (1.0, 2.0)}',
    ),
    (
        "E A raised 5 %",
        "arecibo_casadi/model/assemble.py",
        "ea=area * modulus,",
        "ea=1.05 * area * modulus,",
    ),
    (
        "tower-top force without the half element lumped there",
        "arecibo_casadi/model/assemble.py",
        "top_forces[j] = ca.norm_2(loads[0])",
        "top_forces[j] = ca.norm_2(loads[0] - 0.5 * m_e * gvec)",
    ),
    (
        "material damping law not scaled with the element count",
        "arecibo_casadi/model/cables.py",
        "return c_thesis * (n_elements / MATERIAL_CALIBRATION_ELEMENTS), 0.0",
        "return c_thesis, 0.0",
    ),
    (
        "constant-tension tiedowns without their own weight",
        "arecibo_casadi/model/assemble.py",
        "w_cable = weight * length",
        "w_cable = 0.0 * weight * length",
    ),
    (
        "locked tiedowns with half the weight term",
        "arecibo_casadi/model/assemble.py",
        "w_cable = weight * l_ref",
        "w_cable = 0.5 * weight * l_ref",
    ),
    (
        "several chains on a tower top: the exact balance without the radial projection",
        "arecibo_casadi/model/towers.py",
        'g -= (tension * gap / length if model == "exact" else tension) / k',
        "g -= tension / k",
    ),
    (
        "backstay expansion: tower-top shift without the spring share",
        "arecibo_casadi/model/geometry.py",
        "shift = k_b / (k_t + k_b) * e",
        "shift = e",
    ),
    (
        "Radau IIA: one Butcher coefficient off by 1e-5",
        "arecibo_casadi/simulate/radau.py",
        "[(88.0 - 7.0 * _S6) / 360.0, (296.0 - 169.0 * _S6) / 1800.0, (-2.0 + 3.0 * _S6) / 225.0],",
        "[(88.0 - 7.0 * _S6) / 360.0 + 1e-5, (296.0 - 169.0 * _S6) / 1800.0, (-2.0 + 3.0 * _S6) / 225.0],",
    ),
    (
        "RADAU5 error estimate with a wrong weight",
        "arecibo_casadi/simulate/radau.py",
        "DD = np.array([-(13.0 + 7.0 * _S6) / 3.0, (-13.0 + 7.0 * _S6) / 3.0, -1.0 / 3.0])",
        "DD = np.array([-(13.0 + 7.0 * _S6) / 3.0, (-13.0 + 7.0 * _S6) / 3.0, -1.0 / 30.0])",
    ),
    (
        "compiled RADAU5 loop: the controller's safety factor 0.9 -> 0.91",
        "arecibo_casadi/simulate/radau5_kernel.c",
        "const double fac = 0.9 * (2.0 * max_newton + 1.0)",
        "const double fac = 0.91 * (2.0 * max_newton + 1.0)",
    ),
    (
        "compiled RADAU5 loop: the error estimate's refinement skipped after a rejection",
        "arecibo_casadi/simulate/radau5_kernel.c",
        "if (err >= 1.0 && (ist[I_FIRST] || ist[I_REJECTED])) {",
        "if (err >= 1.0 && ist[I_FIRST]) {",
    ),
    (
        "compiled RADAU5 loop: steps cross the gusts' kinks",
        "arecibo_casadi/simulate/radau5_kernel.c",
        "  if (!(kink_dt > 0.0)) return h;",
        "  return h;",
    ),
    (
        "RADAU5 reference: steps cross the gusts' kinks",
        "arecibo_casadi/simulate/radau.py",
        "    if kinks is None or not kinks[1] > 0.0:\n        return h",
        "    if True:\n        return h",
    ),
    (
        "the run loop does not tell the integrator where the gusts' slope jumps",
        "arecibo_casadi/simulate/run.py",
        "runner.kinks = self.wind.kinks(t0) if self.wind is not None else None",
        "runner.kinks = None",
    ),
    (
        "a broken cable keeps half its force",
        "arecibo_casadi/simulate/problem.py",
        "area[j] = area[j] - a_k * ramp",
        "area[j] = area[j] - 0.5 * a_k * ramp",
    ),
    (
        "the rupture ramp runs backwards",
        "arecibo_casadi/simulate/problem.py",
        "ramp = lib.fmin(lib.fmax((t - t_k) / tau, 0.0), 1.0)",
        "ramp = lib.fmin(lib.fmax((t_k - t) / tau, 0.0), 1.0)",
    ),
    # issues 25-27
    (
        "the cm below the attachment plane left out of the body vectors",
        "arecibo_casadi/model/assemble.py",
        "lift = ca.vertcat(0, 0, P.cm_below_attachment_m)",
        "lift = ca.vertcat(0, 0, 0.0 * P.cm_below_attachment_m)",
        ("tests/test_record_physics.py",),
    ),
    (
        "tower tops that yield sideways store no spring energy",
        "arecibo_casadi/model/assemble.py",
        "sums.strain += 0.5 * k_tan * gamma**2",
        "sums.strain += 0.0 * k_tan * gamma**2",
        ("tests/test_model.py",),
    ),
    (
        "a gust series one record long",
        "arecibo_casadi/model/wind.py",
        "SERIES_OVERSAMPLING = 8",
        "SERIES_OVERSAMPLING = 1",
        ("tests/test_spectral.py",),
    ),
    # issue 26: the instruments and the jacks
    (
        "the instruments' rest mass without its parallel-axis term",
        "arecibo_casadi/model/instruments.py",
        "return slab_inertia + rest * (ca.dot(c, c) * eye - ca.mtimes(c, c.T)) + instruments",
        "return slab_inertia + instruments",
        ("tests/test_instruments.py", "tests/test_model.py"),
    ),
    (
        "the carriage house on the dome's half of the arm",
        "arecibo_casadi/model/instruments.py",
        "arc_direction(az, P.carriage_zenith_rad, -1.0)",
        "arc_direction(az, P.carriage_zenith_rad, 1.0)",
        ("tests/test_instruments.py", "tests/test_model.py"),
    ),
    (
        "the feed's commanded direction mirrored",
        "arecibo_casadi/model/instruments.py",
        "command = arc_direction(azimuth, zenith, 1.0)",
        "command = arc_direction(azimuth, zenith, -1.0)",
        ("tests/test_instruments.py",),
    ),
    (
        "the Gregorian's drag at the dome without its moment",
        "arecibo_casadi/model/assemble.py",
        "        return f_g, ca.cross(dome_body, ca.mtimes(rot.T, f_g))",
        "        return f_g, None",
        ("tests/test_instruments.py",),
    ),
    (
        "the cables cut to the composite centre's frame",
        "arecibo_casadi/model/assemble.py",
        "(P.tower_radius_m * ca.cos(angle) - own[0]) ** 2 + (P.tower_radius_m * ca.sin(angle) - own[1]) ** 2",
        "(P.tower_radius_m * ca.cos(angle) - body[0]) ** 2 + (P.tower_radius_m * ca.sin(angle) - body[1]) ** 2",
        ("tests/test_instruments.py",),
    ),
    (
        "the cables' moments about the platform's own centre",
        "arecibo_casadi/model/assemble.py",
        'sums.moment += ca.cross(ch["body"], ca.mtimes(rot.T, loads[n]))',
        'sums.moment += ca.cross(ch["body"] + centre, ca.mtimes(rot.T, loads[n]))',
        ("tests/test_instruments.py", "tests/test_model.py"),
    ),
    (
        "ramped parameters in the run's time instead of the chunk's",
        "arecibo_casadi/simulate/problem.py",
        "shift[index[name]] = rates[i] * t  #",
        "shift[index[name]] = rates[i] * (t_offset + t)  #",
        ("tests/test_control.py",),
    ),
    (
        "the jacks' strokes never reach the tiedowns",
        "arecibo_casadi/control/inputs.py",
        "            p[self.stroke_index] += s",
        "            p[self.stroke_index] += 0 * s",
        ("tests/test_control.py",),
    ),
    (
        "a stiffness of 1e20 N/m from a table or JSON read as finite (not rigid)",
        "arecibo_casadi/config/files.py",
        "and k >= RIGID_FROM_N_PER_M:",
        "and k > 1e300:",
        ("tests/test_config.py",),
    ),
    (
        "whole floats of integer fields left floats (the integer fields read off the wrong annotation)",
        "arecibo_casadi/config/fields.py",
        'if g.type == "int"}',
        'if g.type == "float"}',
        ("tests/test_config.py",),
    ),
    (
        "the stationary start's lines answered at -omega (the periodic response's sign of time)",
        "arecibo_casadi/spectral.py",
        "/ (1j * omega[None, :] - lam[:, None])",
        "/ (-1j * omega[None, :] - lam[:, None])",
        ("tests/test_spectral.py",),
    ),
    (
        "standard output not sent to stderr while a command runs (a solver's chatter in --json)",
        "arecibo_casadi/infra/process.py",
        "    os.dup2(2, 1)\n    sys.stdout = sys.stderr\n",
        "\n",
        ("tests/test_streams.py",),
    ),
    (
        "the tiedowns' fitted modulus ignored (the cables' used)",
        "arecibo_casadi/model/parameters.py",
        '            ("modulus_pa", td.modulus_pa),',
        '            ("modulus_pa", c.youngs_modulus_pa),',
        ("tests/test_record.py",),
    ),
    (
        "the tiedowns do not expand with the temperature",
        "arecibo_casadi/model/assemble.py",
        "l_u = l_ref * (1.0 + P.tiedown_thermal_strain)",
        "l_u = l_ref * (1.0 + 0.0 * P.tiedown_thermal_strain)",
        ("tests/test_record.py",),
    ),
    (
        "a temperature ramp moves the mainstays' strain only",
        "arecibo_casadi/control/inputs.py",
        "            p += self.per_kelvin * self.temperature.at(t)",
        '            p[self.index["thermal_strain"]] += '
        'self.per_kelvin[self.index["thermal_strain"]] * self.temperature.at(t)',
        ("tests/test_control.py",),
    ),
    (
        "the synthesised extremes' phases all zero",
        "arecibo_casadi/spectral.py",
        "phases = np.exp(2j * math.pi * rng.random((records, k.size)))",
        "phases = np.exp(0j * rng.random((records, k.size)))",
        ("tests/test_wind_statistics.py",),
    ),
    (
        "the narrow-band fatigue range moment 5 % high",
        "arecibo_casadi/fatigue.py",
        "return (2.0 * math.sqrt(2.0 * m0)) ** m * math.gamma(1.0 + m / 2.0), math.sqrt(m2 / m0)",
        "return 1.05 * (2.0 * math.sqrt(2.0 * m0)) ** m * math.gamma(1.0 + m / 2.0), math.sqrt(m2 / m0)",
        ("tests/test_fatigue.py",),
    ),
    (
        "the twin's raw rows without the gusts' direct term",
        "arecibo_casadi/spectral.py",
        "coefficients = C @ lines.V @ lines.modal + D @ lines.W",
        "coefficients = C @ lines.V @ lines.modal",
        ("tests/test_wind_statistics.py",),
    ),
    (
        "the lines' FFT sum without the conjugate lines (a complex, not a real, inverse FFT's half)",
        "arecibo_casadi/spectral.py",
        "hermitian = 0.5 * (spectrum[:, :half] + np.conj(spectrum[:, (n - np.arange(half)) % n]))",
        "hermitian = spectrum[:, :half]",
        ("tests/test_wind_statistics.py",),
    ),
    (
        "the run's outputs read from the states' memory untransposed",
        "arecibo_casadi/simulate/metrics.py",
        "args = [np.ascontiguousarray(given[name].T if given[name].ndim == 2 else given[name])",
        "args = [np.ascontiguousarray(given[name])",
        ("tests/test_simulate.py",),
    ),
    (
        "the lines' FFT sum read one sample late",
        "arecibo_casadi/spectral.py",
        "return full[:, np.arange(times.size) % n]",
        "return full[:, (np.arange(times.size) + 1) % n]",
        ("tests/test_wind_statistics.py",),
    ),
    (
        "a claim's relative tolerance applied as absolute",
        "arecibo_casadi/studies/claims.py",
        "return abs(ours / self.value - 1.0) <= self.tolerance",
        "return abs(ours - self.value) <= self.tolerance",
        ("tests/test_claims.py",),
    ),
    (
        "the MPC's tiedown floor per cable again",
        "arecibo_casadi/control/mpc.py",
        '"lo": np.tile(np.full(n, jacks.min_tension_n + self.tension_margin_n), N),',
        '"lo": np.tile(np.full(n, jacks.min_tension_n + self.tension_margin_n) * self.counts, N),',
        ("tests/test_control.py",),
    ),
    (
        "the relinearised MPC's sensitivity at the start's pose",
        "arecibo_casadi/control/mpc.py",
        "self.G = self._sensitivity(self._inputs.parameters_at(t, strokes))",
        "self.G = self._sensitivity(self._inputs.parameters_at(0.0, strokes))",
        ("tests/test_control.py",),
    ),
    (
        "the estimator's load-cell mean as one reading",
        "arecibo_casadi/control/estimator.py",
        'channels.append(("load", self.H_load, s.load_cell_sigma_n**2 / len(loads), np.mean(loads, axis=0)))',
        'channels.append(("load", self.H_load, s.load_cell_sigma_n**2, np.mean(loads, axis=0)))',
        ("tests/test_estimator.py",),
    ),
    (
        "the distomats read the corners' x, not their height",
        "arecibo_casadi/control/estimator.py",
        'return np.concatenate([output_vector(seen), [seen["height_m"], seen["pointing_rad"]], corners[:, 2]])',
        'return np.concatenate([output_vector(seen), [seen["height_m"], seen["pointing_rad"]], corners[:, 0]])',
        ("tests/test_estimator.py",),
    ),
    (
        "the estimator's readings not brought to the decision's time",
        "arecibo_casadi/control/estimator.py",
        "loads = [r + 0.5 * change[3 : 3 + n] for r in self._loads]",
        "loads = list(self._loads)",
        ("tests/test_estimator.py",),
    ),
    (
        "the MPC's set-up believes every later move free",
        "arecibo_casadi/control/mpc.py",
        "            step[:n] = 2 * inputs.jacks.travel_m",
        "            step[:] = 2 * inputs.jacks.travel_m",
        ("tests/test_control.py",),
    ),
    (
        "the spectral in-plane error the along-x distance only",
        "arecibo_casadi/spectral.py",
        '"error_in_fp_m": np.hypot(cm[0] - reference.cm_position_m[0], cm[1] - reference.cm_position_m[1]),',
        '"error_in_fp_m": np.abs(cm[0] - reference.cm_position_m[0]),',
        ("tests/test_spectral.py",),
    ),
    (
        "the bound's tiedown floor a kip soft",
        "arecibo_casadi/control/bound.py",
        "    lba = np.concatenate([lba_moves, floor])",
        "    lba = np.concatenate([lba_moves, floor - 1.0])",
        ("tests/test_control.py",),
    ),
    (
        "the spectral windowed rms without the window mean's variance",
        "arecibo_casadi/spectral.py",
        "mean_var = np.trapezoid(linear.output_spectra * fejer_kernel(f, per, dt)[None, :], f, axis=1)",
        "mean_var = np.trapezoid(linear.output_spectra * 0.0 * fejer_kernel(f, per, dt)[None, :], f, axis=1)",
        ("tests/test_spectral.py",),
    ),
    (
        "the estimator's covariance matching never raises a channel's variance",
        "arecibo_casadi/control/estimator.py",
        "            self.extra_variance[channel] = max(0.0, float(np.mean(squares - expect)))",
        "            self.extra_variance[channel] = 0.0",
        ("tests/test_estimator.py",),
    ),
    (
        "the MPC's corner slack on its first knot only",
        "arecibo_casadi/control/mpc.py",
        "kip * np.kron(np.ones((N, 1)), np.eye(n))",
        "kip * np.kron(np.eye(N, 1), np.eye(n)) + 1e3 * kip * np.kron(np.ones((N, 1)) - np.eye(N, 1), np.eye(n))",
        ("tests/test_control.py",),
    ),
    (
        "coherent gusts: every cable element reads the platform's gust point",
        "arecibo_casadi/model/assemble.py",
        "element_wind=lambda j, e: at(zones[j][e])",
        "element_wind=lambda j, e: at(0)",
        ("tests/test_coherence.py",),
    ),
    (
        "coherent gust series mixed by the coherence factor's transpose",
        "arecibo_casadi/model/wind.py",
        'return np.einsum("jpr,krj->kpj", factor, unit)',
        'return np.einsum("jrp,krj->kpj", factor, unit)',
        ("tests/test_coherence.py",),
    ),
    (
        "coherent transfer functions mixed by the coherence factor's transpose",
        "arecibo_casadi/spectral.py",
        'out = np.einsum("fypk,fpr->fyrk", H.reshape(n_f, n_y, n_p, 3), factor, optimize=True)',
        'out = np.einsum("fypk,frp->fyrk", H.reshape(n_f, n_y, n_p, 3), factor, optimize=True)',
        ("tests/test_coherence.py",),
    ),
]


def run_one(name: str, path: str, old: str, new: str, targets: tuple[str, ...] = tuple(TARGETS)) -> dict:
    with tempfile.TemporaryDirectory(prefix="arecibo-mutation-") as tmp:
        work = Path(tmp)
        for part in ("arecibo_casadi", "tests"):
            shutil.copytree(ROOT / part, work / part, ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy(ROOT / "pyproject.toml", work / "pyproject.toml")
        target = work / path
        text = target.read_text()
        if text.count(old) != 1:
            return {"mutation": name, "file": path, "caught": "not applied (the text is not in the file once)"}
        target.write_text(text.replace(old, new))
        # compiled kernels of mutated code go to the copy's own cache, not the user's
        env = dict(os.environ, PYTHONPATH=str(work), PYTHONDONTWRITEBYTECODE="1", ARECIBO_JIT_DIR=str(work / ".jit"))
        t0 = time.perf_counter()
        try:
            r = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow", *targets],
                cwd=work,
                env=env,
                capture_output=True,
                text=True,
                timeout=TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            # the targeted tests did not finish: a suite run on this code would fail (CI's time limit)
            return {
                "mutation": name,
                "file": path,
                "caught": f"the targeted tests did not finish in {TIMEOUT_S:g} s",
                "n_failed": 1,
                "seconds": time.perf_counter() - t0,
            }
        failed = sorted(set(re.findall(r"^FAILED (\S+?)(?: - |$)", r.stdout, flags=re.M)))
        return {
            "mutation": name,
            "file": path,
            "tests": "targeted" if tuple(targets) == tuple(TARGETS) else ", ".join(f"`{t}`" for t in targets),
            "caught": ", ".join(f"`{f}`" for f in failed) if failed else "NOT CAUGHT",
            "n_failed": len(failed),
            "seconds": time.perf_counter() - t0,
        }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    ap.add_argument("--only", metavar="PATTERN", help="rerun the mutations whose name matches (a regular expression)")
    args = ap.parse_args(argv)
    kept = _previous_rows(args.out / "mutations.md") if args.only else {}
    rows = []
    for m in MUTATIONS:
        if args.only and not re.search(args.only, m[0]) and m[0] in kept:
            rows.append(kept[m[0]])
            continue
        row = run_one(*m)
        row["run"] = time.strftime("%Y-%m-%d")
        print(f"{row['mutation']}: {row.get('n_failed', 0)} failing test(s)", flush=True)
        rows.append(row)
    lines = [
        "# Mutation check",
        "",
        "Generated by `python tests/mutations.py` (rows rerun alone by `--only` carry their own date). Each change is "
        "applied alone to a copy of the package and its tests run against it: the targeted tests "
        f"({', '.join(f'`{t}`' for t in TARGETS)}, without the `slow` ones), or those the mutation names. "
        "A mutation is caught when at least one test fails.",
        "",
        "| mutation | file | tests | caught by | run |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['mutation']} | `{r['file']}` | {r.get('tests', 'targeted')} | {r['caught']} | {r.get('run', '')} |"
        for r in rows
    ]
    missed = [r for r in rows if r["caught"].startswith("NOT") or r["caught"].startswith("not")]
    lines += ["", f"{len(rows) - len(missed)} of {len(rows)} mutations caught."]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mutations.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out / 'mutations.md'}")
    return 1 if missed else 0


def _previous_rows(path: Path) -> dict[str, dict]:
    """The rows of a report this script wrote (by mutation name), for ``--only``."""
    rows = {}
    if not path.exists():
        return rows
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0] not in ("mutation", "---"):
            rows[cells[0]] = {
                "mutation": cells[0],
                "file": cells[1].strip("`"),
                "tests": cells[2],
                "caught": cells[3],
                "run": cells[4],
            }
        elif len(cells) == 3 and cells[0] not in ("mutation", "---"):  # the report before per-mutation tests
            rows[cells[0]] = {"mutation": cells[0], "file": cells[1].strip("`"), "caught": cells[2], "run": ""}
    return rows


if __name__ == "__main__":
    sys.exit(main())
