"""Mutation check: apply, one at a time, changes that make the physics wrong, and see which tests catch each.

    python tests/mutations.py              # writes docs/mutations.md
    python tests/mutations.py --out DIR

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
        "top = jack + weight * length",
        "top = jack",
    ),
    (
        "locked tiedowns with half the weight term",
        "arecibo_casadi/model/assemble.py",
        "top = elastic + 0.5 * weight * length",
        "top = elastic + 0.25 * weight * length",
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
]


def run_one(name: str, path: str, old: str, new: str) -> dict:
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
                [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow", *TARGETS],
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
            "caught": ", ".join(f"`{f}`" for f in failed) if failed else "NOT CAUGHT",
            "n_failed": len(failed),
            "seconds": time.perf_counter() - t0,
        }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    rows = []
    for m in MUTATIONS:
        row = run_one(*m)
        print(f"{row['mutation']}: {row.get('n_failed', 0)} failing test(s)", flush=True)
        rows.append(row)
    lines = [
        "# Mutation check",
        "",
        "Generated by `python tests/mutations.py`. Each change is applied alone to a copy of the package and the "
        f"targeted tests ({', '.join(f'`{t}`' for t in TARGETS)}, without the `slow` ones) run against it. "
        "A mutation is caught when at least one test fails.",
        "",
        "| mutation | file | caught by |",
        "|---|---|---|",
    ]
    lines += [f"| {r['mutation']} | `{r['file']}` | {r['caught']} |" for r in rows]
    missed = [r for r in rows if r["caught"].startswith("NOT") or r["caught"].startswith("not")]
    lines += ["", f"{len(rows) - len(missed)} of {len(rows)} mutations caught."]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mutations.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out / 'mutations.md'}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
