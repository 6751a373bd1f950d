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

NETWORKS = (("lumped", "upgraded"), ("as built", "upgraded_as_built"), ("as observed", "as_observed_2020"))
#: (stage, cables removed before it, the break that ends it), by the record's names (docs/model.md N35): 10 Aug
#: the north auxiliary M4N out of its socket, 6 Nov the main M4-4, 1 Dec M4-2 and then the rest of Tower 4's
STAGES = (
    ("intact", (), "M4N"),
    ("after 10 Aug (M4N out)", ("M4N",), "M4-4"),
    ("after 6 Nov (and M4-4)", ("M4N", "M4-4"), "M4-2"),
    ("after the next main (and M4-2)", ("M4N", "M4-4", "M4-2"), None),
)
#: the uniform capacity thresholds (utilisation at failure) of T3's cables tried for the cascade: below 1 a
#: socket's lost capacity (the November main is reported to have failed near 60 %), above 1 stronger cables
THRESHOLDS = (0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5, 2.0)
#: design guidance for sudden cable loss in cable-stayed bridges (PTI DC45.1): the static change times 2.0
DESIGN_DAF = 2.0
#: reported: the 6 November main broke at about 60 % of its minimum breaking strength (press accounts quoted in
#: docs/model.md N30; one gives 624,000 lb against a rated 1.2 million lb, 52 %)
REPORTED_NOV_UTILISATION = 0.60
REPORTED_NOV_FORCE_LB, REPORTED_NOV_RATED_LB = 624_000.0, 1_200_000.0
DURATION_S = 20.0
OUTPUT_STEP_S = 0.01
#: the static change above which an amplification is reported (a fraction of the force before)
SIZABLE_CHANGE = 0.05
WIND_DIRECTION_DEG = 60.0  #: toward +60 deg, away from T3 (240 deg): the wind loads T3's cables
#: the jack modes of the static stages: failure runs lock the jacks (docs/model.md N36), constant shown beside
JACKS = ("locked", "constant")


@dataclass
class FailureResults:
    static: pd.DataFrame
    dynamic: pd.DataFrame
    check: pd.DataFrame
    cascade: pd.DataFrame
    wind: pd.DataFrame
    modes: pd.DataFrame
    histories: pd.DataFrame  #: T3's forces per real cable through each break (network, transition, time, cable)
    verdicts: pd.DataFrame  #: per network: the record's sequence at each threshold
    timings: dict = field(default_factory=dict)


def _with_removed(cfg, removed):
    return cfg.replace(**{"network.removed": tuple(removed)}) if removed else cfg


def _static_rows(network, cfg, stage, removed, jacks):
    if cfg.network.tiedowns != "none":
        cfg = cfg.replace(**{"network.tiedowns": jacks})
    elif jacks != JACKS[0]:
        return []
    jack_mode = jacks if cfg.network.tiedowns != "none" else "(no tiedowns)"
    try:
        eq = solve_equilibrium(_with_removed(cfg, removed))
    except ConvergenceError as exc:
        return [
            {
                "network": network,
                "jacks": jack_mode,
                "stage": stage,
                "cable": "(none)",
                "utilisation": math.nan,
                "note": str(exc),
            }
        ]
    rows = []
    for g in eq.cables:
        if g["kind"] == "tiedown":
            continue
        rows.append(
            {
                "network": network,
                "jacks": jack_mode,
                "stage": stage,
                "cable": g["cable"],
                "record": g["record_name"],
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
                # a ratio to the static change says something only where that change is sizable
                "dynamic_amplification": g.dynamic_amplification
                if abs(g.static_after_n - g.static_before_n) >= SIZABLE_CHANGE * abs(g.static_before_n)
                else math.nan,
            }
        )
    return rows


def compute(quick: bool = False) -> FailureResults:
    t0 = time.perf_counter()
    duration = 5.0 if quick else DURATION_S
    thresholds = (0.6, 1.0, 1.5) if quick else THRESHOLDS
    speeds = (10.0,) if quick else (10.0, 20.0)
    n_breaks = sum(1 for _, _, brk in STAGES if brk is not None)
    total = len(NETWORKS) * (1 + 2 * n_breaks + len(thresholds) + len(speeds))
    with Steps("failure_2020", total, unit="run") as steps:
        return _compute(duration, thresholds, speeds, steps, t0)


