"""The calibration criterion: does an agent drive with the leaders, inside the mask's reach?

Computed from a sweep's test table, never from H2–H6, so a calibration on it cannot tune
the findings. A setting (a sweep point's values other than the training seed) passes
when, over all its seeds' test episodes of the criterion's experiment on correct
perception: the success rate is at least ``min_success``; the true front vehicle is
inside the mask's reach in at least ``min_reach`` of the steps after the start-up
(``agent.evaluate.metrics.REACH_AFTER``); and the mean speed is at least ``min_speed_ratio`` of
the reference driver's on the same episodes.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from pydantic import Field

from sumo_scenario.config import StrictModel

SEED = "value:seed"
QUANTITIES = ("success", "reach", "speed_ratio")


class CriterionConfig(StrictModel):
    """Thresholds of the calibration criterion (the first calibration's values as defaults)."""

    experiment: str = "exp1"
    case: str = "e"
    reference: str = "idm_true"
    min_success: float = Field(0.8, ge=0, le=1)
    min_reach: float = Field(0.9, ge=0, le=1)
    min_speed_ratio: float = Field(0.85, ge=0)


def setting_columns(table: pd.DataFrame) -> list[str]:
    """The swept-value columns that define a setting: all but the training seed."""
    return [c for c in table.columns if c.startswith("value:") and c != SEED]


#: A setting column's value for a point that does not set that key (the base's value).
UNSET = "–"


def with_unset(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with :data:`UNSET` where a point leaves a swept key to its base (points
    of one sweep may set different keys; an empty cell would drop the point's group)."""
    keys = setting_columns(table)
    return table.assign(**{k: table[k].astype(object).where(table[k].notna(), UNSET)
                           for k in keys}) if keys else table


def varying(result: pd.DataFrame, keys: list[str]) -> list[str]:
    """The setting columns whose value differs between settings (for labels)."""
    return [k for k in keys if result[k].nunique() > 1]


def _paired(table: pd.DataFrame, c: CriterionConfig) -> pd.DataFrame:
    """The criterion experiment's episodes on ``c.case``, with the reference driver's
    speed on the same episode of the same point as ``reference_speed``."""
    on_case = table[table["case"] == c.case]
    agent = on_case[on_case["experiment"] == c.experiment]
    reference = (on_case[on_case["experiment"] == c.reference][["point", "episode", "mean_speed"]]
                 .rename(columns={"mean_speed": "reference_speed"}))
    return with_unset(agent.merge(reference, on=["point", "episode"], how="left"))


def _quantities(rows: pd.DataFrame) -> pd.Series:
    late = rows["late_steps"].sum()
    return pd.Series({
        "episodes": len(rows),
        "success": float((rows["outcome"] == "success").mean()),
        "reach": float(rows["late_in_reach"].sum() / late) if late else float("nan"),
        "speed": float(rows["mean_speed"].mean()),
        "reference_speed": float(rows["reference_speed"].mean()),
        "speed_ratio": float(rows["mean_speed"].mean() / rows["reference_speed"].mean()),
    })


def per_seed(table: pd.DataFrame, c: CriterionConfig) -> pd.DataFrame:
    """The three quantities per setting and training seed (one row per sweep point)."""
    paired = _paired(table, c)
    keys = [*setting_columns(table), *([SEED] if SEED in table.columns else []), "point"]
    return paired.groupby(keys, sort=False).apply(_quantities, include_groups=False).reset_index()


def evaluate(table: pd.DataFrame, c: CriterionConfig) -> pd.DataFrame:
    """The three quantities per setting over all its seeds, each with its pass flag,
    and ``passes`` (all three) and ``shortfall`` (the largest relative miss, 0 when it
    passes: how close a failing setting comes)."""
    paired = _paired(table, c)
    keys = setting_columns(table)
    grouped = paired.groupby(keys, sort=False) if keys else [((), paired)]
    rows = []
    for values, group in grouped:
        values = values if isinstance(values, tuple) else (values,)
        q = _quantities(group)
        q["seeds"] = group["point"].nunique()
        rows.append({**dict(zip(keys, values, strict=True)), **q.to_dict()})
    out = pd.DataFrame(rows)
    limits = {"success": c.min_success, "reach": c.min_reach, "speed_ratio": c.min_speed_ratio}
    misses = []
    for name, limit in limits.items():
        out[f"{name}_ok"] = out[name] >= limit
        misses.append(np.clip((limit - out[name].fillna(0.0)) / limit, 0.0, None))
    out["passes"] = out[[f"{n}_ok" for n in limits]].all(axis=1)
    out["shortfall"] = np.max(np.vstack(misses), axis=0)
    return out


def label(row: pd.Series, keys: list[str]) -> str:
    """``env.action=pedals, seed…``: a setting's values, for tables and axes."""
    return ", ".join(f"{k.removeprefix('value:')}={row[k]}" for k in keys
                     if row[k] != UNSET) or "(one setting)"


def summary_lines(result: pd.DataFrame, c: CriterionConfig, keys: list[str]) -> list[str]:
    """Markdown: the criterion table and which settings pass (or the closest one)."""
    fixed = [k for k in keys if k not in varying(result, keys)]
    keys = varying(result, keys)
    common = (f"Common to every setting: {label(result.iloc[0], fixed)}." if fixed else "")
    lines = [f"Criterion (never H2–H6): {c.experiment} on case {c.case}, over each "
             f"setting's seeds: success ≥ {c.min_success:.0%}; the true front vehicle "
             f"inside the mask's reach in ≥ {c.min_reach:.0%} of the steps after the first "
             f"20 s; mean speed ≥ {c.min_speed_ratio:.2f} of {c.reference}'s on the same "
             f"episodes. {common}", "",
             "| setting | seeds | episodes | success | in reach | speed [m/s] | "
             f"{c.reference} [m/s] | speed ratio | passes |",
             "|---|---|---|---|---|---|---|---|---|"]
    for _, r in result.iterrows():
        lines.append(f"| {label(r, keys)} | {int(r['seeds'])} | {int(r['episodes'])} | "
                     f"{r['success']:.0%} | {r['reach']:.0%} | {r['speed']:.2f} | "
                     f"{r['reference_speed']:.2f} | {r['speed_ratio']:.2f} | "
                     f"{'**yes**' if r['passes'] else 'no'} |")
    passing = result[result["passes"]]
    if not passing.empty:
        names = "; ".join(label(r, keys) for _, r in passing.iterrows())
        lines += ["", f"Passing: {names}."]
    else:
        closest = result.loc[result["shortfall"].idxmin()]
        lines += ["", f"No setting passes. The closest: {label(closest, keys)} (largest "
                  f"relative shortfall {closest['shortfall']:.0%})."]
    return lines


#: Criterion 2's conditions, in the order the report shows them: (a) the criterion
#: experiment on its case, per seed; (b) every experiment tested as trained, per seed.
CONDITIONS2 = ("success_ok", "reach_ok", "speed_ratio_ok", "as_trained_ok")


def criterion2(seeds: pd.DataFrame, trained: pd.DataFrame, c: CriterionConfig
               ) -> pd.DataFrame:
    """Criterion 2 per sweep point (one training seed of one setting).

    :param seeds: :func:`per_seed`'s rows (success, reach, speed_ratio per point)
    :param trained: ``agent.analyse.as_trained.as_trained_rows`` per point and experiment, with a
        ``point`` column and ``passes`` (within ``MAX_GAP`` of training)
    :return: per point, each condition's flag, the experiments that failed (b),
        ``passes`` (all four) and ``miss``: how far the point falls outside its worst
        condition (0 when it passes; success, reach and gap as fractions, speed as a
        ratio; 1 for an unmeasured condition)
    """
    from agent.analyse.as_trained import MAX_GAP

    out = seeds.copy()
    limits = {"success": c.min_success, "reach": c.min_reach, "speed_ratio": c.min_speed_ratio}
    misses = []
    for name, limit in limits.items():
        out[f"{name}_ok"] = out[name].fillna(-1.0) >= limit
        misses.append((limit - out[name]).fillna(1.0))
    worst_gap = trained.groupby("point")["gap"].apply(lambda g: g.abs().max()) \
        if not trained.empty else pd.Series(dtype=float)
    misses.append(out["point"].map(worst_gap).sub(MAX_GAP).fillna(1.0))
    failing = {p: sorted(rows.loc[~rows["passes"], "experiment"])
               for p, rows in trained.groupby("point")} if not trained.empty else {}
    tested = set(trained["point"]) if not trained.empty else set()
    out["as_trained_ok"] = [p in tested and not failing.get(p) for p in out["point"]]
    out["as_trained_failing"] = [", ".join(failing.get(p, [])) if p in tested
                                 else "(no table)" for p in out["point"]]
    out["passes"] = out[list(CONDITIONS2)].all(axis=1)
    out["miss"] = np.clip(np.max(np.vstack(misses), axis=0), 0.0, None)
    return out


def criterion2_settings(points: pd.DataFrame) -> pd.DataFrame:
    """Per setting: how many seeds, how many pass criterion 2, whether all do, and the
    largest :func:`criterion2` miss over its seeds (``points`` from :func:`criterion2` on
    :func:`per_seed`, whose unset keys are filled)."""
    keys = setting_columns(points)
    grouped = points.groupby(keys, sort=False) if keys else [((), points)]
    rows = []
    for values, group in grouped:
        values = values if isinstance(values, tuple) else (values,)
        rows.append({**dict(zip(keys, values, strict=True)), "seeds": len(group),
                     "passing_seeds": int(group["passes"].sum()),
                     "passes_all_seeds": bool(group["passes"].all()),
                     "worst_miss": float(group["miss"].max())})
    return pd.DataFrame(rows)


def criterion2_lines(points: pd.DataFrame, trained: pd.DataFrame, c: CriterionConfig
                     ) -> list[str]:
    """Markdown: criterion 2 per point (each condition per seed) and per setting."""
    from agent.analyse.as_trained import MAX_GAP, WINDOW

    keys = setting_columns(points)
    shown = varying(points, keys) or keys
    lines = [f"Criterion 2 (never H2–H6), on **every** seed: (a) {c.experiment} on case "
             f"{c.case}: success ≥ {c.min_success:.0%}, front vehicle in reach ≥ "
             f"{c.min_reach:.0%} of the steps after 20 s, speed ≥ {c.min_speed_ratio:.2f} "
             f"of {c.reference}'s; (b) tested as trained: every experiment's chosen model, "
             f"tested on its own training scenario, within {MAX_GAP:.0%} of the success of "
             f"the {WINDOW} training episodes before its checkpoint.", "",
             "| setting | seed | success | in reach | speed ratio | tested as trained | "
             "passes |", "|---|---|---|---|---|---|---|"]
    mark = {True: "✓", False: "✗"}
    for _, r in points.iterrows():
        seed = r.get(SEED, "–")
        lines.append(f"| {label(r, shown)} | {seed} | {r['success']:.0%} "
                     f"{mark[r['success_ok']]} | {r['reach']:.0%} {mark[r['reach_ok']]} | "
                     f"{r['speed_ratio']:.2f} {mark[r['speed_ratio_ok']]} | "
                     + ("✓" if r["as_trained_ok"] else f"✗ {r['as_trained_failing']}")
                     + f" | {'**yes**' if r['passes'] else 'no'} |")
    settings = criterion2_settings(points)
    passing = settings[settings["passes_all_seeds"]]
    lines.append("")
    if passing.empty:
        best = settings.sort_values(["passing_seeds", "worst_miss"],
                                    ascending=[False, True], kind="stable").iloc[0]
        lines.append(f"No setting passes on all its seeds. The closest (most passing "
                     f"seeds, then the smallest worst miss): {label(best, shown)} "
                     f"({int(best['passing_seeds'])} of {int(best['seeds'])} seeds; its "
                     f"largest miss on any seed and condition {best['worst_miss']:.2f}).")
    else:
        names = "; ".join(label(r, shown) for _, r in passing.iterrows())
        lines.append(f"Passing on all their seeds: {names}.")
    if not trained.empty:
        lines += ["", "Tested as trained, per point and experiment:", "",
                  "| point | experiment | case | acting | test success | training success "
                  "before the checkpoint | gap |", "|---|---|---|---|---|---|---|"]
        for _, r in trained.iterrows():
            lines.append(f"| {r['point']} | {r['experiment']} | {r['case']} | "
                         f"{r['evaluation']} | {r['test_success']:.0%} | "
                         f"{r['train_success']:.0%} | {r['gap']:+.0%} |")
    return lines
