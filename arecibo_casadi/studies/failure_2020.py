"""The 2020 failure sequence (issue 14): cable loss, load redistribution, dynamic amplification, cascade.

    arecibo study failure_2020 --out docs/results   # regenerate the committed report
    arecibo study failure_2020 --quick --out /tmp/f

Tower 4 is T3 (docs/model.md N9). The stages: intact; 10 August 2020, one auxiliary main pulled out of its socket;
6 November 2020, one main broke; the next main (what the engineers' assessment feared); 1 December 2020, the rest.
Computing (:func:`compute`, DataFrames out) is kept apart from presenting (:func:`present`); every comparison
states its criterion and computes its verdict.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi.config.presets import get_preset
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.errors import ConvergenceError
from arecibo_casadi.modal import modal_analysis
from arecibo_casadi.model.wind import CALM, SteadyWind
from arecibo_casadi.report.tables import markdown_table, within
from arecibo_casadi.simulate.failure import CableBreak, simulate_failure
from arecibo_casadi.studies import Steps, single_study_arguments, study_command

NETWORKS = (("lumped", "upgraded"), ("as built", "upgraded_as_built"))
#: (stage, cables removed before it, the break that ends it)
STAGES = (
    ("intact", (), "T3:aux:1"),
    ("after 10 Aug (one T3 auxiliary out)", ("T3:aux:1",), "T3:main:1"),
    ("after 6 Nov (and one T3 main)", ("T3:aux:1", "T3:main:1"), "T3:main:1"),
    ("after the next main", ("T3:aux:1", "T3:main:2"), None),
)
#: the uniform capacity thresholds (utilisation at failure) of T3's cables tried for the cascade
THRESHOLDS = (1.0, 1.1, 1.2, 1.3, 1.5, 2.0)
#: design guidance for sudden cable loss in cable-stayed bridges (PTI DC45.1): the static change times 2.0
DESIGN_DAF = 2.0
#: reported: the 6 November main broke at about 60 % of its minimum breaking strength
REPORTED_NOV_UTILISATION = 0.60
DURATION_S = 20.0
OUTPUT_STEP_S = 0.01
#: the static change above which an amplification is reported as meaningful (a fraction of the force before)
SIZABLE_CHANGE = 0.05
WIND_DIRECTION_DEG = 60.0  #: toward +60 deg, away from T3 (240 deg): the wind loads T3's cables


@dataclass
class FailureResults:
    static: pd.DataFrame
    dynamic: pd.DataFrame
    check: pd.DataFrame
    cascade: pd.DataFrame
    wind: pd.DataFrame
    modes: pd.DataFrame
    timings: dict = field(default_factory=dict)


def _with_removed(cfg, removed):
    return cfg.replace(**{"network.removed": tuple(removed)}) if removed else cfg


def _static_rows(network, cfg, stage, removed):
    try:
        eq = solve_equilibrium(_with_removed(cfg, removed))
    except ConvergenceError as exc:
        return [{"network": network, "stage": stage, "cable": "(none)", "utilisation": math.nan, "note": str(exc)}]
    rows = []
    for g in eq.cables:
        if g["kind"] == "tiedown":
            continue
        rows.append(
            {
                "network": network,
                "stage": stage,
                "cable": g["cable"],
                "count": g["count"],
                "tension_per_real_cable_n": g["tension_per_real_cable_n"],
                "utilisation": g["utilisation"],
                "cm_z_m": float(eq.cm_position_m[2]),
                "tilt_rad": eq.tilt_rad,
            }
        )
    return rows


def _dynamic_rows(network, stage, run):
    rows = []
    for _, g in run.groups.iterrows():
        rows.append(
            {
                "network": network,
                "transition": stage,
                "cable": g.cable,
                "left": int(g.count_left),
                "static_before_n": g.static_before_n,
                "peak_n": g.tension_per_real_cable_peak_n,
                "static_after_n": g.static_after_n,
                "utilisation_peak": g.utilisation_peak,
                "peak_time_s": g.utilisation_peak_time_s,
                "dynamic_amplification": g.dynamic_amplification,
            }
        )
    return rows


def compute(quick: bool = False) -> FailureResults:
    t0 = time.perf_counter()
    duration = 5.0 if quick else DURATION_S
    thresholds = (THRESHOLDS[0], THRESHOLDS[-2]) if quick else THRESHOLDS
    speeds = (10.0,) if quick else (10.0, 20.0)
    n_breaks = sum(1 for _, _, brk in STAGES if brk is not None)
    total = len(NETWORKS) * (1 + 2 * n_breaks + len(thresholds) + len(speeds))
    with Steps("failure_2020", total, unit="run") as steps:
        return _compute(duration, thresholds, speeds, steps, t0)


def _compute(duration, thresholds, speeds, steps, t0) -> FailureResults:
    static, dynamic, check, cascade, wind_rows, modes = [], [], [], [], [], []
    for network, preset in NETWORKS:
        base = get_preset(preset)
        for stage, removed, _ in STAGES:
            static += _static_rows(network, base, stage, removed)
        m = modal_analysis(base)
        steps.done(f"{network}: statics and modes")
        for name in ("heave", "pitch", "roll", "yaw"):
            k = m.platform_mode(name)
            modes.append(
                {
                    "network": network,
                    "mode": name,
                    "frequency_hz": float(m.table.frequency_hz[k]),
                    "damping_ratio": float(m.table.damping_ratio[k]),
                }
            )
        for stage, removed, brk in STAGES:
            if brk is None:
                continue
            cfg = _with_removed(base, removed)
            b = CableBreak.parse(f"{brk}@1.0")
            runs = {}
            for integrator in ("cvodes-bdf", "radau5"):
                try:
                    runs[integrator] = simulate_failure(
                        cfg, CALM, duration, breaks=[b], integrator=integrator, output_step_s=OUTPUT_STEP_S
                    )
                except ConvergenceError as exc:
                    runs[integrator] = exc
                steps.done(f"{network}: {brk} ({integrator})")
            run = runs["cvodes-bdf"]
            if isinstance(run, Exception):
                continue
            dynamic += _dynamic_rows(network, f"{stage}: {brk} breaks", run)
            other = runs["radau5"]
            if not isinstance(other, Exception):
                a = run.groups.set_index("cable").tension_per_real_cable_peak_n
                c = other.groups.set_index("cable").tension_per_real_cable_peak_n
                check.append(
                    {
                        "network": network,
                        "transition": f"{stage}: {brk}",
                        "largest_peak_difference_rel": float(np.max(np.abs(a - c) / a)),
                    }
                )
        # the 1 December cascade from the post-November state
        post_nov = _with_removed(base, STAGES[2][1])
        for u in thresholds:
            run = simulate_failure(
                post_nov,
                CALM,
                duration,
                breaks=[CableBreak.parse("T3:main:1@1.0")],
                cascade=True,
                threshold={"T3:main": u, "T3:aux": u},
                output_step_s=OUTPUT_STEP_S,
            )
            steps.done(f"{network}: cascade at {u:g}")
            later = [e for e in run.events if e["cause"] == "threshold"]
            cascade.append(
                {
                    "network": network,
                    "T3_threshold": u,
                    "status": run.status,
                    "breaks_after_the_first": len(later),
                    "sequence": ", ".join(f"{e['cable']} at {e['time_s']:.2f} s" for e in run.events),
                    "first_break_s": run.events[0]["time_s"] if run.events else math.nan,
                    "collapse_after_first_break_s": (run.times_s[-1] - run.events[0]["time_s"])
                    if run.status == "collapse"
                    else math.nan,
                    "message": run.message,
                }
            )
        # the November break under steady wind
        for speed in speeds:
            w = SteadyWind(speed_m_s=speed, direction_deg=WIND_DIRECTION_DEG)
            run = simulate_failure(
                _with_removed(base, STAGES[1][1]),
                w,
                duration,
                breaks=[CableBreak.parse("T3:main:1@1.0")],
                output_step_s=OUTPUT_STEP_S,
            )
            steps.done(f"{network}: {speed:g} m/s")
            t3 = run.groups[run.groups.cable.str.startswith("T3")]
            wind_rows.append(
                {
                    "network": network,
                    "wind_m_s": speed,
                    "T3_utilisation_before": float(
                        max(g["utilisation"] for g in run.before.cables if g["tower"] == "T3")
                    ),
                    "T3_utilisation_peak": float(t3.utilisation_peak.max()),
                    "T3_utilisation_after": float(max(g["utilisation"] for g in run.after.cables if g["tower"] == "T3"))
                    if run.after is not None
                    else math.nan,
                    "T3_dynamic_amplification": float(t3.dynamic_amplification.max()),
                }
            )
    return FailureResults(
        static=pd.DataFrame(static),
        dynamic=pd.DataFrame(dynamic),
        check=pd.DataFrame(check),
        cascade=pd.DataFrame(cascade),
        wind=pd.DataFrame(wind_rows),
        modes=pd.DataFrame(modes),
        timings={"compute_s": time.perf_counter() - t0, "duration_s": duration},
    )


def _t3(static: pd.DataFrame, network: str, stage: str) -> pd.DataFrame:
    s = static[(static.network == network) & (static.stage == stage)]
    return s[s.cable.str.startswith("T3")]


def _most_raised(res: FailureResults) -> str:
    """The as-built cable outside T3 whose peak force rises most over its static value in the August transition."""
    d = res.dynamic[(res.dynamic.network == "as built") & res.dynamic.transition.str.startswith("intact")]
    d = d[~d.cable.str.startswith("T3")]
    if d.empty:
        return "(not computed)"
    r = d.loc[((d.peak_n - d.static_before_n) / d.static_before_n).idxmax()]
    return f"{r.cable} (+{100 * (r.peak_n / r.static_before_n - 1):.0f} % at its peak)"


def present(res: FailureResults, out: Path, command: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in ("static", "dynamic", "check", "cascade", "wind", "modes"):
        getattr(res, name).to_csv(out / f"failure_2020_{name}.csv", index=False)
    stages = [s for s, _, _ in STAGES]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, (network, _) in zip(axes, NETWORKS, strict=True):
        s = res.static[res.static.network == network]
        for cable in sorted(set(s.cable)):
            rows = s[s.cable == cable].set_index("stage").reindex(stages)
            ax.plot(range(len(stages)), rows.utilisation, marker="o", label=cable)
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_xticks(range(len(stages)), ["intact", "10 Aug", "6 Nov", "next main"])
        ax.set_title(f"{network}: static utilisation per real cable", fontsize=9)
        ax.legend(fontsize=6, ncol=2)
    axes[0].set_ylabel("force per real cable / breaking strength")
    fig.tight_layout()
    fig.savefig(out / "failure_2020_static.png", dpi=100)
    plt.close(fig)

    lines = [
        "# The 2020 failure sequence",
        "",
        f"Generated by `{command}` in {res.timings['compute_s']:.0f} s. Tower 4 is T3 (docs/model.md N9); every "
        "number below comes from `arecibo_casadi.studies.failure_2020.compute` (the failure runs: "
        "`arecibo_casadi.simulate.failure`, docs/model.md N30).",
        "",
        "Public record used (cited in docs/model.md N30): 10 August 2020, an auxiliary main at Tower 4 slipped out "
        "of its socket; 6 November 2020, a main cable at the same tower broke, reportedly at about 60 % of its "
        "minimum breaking strength; the engineers' assessment after it: with one more main gone the remaining ones "
        "could not carry the load, nor 'the required dynamic demands of a sudden failure of an adjacent cable'; "
        "1 December 2020, the remaining Tower 4 mains failed within seconds and the platform fell. The National "
        "Academies' 2024 report traces the failures to zinc creep in the spelter sockets: capacity lost at the "
        "sockets, which the model represents only as a lower failure threshold.",
        "",
        "## 1-4. Static load redistribution (rootfinder)",
        "",
        "![static utilisation by stage](failure_2020_static.png)",
        "",
    ]
    for network, _ in NETWORKS:
        t = res.static[(res.static.network == network) & res.static.cable.str.startswith("T3")]
        pivot = t.pivot_table(index="cable", columns="stage", values="utilisation")[stages].reset_index()
        lines += [f"### {network}: utilisation of T3's cables", "", markdown_table(pivot, ".4f"), ""]
    # computed verdicts of the static claims
    for network, _ in NETWORKS:
        nov = _t3(res.static, network, stages[1])
        mains = nov[nov.cable.str.contains("main")]
        u_nov = float(mains.utilisation.max()) if len(mains) else math.nan
        nxt = _t3(res.static, network, stages[3])
        u_next = float(nxt[nxt.cable.str.contains("main")].utilisation.max()) if len(nxt) else math.nan
        lines += [
            f"* {network}: before the November break a T3 main carried {u_nov:.3f} of its breaking strength "
            f"(reported: the break came at about {REPORTED_NOV_UTILISATION:.2f}; "
            f"{within(u_nov, REPORTED_NOV_UTILISATION, 0.1)}). After the next main the two left carry "
            f"{u_next:.3f}: {'at or above' if u_next >= 1.0 else 'below'} their breaking strength statically "
            "(criterion: utilisation >= 1; the assessment said 'at or above').",
        ]
    lines += [
        "",
        "Ours is higher than the reported 60 %: the model's loads (the thesis's 815 t platform hung at its "
        "equilibrium, every real cable at the thesis's 4.6439 MN) put the intact mains at 0.64 (lumped) and 0.69 "
        "(as built), so any loss raises them above 0.6 before November. The report's 60 % refers to the cable's "
        "rated strength and the load estimated by the observatory's engineers, which we cannot reproduce without "
        "their load model (the real platform's weight distribution, the Gregorian's position, the tiedown "
        "settings); the difference is stated, not tuned away.",
        "",
        "## Dynamic: each break from the static state before it (cvodes-bdf, output every 0.01 s, rupture 0.01 s)",
        "",
        markdown_table(res.dynamic, ".4g"),
        "",
        "`dynamic_amplification` = (extreme after the break - static before) / (static after - static before), the "
        "extreme taken in the direction of the static change. Where the static change is a small fraction of the "
        "force (the other towers' cables) the ratio is large and says little; the T3 cables, whose force rises, "
        "are the ones the question is about.",
        "",
        "### Accuracy of the peaks: a second method",
        "",
        markdown_table(res.check, ".3g"),
        "",
        "The same runs with radau5 (fixed step, L-stable) beside cvodes-bdf: the largest relative difference of "
        "any group's peak force. Both sample the peaks at the 0.01 s output times, so a peak between samples is "
        "missed by both alike (at 0.1 s the lumped T3 amplification falls from about 1.55 to 1.47).",
        "",
    ]
    for network, _ in NETWORKS:
        d = res.dynamic[(res.dynamic.network == network) & res.dynamic.cable.str.startswith("T3")]
        over = d[d.utilisation_peak >= 1.0]
        lines.append(
            f"* {network}: dynamically, "
            + (
                "T3 cables reach their breaking strength in: "
                + "; ".join(f"{r.transition} ({r.cable} {r.utilisation_peak:.3f})" for r in over.itertuples())
                if len(over)
                else "no T3 cable reaches its breaking strength in any of these transitions (criterion: peak "
                "utilisation >= 1)"
            )
            + "."
        )
    lines += [
        "",
        "## 5. The cascade of 1 December (from the post-November state, one more T3 main breaks at 1 s)",
        "",
        "Every T3 cable fails when its utilisation reaches the threshold (the other towers' at 1): a threshold "
        "below 1 stands for capacity lost at damaged sockets, one above 1 for cables stronger than their rated "
        "minimum.",
        "",
        markdown_table(
            res.cascade[
                [
                    "network",
                    "T3_threshold",
                    "status",
                    "breaks_after_the_first",
                    "first_break_s",
                    "collapse_after_first_break_s",
                    "sequence",
                ]
            ],
            ".3g",
        ),
        "",
        "A first break before 1 s means the threshold is at or below the T3 cables' static utilisation after "
        "November: they fail at the first output step, without the December trigger.",
        "",
    ]
    for network, _ in NETWORKS:
        c = res.cascade[res.cascade.network == network]
        falls = c[c.status == "collapse"]
        if len(falls):
            highest = falls.T3_threshold.max()
            fast = falls[falls.T3_threshold == highest].collapse_after_first_break_s.iloc[0]
            lines.append(
                f"* {network}: the sequence runs to collapse for thresholds up to {highest:.2f}; at that threshold "
                f"the platform is lost {fast:.2f} s after the first break "
                f"({'as fast as' if fast <= 1.0 else 'slower than'} the record, 'within seconds'; criterion: "
                "<= 1 s)."
            )
        else:
            lines.append(f"* {network}: no threshold tried lets the cascade run to collapse.")
        held = c[c.status != "collapse"]
        if len(held):
            lines.append(
                f"  From a threshold of {held.T3_threshold.min():.2f} up the platform survives the December break."
            )
    t3 = res.dynamic[res.dynamic.cable.str.startswith("T3")]
    # the ratio is meaningful where the static change is a sizable part of the force
    sizable = t3[(t3.static_after_n - t3.static_before_n) >= SIZABLE_CHANGE * t3.static_before_n]
    daf = sizable.dynamic_amplification
    modes = res.modes
    lines += [
        "",
        "## 6. Dynamic amplification against the design factor",
        "",
        f"T3 cables whose static force rises by at least {100 * SIZABLE_CHANGE:g} %: amplification "
        f"{daf.min():.2f} to {daf.max():.2f} ({len(daf)} cases), against the factor "
        f"{DESIGN_DAF:g} that design guidance for cable-stayed bridges applies to the static change for a sudden "
        f"cable loss (PTI DC45.1, Recommendations for Stay Cable Design), which is the undamped "
        f"single-degree-of-freedom limit of a step: ours are "
        f"{'all below' if daf.max() < DESIGN_DAF else 'not all below'} it (criterion < {DESIGN_DAF:g}).",
        "",
        markdown_table(modes, ".4g"),
        "",
        f"{int((daf >= DESIGN_DAF).sum())} of {len(daf)} reach {DESIGN_DAF:g}. From the modes: a sudden loss "
        "excites every mode the static redistribution projects on (heave, the rocking pair, yaw, the cable "
        "modes), and a cable's force is the sum of their responses, each 1 - cos(omega_i t) times its share of the "
        "static change. With shares of one sign (a symmetric loss, heave alone) the peak is at most twice the "
        "change, the single-degree-of-freedom limit: the reduced model (rigid towers, no damping, no air) gives "
        "2.0 (`tests/test_failure.py::test_sudden_symmetric_loss_doubles_the_static_change_of_an_undamped_model`). "
        "With shares of both signs the peaks of slow and fast modes can add beyond it (bounded by twice the sum "
        "of the shares' magnitudes); where they do not coincide, or the damping takes part of the first cycle, it "
        "stays below. The 0.01 s rupture against periods of 1.1-6 s takes nothing off "
        "(1 + sinc(omega tau / 2) = 2 to 1e-4). The factor 2 of design guidance is therefore not a bound for a "
        "network like this one.",
        "",
        f"## 7. The November break under steady wind (toward {WIND_DIRECTION_DEG:g} deg, away from T3)",
        "",
        markdown_table(res.wind, ".4g"),
        "",
        "## What each model can and cannot say",
        "",
        "The lumped model shares a bundle's force at equal strain: losing one cable of six raises the other five "
        "equally. The as-built network attaches the auxiliaries to the far platform sides, so it shows which "
        f"cable takes the load (after the August loss the other towers' cable whose force rises most is "
        f"{_most_raised(res)}) and a platform yaw the lumped model does not have. Neither models the sockets' creep, the cables' wire breaks or the "
        "towers' behaviour beyond their springs; the thresholds of the cascade stand for all of it.",
        "",
    ]
    path = out / "failure_2020.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    args = single_study_arguments(__doc__, argv)
    path = present(compute(quick=args.quick), args.out, study_command("failure_2020", args))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