def _history_rows(network, transition, run) -> list[dict]:
    """T3's force per real cable through a break, with the static states before and after."""
    rows = []
    for g in run.groups.itertuples():
        if not g.cable.startswith("T3"):
            continue
        col = "tension_per_real_cable_" + g.cable.lower().replace(":", "_") + "_n"
        for t, f in zip(run.frame.time_s, run.frame[col], strict=True):
            rows.append(
                {
                    "network": network,
                    "transition": transition,
                    "cable": g.cable,
                    "time_s": float(t),
                    "force_n": float(f),
                    "static_before_n": g.static_before_n,
                    "static_after_n": g.static_after_n,
                }
            )
    return rows


def _modes_rows(network, base) -> list[dict]:
    m = modal_analysis(base)
    rows = []
    for name in ("heave", "pitch", "roll", "yaw"):
        k = m.platform_mode(name)
        rows.append(
            {
                "network": network,
                "mode": name,
                "frequency_hz": float(m.table.frequency_hz[k]),
                "damping_ratio": float(m.table.damping_ratio[k]),
            }
        )
    return rows


def _break_runs(network, base, duration, steps):
    """Each break of the record from the static state before it, by two integrators: dynamic rows, the check of
    the second method, T3's histories, and the largest peak utilisation per transition (T3's, the others')."""
    dynamic, check, histories, peaks = [], [], [], {}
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
        transition = f"{stage}: {brk} breaks"
        dynamic += _dynamic_rows(network, transition, run)
        histories += _history_rows(network, transition, run)
        t3 = run.groups.cable.str.startswith("T3")
        peaks[brk] = (float(run.groups[t3].utilisation_peak.max()), float(run.groups[~t3].utilisation_peak.max()))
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
    return dynamic, check, histories, peaks


