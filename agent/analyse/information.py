"""The value of information: what being told the perturbation is worth to the agent.

Experiment 3's agent (trained on MPC, told the case) against experiment 2's (trained on
MPC, not told), on the same paired MPC test episodes: the differences E3 − E2 in
success, collisions, return, mean speed and time to goal, with BCa bootstrap 95 %
confidence intervals over the episodes. Two controls show whether E3 uses its
information at all: the same agent on the same episodes told "correct" at every step
(zeros) and told a case drawn at random per interval (``test/information_controls``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from scipy import stats

#: Per-episode quantities compared: name -> (label, format).
QUANTITIES = {"success": ("success", ".0%"), "collision": ("collisions", ".0%"),
              "return": ("return", ".1f"), "mean_speed": ("mean speed [m/s]", ".2f")}
RESAMPLES = 2000
SEED = 0


def _per_episode(episodes: pd.DataFrame) -> pd.DataFrame:
    return episodes.assign(success=(episodes["outcome"] == "success").astype(float),
                           collision=(episodes["outcome"] == "collision").astype(float))


def _ci(values: np.ndarray) -> tuple[float, float]:
    """BCa 95 % CI of the mean (``agent.analyse.seed_stats.bootstrap_ci``)."""
    from agent.analyse.seed_stats import bootstrap_ci

    return bootstrap_ci(values, np.random.default_rng(SEED))


def _ci_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """BCa 95 % CI of mean(a) − mean(b) for two independent samples."""
    if min(len(a), len(b)) < 2:
        return float("nan"), float("nan")
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        return float(a[0] - b[0]), float(a[0] - b[0])
    for method in ("BCa", "percentile"):  # BCa is undefined on few distinct values
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            low, high = stats.bootstrap((a, b), lambda x, y: np.mean(x) - np.mean(y),
                                        n_resamples=RESAMPLES, method=method,
                                        rng=np.random.default_rng(SEED)).confidence_interval
        if np.isfinite(low) and np.isfinite(high):
            break
    return float(low), float(high)


def value_rows(episodes: pd.DataFrame, informed: str, uninformed: str,
               step_length: float) -> list[dict]:
    """E3 − E2 per quantity on their paired MPC episodes (and time to goal [s] over each
    one's successful episodes)."""
    mpc = _per_episode(episodes[episodes["case"] == "mpc"])
    a = mpc[mpc["experiment"] == informed].set_index("episode")
    b = mpc[mpc["experiment"] == uninformed].set_index("episode")
    common = a.index.intersection(b.index)
    rows = []
    for name in QUANTITIES:
        diff = (a.loc[common, name] - b.loc[common, name]).to_numpy(float)
        low, high = _ci(diff)
        rows.append({"quantity": name, "informed": float(a.loc[common, name].mean()),
                     "uninformed": float(b.loc[common, name].mean()),
                     "difference": float(diff.mean()), "low": low, "high": high,
                     "episodes": len(common)})
    goal = {k: (f.loc[common][f.loc[common, "success"] == 1.0]["steps"] * step_length
                ).to_numpy(float) for k, f in (("a", a), ("b", b))}
    low, high = _ci_difference(goal["a"], goal["b"])
    mean = {k: float(v.mean()) if len(v) else float("nan") for k, v in goal.items()}
    rows.append({"quantity": "time_to_goal", "informed": mean["a"], "uninformed": mean["b"],
                 "difference": mean["a"] - mean["b"], "low": low, "high": high,
                 "episodes": int(min(len(goal["a"]), len(goal["b"])))})
    return rows


def _fmt(value: float, fmt: str) -> str:
    return "–" if value != value else format(value, fmt)


def section(episodes: pd.DataFrame, controls: pd.DataFrame | None, experiments,
            step_length: float) -> list[str]:
    """Markdown: the value of information and the controls (empty without E2 and E3)."""
    informed = next((e.name for e in experiments if e.condition == 3), None)
    uninformed = next((e.name for e in experiments if e.condition == 2), None)
    if informed is None or uninformed is None or "mpc" not in set(episodes["case"]):
        return []
    rows = value_rows(episodes, informed, uninformed, step_length)
    lines = ["## The value of information", "",
             f"{informed} (told the case) against {uninformed} (not told), both trained on "
             "MPC, on the same paired MPC test episodes: the difference and its BCa 95 % "
             "confidence interval over the episodes (time to goal over each one's "
             "successful episodes).", "",
             f"| quantity | {informed} | {uninformed} | {informed} − {uninformed} | 95 % CI |",
             "|---|---|---|---|---|"]
    labels = {**QUANTITIES, "time_to_goal": ("time to goal [s]", ".1f")}
    for r in rows:
        label, fmt = labels[r["quantity"]]
        signed = "+" + fmt if not fmt.endswith("%") else "+.0%"
        lines.append(f"| {label} | {_fmt(r['informed'], fmt)} | {_fmt(r['uninformed'], fmt)} "
                     f"| {_fmt(r['difference'], signed)} | [{_fmt(r['low'], signed)}, "
                     f"{_fmt(r['high'], signed)}] |")
    if controls is not None and not controls.empty:
        told = _per_episode(controls[controls["experiment"] == informed])
        lines += ["", f"Does {informed} use its information? The same agent on the same MPC "
                  "episodes told the truth, told \"correct\" at every step (zeros), and told a "
                  "case drawn at random per interval:", "",
                  "| told | episodes | success | collisions | return | mean speed [m/s] |",
                  "|---|---|---|---|---|---|"]
        for name in ("truth", "zeros", "random"):
            sub = told[told["told"] == name]
            if sub.empty:
                continue
            lines.append(f"| {name} | {len(sub)} | {sub['success'].mean():.0%} | "
                         f"{sub['collision'].mean():.0%} | {sub['return'].mean():.1f} | "
                         f"{sub['mean_speed'].mean():.2f} |")
    return [*lines, ""]


def over_seeds(table: pd.DataFrame, informed: str, uninformed: str) -> pd.DataFrame:
    """Per seed (a sweep's ``value:seed``) the mean E3 − E2 difference of each quantity on
    the paired MPC episodes of that seed's point."""
    rows = []
    for seed, point in table.groupby("value:seed", sort=True):
        for r in value_rows(point, informed, uninformed, step_length=1.0)[:len(QUANTITIES)]:
            rows.append({"seed": seed, "quantity": r["quantity"],
                         "difference": r["difference"]})
    return pd.DataFrame(rows)


def seeds_section(per_seed: pd.DataFrame, informed: str, uninformed: str) -> list[str]:
    """Markdown: the value of information with the seed as the unit (BCa CIs over
    seeds)."""
    from agent.analyse.seed_stats import bootstrap_ci, seed_test_p

    lines = ["## The value of information over seeds", "",
             f"{informed} − {uninformed} on the MPC test episodes, per seed (each seed a "
             "full study) and over seeds: mean, BCa bootstrap 95 % CI over seeds, p of a "
             "t test across seeds against 0.", "",
             "| quantity | per seed | mean | 95 % CI | p |", "|---|---|---|---|---|"]
    for name, (label, fmt) in QUANTITIES.items():
        values = per_seed[per_seed["quantity"] == name]["difference"].to_numpy(float)
        if not len(values):
            continue
        signed = "+.0%" if fmt.endswith("%") else "+" + fmt
        low, high = bootstrap_ci(values, np.random.default_rng(SEED))
        lines.append(f"| {label} | {', '.join(format(v, signed) for v in values)} | "
                     f"{values.mean():{signed}} | [{low:{signed}}, {high:{signed}}] | "
                     f"{seed_test_p(values):.2f} |")
    return [*lines, ""]