def _cascade_rows(network, base, duration, thresholds, steps):
    """The 1 December cascade from the post-November state: the next main breaks at 1 s, every T3 cable fails at
    the threshold."""
    rows = []
    post_nov = _with_removed(base, STAGES[2][1])
    for u in thresholds:
        run = simulate_failure(
            post_nov,
            CALM,
            duration,
            breaks=[CableBreak.parse(f"{STAGES[2][2]}@1.0")],
            cascade=True,
            threshold={"T3:main": u, "T3:aux": u},
            output_step_s=OUTPUT_STEP_S,
        )
        steps.done(f"{network}: cascade at {u:g}")
        later = [e for e in run.events if e["cause"] == "threshold"]
        rows.append(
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
    return rows


def _verdict_rows(network, peaks, cascade_rows) -> list[dict]:
    """At each threshold u (T3's cables fail at u, the others at 1): does the network stand through August and
    November (every peak of those transitions below its threshold) and fall at the next main (the cascade)?"""
    aug, nov = STAGES[0][2], STAGES[1][2]
    rows = []
    for c in cascade_rows:
        u = c["T3_threshold"]
        stands = {k: k in peaks and peaks[k][0] < u and peaks[k][1] < 1.0 for k in (aug, nov)}
        falls = c["status"] == "collapse" and c["first_break_s"] >= 1.0
        rows.append(
            {
                "network": network,
                "T3_threshold": u,
                "stands_10_aug": stands[aug],
                "stands_6_nov": stands[nov],
                "falls_at_the_next_main": falls,
                "the_records_sequence": stands[aug] and stands[nov] and falls,
                "T3_peak_10_aug": peaks.get(aug, (math.nan,))[0],
                "T3_peak_6_nov": peaks.get(nov, (math.nan,))[0],
            }
        )
    return rows


def record_sequence(base, threshold: float = 1.0, duration: float = DURATION_S, steps=None) -> dict:
    """The record's sequence for one network ``base`` at one threshold (T3's cables fail at ``threshold``, the
    others' at 1): the verdict row of :func:`_verdict_rows` (stands through 10 August and 6 November, falls at the
    next main). The record study asks it of the preset as it is (issue 35 item 3)."""
    steps = steps if steps is not None else Steps("the 2020 sequence", None)
    *_, peaks = _break_runs("record", base, duration, steps)
    return _verdict_rows("record", peaks, _cascade_rows("record", base, duration, (threshold,), steps))[0]


def _wind_rows(network, base, duration, speeds, steps) -> list[dict]:
    """The November break under steady wind."""
    rows = []
    for speed in speeds:
        w = SteadyWind(speed_m_s=speed, direction_deg=WIND_DIRECTION_DEG)
        run = simulate_failure(
            _with_removed(base, STAGES[1][1]),
            w,
            duration,
            breaks=[CableBreak.parse(f"{STAGES[1][2]}@1.0")],
            output_step_s=OUTPUT_STEP_S,
        )
        steps.done(f"{network}: {speed:g} m/s")
        t3 = run.groups[run.groups.cable.str.startswith("T3")]
        rows.append(
            {
                "network": network,
                "wind_m_s": speed,
                "T3_utilisation_before": float(max(g["utilisation"] for g in run.before.cables if g["tower"] == "T3")),
                "T3_utilisation_peak": float(t3.utilisation_peak.max()),
                "T3_utilisation_after": float(max(g["utilisation"] for g in run.after.cables if g["tower"] == "T3"))
                if run.after is not None
                else math.nan,
                "T3_dynamic_amplification": float(t3.dynamic_amplification.max()),
            }
        )
    return rows


def _compute(duration, thresholds, speeds, steps, t0) -> FailureResults:
    static, dynamic, check, cascade, wind_rows, modes, histories, verdicts = [], [], [], [], [], [], [], []
    for network, preset in NETWORKS:
        base = get_preset(preset)
        for jacks in JACKS:
            for stage, removed, _ in STAGES:
                static += _static_rows(network, base, stage, removed, jacks)
        modes += _modes_rows(network, base)
        steps.done(f"{network}: statics and modes")
        d, c, h, peaks = _break_runs(network, base, duration, steps)
        dynamic, check, histories = dynamic + d, check + c, histories + h
        rows = _cascade_rows(network, base, duration, thresholds, steps)
        cascade += rows
        verdicts += _verdict_rows(network, peaks, rows)
        wind_rows += _wind_rows(network, base, duration, speeds, steps)
    return FailureResults(
        static=pd.DataFrame(static),
        dynamic=pd.DataFrame(dynamic),
        check=pd.DataFrame(check),
        cascade=pd.DataFrame(cascade),
        wind=pd.DataFrame(wind_rows),
        modes=pd.DataFrame(modes),
        histories=pd.DataFrame(histories),
        verdicts=pd.DataFrame(verdicts),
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


def _static_figure(res: FailureResults, out: Path, plt) -> None:
    stages = [st for st, _, _ in STAGES]
    fig, axes = plt.subplots(1, len(NETWORKS), figsize=(5 * len(NETWORKS), 4), sharey=True)
    for ax, (network, _) in zip(axes, NETWORKS, strict=True):
        s = res.static[res.static.network == network]
        for jacks, style in zip(sorted(set(s.jacks)), ("-", "--"), strict=False):
            sj = s[s.jacks == jacks]
            for cable in sorted(set(sj.cable)):
                rows = sj[sj.cable == cable].set_index("stage").reindex(stages)
                ax.plot(range(len(stages)), rows.utilisation, style, marker="o", ms=3, label=f"{cable} ({jacks})")
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.set_xticks(range(len(stages)), ["intact", "10 Aug", "6 Nov", "next main"])
        ax.set_title(f"{network}: static utilisation per real cable", fontsize=9)
        ax.legend(fontsize=5, ncol=2)
    axes[0].set_ylabel("force per real cable / breaking strength")
    fig.tight_layout()
    fig.savefig(out / "failure_2020_static.png", dpi=100)
    plt.close(fig)


def _history_figure(res: FailureResults, out: Path, plt) -> None:
    """T3's force per real cable through each break, with the static states before (dotted) and after (dashed)."""
    h = res.histories
    transitions = list(dict.fromkeys(h.transition))
    fig, axes = plt.subplots(
        len(NETWORKS), len(transitions), figsize=(4.2 * len(transitions), 2.8 * len(NETWORKS)), squeeze=False
    )
    for i, (network, _) in enumerate(NETWORKS):
        for j, tr in enumerate(transitions):
            ax = axes[i][j]
            sub = h[(h.network == network) & (h.transition == tr)]
            for k, cable in enumerate(sorted(set(sub.cable))):
                c = sub[sub.cable == cable]
                colour = f"C{k}"
                ax.plot(c.time_s, c.force_n / 1e6, color=colour, lw=1, label=cable)
                ax.axhline(c.static_before_n.iloc[0] / 1e6, color=colour, lw=0.6, ls=":")
                ax.axhline(c.static_after_n.iloc[0] / 1e6, color=colour, lw=0.6, ls="--")
            ax.set_title(f"{network}: {tr.split(': ')[-1]}", fontsize=8)
            ax.tick_params(labelsize=7)
            if j == 0:
                ax.set_ylabel("force per real cable [MN]", fontsize=7)
            if i == len(NETWORKS) - 1:
                ax.set_xlabel("time [s] (break at 1 s)", fontsize=7)
            ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "failure_2020_histories.png", dpi=100)
    plt.close(fig)


def _record_lines(res: FailureResults) -> list[str]:
    """The plain answer the record asks for, per network, from the verdict table."""
    lines = [
        "## The record's sequence at the rated strength",
        "",
        "Criterion per threshold u (T3's cables fail at a utilisation of u, the other towers' at 1): the network "
        "stands through 10 August and 6 November if every peak of those breaks stays below its threshold, and "
        "falls at the next main if the cascade from the post-November state runs to collapse, its first break "
        "the scheduled one at 1 s.",
        "",
        markdown_table(res.verdicts, ".3f"),
        "",
    ]
    for network, _ in NETWORKS:
        v = res.verdicts[res.verdicts.network == network]
        if v.empty:
            continue
        rated = v[np.isclose(v.T3_threshold, 1.0)]
        ok = v[v.the_records_sequence]
        if len(rated):
            r = rated.iloc[0]
            answer = (
                "yes: it stands through August and November and falls at the next main"
                if r.the_records_sequence
                else "no: "
                + ", ".join(
                    what
                    for what, bad in (
                        ("it does not stand through 10 August", not r.stands_10_aug),
                        ("it does not stand through 6 November", not r.stands_6_nov),
                        ("it does not fall at the next main", not r.falls_at_the_next_main),
                    )
                    if bad
                )
            )
            lines.append(f"* {network}, at the rated strength (threshold 1.0): {answer}.")
        if len(ok):
            lines.append(
                f"  The record's sequence appears for thresholds {', '.join(f'{u:g}' for u in ok.T3_threshold)}; "
                f"August needs a threshold above {v.T3_peak_10_aug.iloc[0]:.3f}, November above "
                f"{v.T3_peak_6_nov.iloc[0]:.3f} (the peaks of T3's cables)."
            )
        else:
            lines.append("  No threshold tried gives the record's sequence.")
    return lines + [""]


def _static_lines(res: FailureResults) -> list[str]:
    stages = [st for st, _, _ in STAGES]
    lines = []
    for network, _ in NETWORKS:
        for jacks in sorted(set(res.static[res.static.network == network].jacks)):
            t = res.static[
                (res.static.network == network) & (res.static.jacks == jacks) & res.static.cable.str.startswith("T3")
            ]
            pivot = t.pivot_table(index="cable", columns="stage", values="utilisation")[stages].reset_index()
            tilt = t.groupby("stage").tilt_rad.first().reindex(stages)
            lines += [
                f"### {network}, jacks {jacks}: utilisation of T3's cables",
                "",
                markdown_table(pivot, ".4f"),
                "",
                "Tilt [rad] by stage: " + ", ".join(f"{st.split(' (')[0]} {v:.4g}" for st, v in tilt.items()),
                "",
            ]
    locked = res.static[res.static.jacks != "constant"]
    for network, _ in NETWORKS:
        intact = _t3(locked, network, stages[0])
        mains_intact = intact[intact.cable.str.contains("main")].utilisation.max()
        nov = _t3(locked, network, stages[1])
        mains = nov[nov.cable.str.contains("main")]
        u_nov = float(mains.utilisation.max()) if len(mains) else math.nan
        nxt = _t3(locked, network, stages[3])
        u_next = float(nxt[nxt.cable.str.contains("main")].utilisation.max()) if len(nxt) else math.nan
        lines += [
            f"* {network}: the intact T3 mains carry {mains_intact:.3f} of their breaking strength; before the "
            f"November break {u_nov:.3f} (the record: about {REPORTED_NOV_UTILISATION:.2f}; "
            f"{within(u_nov, REPORTED_NOV_UTILISATION, 0.1, 'record')}). After the next main the two left carry "
            f"{u_next:.3f}: {'at or above' if u_next >= 1.0 else 'below'} their breaking strength statically "
            "(criterion: utilisation >= 1; the engineers' assessment said 'at or above').",
        ]
    lines += [
        "",
        f"The record's 60 %: press accounts of the engineers' assessment (docs/model.md N30) say the November main "
        f"failed at about 60 % of its minimum breaking strength; one gives {REPORTED_NOV_FORCE_LB:,.0f} lb against "
        f"a rated {REPORTED_NOV_RATED_LB:,.0f} lb, which is {REPORTED_NOV_FORCE_LB / REPORTED_NOV_RATED_LB:.0%}. "
        "Neither says how the load was estimated; the comparison above states the difference and does not explain "
        "it further.",
        "",
    ]
    return lines


def _introduction_lines(res: FailureResults, command: str) -> list[str]:
    """The report's head: what ran, the public record, the record set beside the model, the static stages."""
    return [
        "# The 2020 failure sequence",
        "",
        f"Generated by `{command}` in {res.timings['compute_s']:.0f} s. Tower 4 is T3 (docs/model.md N9); every "
        "number below comes from `arecibo_casadi.studies.failure_2020.compute` (the failure runs: "
        "`arecibo_casadi.simulate.failure`, docs/model.md N30). The networks: the thesis's lumped cables "
        "(`upgraded`), every real cable (`upgraded_as_built`), and the telescope as the record describes it "
        "(`as_observed_2020`: tower tops 185 m above the dish, the strand's modulus, the mains lengthened to hang "
        "the platform 35 m below the tower tops; docs/model.md N34). Cables by the record's names (N35). Failure "
        "runs lock the jacks at their reference lengths (N36); the static stages are shown with locked and with "
        "constant-tension jacks.",
        "",
        "Public record used (cited in docs/model.md N30): 10 August 2020, the auxiliary M4N at Tower 4 slipped out "
        "of its socket; 6 November 2020, the main M4-4 at the same tower broke, reportedly at about 60 % of its "
        "minimum breaking strength; the engineers' assessment after it: with one more main gone the remaining ones "
        "could not carry the load, nor 'the required dynamic demands of a sudden failure of an adjacent cable'; "
        "1 December 2020, M4-2 failed, then M4-1, M4-3 and M4S within seconds, and the platform fell. The "
        "National Academies' 2024 report traces the failures to zinc creep in the spelter sockets: capacity lost "
        "at the sockets, which the model represents only as a lower failure threshold.",
        "",
        *_record_lines(res),
        "## 1-4. Static load redistribution (rootfinder)",
        "",
        "![static utilisation by stage](failure_2020_static.png)",
        "",
        *_static_lines(res),
    ]


def _dynamic_lines(res: FailureResults) -> list[str]:
    """Each break's dynamics, the second method's check, and which T3 cables reach their strength."""
    lines = [
        "## Dynamic: each break from the static state before it (cvodes-bdf, output every 0.01 s, rupture 0.01 s)",
        "",
        "![T3 forces through each break](failure_2020_histories.png)",
        "",
        "T3's force per real cable through each break (solid), with the static state before (dotted) and after "
        "(dashed).",
        "",
        markdown_table(res.dynamic, ".4g"),
        "",
        "`dynamic_amplification` = (extreme after the break - static before) / (static after - static before), the "
        "extreme taken in the direction of the static change, given only where the static change is at least "
        f"{100 * SIZABLE_CHANGE:g} % of the force before (elsewhere the ratio of two small numbers says little).",
        "",
        "### Accuracy of the peaks: a second method",
        "",
        markdown_table(res.check, ".3g"),
        "",
        "The same runs with radau5 (fixed step, L-stable) beside cvodes-bdf: the largest relative difference of "
        "any group's peak force. Both sample the peaks at the 0.01 s output times, so a peak between samples is "
        "missed by both alike.",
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
    return lines


def _cascade_lines(res: FailureResults) -> list[str]:
    """The cascade of 1 December against the T3 threshold."""
    lines: list[str] = []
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
    return lines


def _amplification_lines(res: FailureResults) -> list[str]:
    """The dynamic amplification against the design factor, the November break in wind, what each model says."""
    lines: list[str] = []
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
    return lines


def present(res: FailureResults, out: Path, command: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in ("static", "dynamic", "check", "cascade", "wind", "modes", "verdicts"):
        getattr(res, name).to_csv(out / f"failure_2020_{name}.csv", index=False)
    _static_figure(res, out, plt)
    _history_figure(res, out, plt)
    lines = [
        *_introduction_lines(res, command),
        *_dynamic_lines(res),
        *_cascade_lines(res),
        *_amplification_lines(res),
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
