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

from agent.evaluate.metrics import BY_METRIC

#: Per-episode quantities compared: name -> (label, format).
QUANTITIES = {"success": ("success", ".0%"), "collision": ("collisions", ".0%"),
              **{n: (BY_METRIC[n].label, BY_METRIC[n].fmt) for n in ("return", "mean_speed")}}
#: ... and the time to goal beside them (value of information only).
VALUE_QUANTITIES = {**QUANTITIES, "time_to_goal": ("time to goal [s]", ".1f")}
RESAMPLES = 2000
SEED = 0


def step_length(experiments) -> float:
    """The simulation step [s] of a study's experiments (they share the scenario)."""
    return experiments[0].env_config().sumo.step_length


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
    for r in rows:
        label, fmt = VALUE_QUANTITIES[r["quantity"]]
        signed = _signed(fmt)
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


def over_seeds(table: pd.DataFrame, informed: str, uninformed: str,
               step_length: float) -> pd.DataFrame:
    """Per seed (a sweep's ``value:seed``) the mean E3 − E2 difference of each quantity
    (time to goal in s over each one's successful episodes: NaN when one has none) on the
    paired MPC episodes of that seed's point.

    :param step_length: the simulation step [s]
    """
    rows = []
    for seed, point in table.groupby("value:seed", sort=True):
        for r in value_rows(point, informed, uninformed, step_length):
            rows.append({"seed": seed, "quantity": r["quantity"],
                         "difference": r["difference"]})
    return pd.DataFrame(rows)


#: The information controls against the truth: what the informed agent was told instead.
CONTROLS = ("zeros", "random")


def controls_over_seeds(controls: pd.DataFrame, informed: str) -> pd.DataFrame:
    """Per seed and control (:data:`CONTROLS`), the mean difference of each quantity
    between the informed agent told the control and told the truth, on the same MPC
    episodes (a sweep's ``information_controls`` tables with ``value:seed``)."""
    rows = []
    told = _per_episode(controls[controls["experiment"] == informed])
    for seed, point in told.groupby("value:seed", sort=True):
        truth = point[point["told"] == "truth"].set_index("episode")
        for control in CONTROLS:
            other = point[point["told"] == control].set_index("episode")
            common = truth.index.intersection(other.index)
            if common.empty:
                continue
            for name in QUANTITIES:
                rows.append({"seed": seed, "told": control, "quantity": name,
                             "difference": float((other.loc[common, name]
                                                  - truth.loc[common, name]).mean())})
    return pd.DataFrame(rows)


def redundancy_over_seeds(redundancy: pd.DataFrame) -> pd.DataFrame:
    """Per seed, driver and features: how well "f1 hidden" is predicted over all cases
    and its base rate (a sweep's redundancy tables with ``value:seed``)."""
    rows = redundancy[(redundancy["target"] == "f1_hidden") & (redundancy["case"] == "all")]
    features = rows["features"] if "features" in rows.columns else "observation"
    return (rows.assign(features=features)
            [["value:seed", "driver", "features", "accuracy", "base_rate"]]
            .rename(columns={"value:seed": "seed"}).reset_index(drop=True))


def _signed(fmt: str) -> str:
    return "+.0%" if fmt.endswith("%") else "+" + fmt


def _over_seeds_row(label: str, values: np.ndarray, fmt: str) -> str:
    """``| label | per seed | mean | BCa 95 % CI | p |`` (seeds with no value shown "–"
    and left out of the statistics)."""
    from agent.analyse.seed_stats import bootstrap_ci, seed_test_p

    kept = values[np.isfinite(values)]
    shown = ", ".join(format(v, fmt) if np.isfinite(v) else "–" for v in values)
    if not len(kept):
        return f"| {label} | {shown} | – | – | – |"
    low, high = bootstrap_ci(kept, np.random.default_rng(SEED))
    return (f"| {label} | {shown} | {kept.mean():{fmt}} | [{low:{fmt}}, {high:{fmt}}] | "
            f"{seed_test_p(kept):.2f} |")


def _headline(per_seed: pd.DataFrame, redundancy: pd.DataFrame | None, informed: str,
              uninformed: str) -> list[str]:
    """The section's first sentences: how redundant, how much it was worth."""
    from agent.analyse.seed_stats import bootstrap_ci

    success = per_seed[per_seed["quantity"] == "success"]["difference"].to_numpy(float)
    low, high = bootstrap_ci(success, np.random.default_rng(SEED))
    worth = (f"**How much it was worth:** {informed} − {uninformed} in MPC success "
             f"{success.mean():+.0%} (BCa 95 % CI over {len(success)} seeds "
             f"[{low:+.0%}, {high:+.0%}]).")
    if redundancy is None or redundancy.empty:
        return [worth, ""]
    observed = redundancy[redundancy["features"] == "observation"]
    parts = []
    for driver, rows in observed.groupby("driver", sort=False):
        parts.append(f"{driver} {rows['accuracy'].mean():.0%} (base rate "
                     f"{rows['base_rate'].mean():.0%})")
    return [f"**How redundant the information was:** \"f1 hidden\" predicted from the "
            f"uninformed observation on held-out MPC steps, mean over seeds, under each "
            f"driver's states: {'; '.join(parts)}. {worth}", ""]


def seeds_section(per_seed: pd.DataFrame, informed: str, uninformed: str,
                  controls: pd.DataFrame | None = None,
                  redundancy: pd.DataFrame | None = None) -> list[str]:
    """Markdown: how redundant the information was and how much it was worth, with the
    seed as the unit (BCa CIs over seeds): :func:`over_seeds`, and when given
    :func:`controls_over_seeds` and :func:`redundancy_over_seeds` rows."""
    lines = ["## The information over seeds: how redundant, how much it was worth", "",
             *_headline(per_seed, redundancy, informed, uninformed)]
    if redundancy is not None and not redundancy.empty:
        lines += ["How well a classifier predicts \"f1 hidden\" (cases a, c, d) from what the "
                  "uninformed agent sees, per seed's study (its redundancy diagnostic): near "
                  "100 % the information is redundant, near the base rate it is not.", "",
                  "| driving | from | accuracy per seed | mean | base rate (mean) |",
                  "|---|---|---|---|---|"]
        for (driver, features), rows in redundancy.groupby(["driver", "features"], sort=False):
            lines.append(f"| {driver} | {features} | "
                         f"{', '.join(f'{v:.0%}' for v in rows['accuracy'])} | "
                         f"{rows['accuracy'].mean():.0%} | {rows['base_rate'].mean():.0%} |")
        lines.append("")
    lines += [f"{informed} − {uninformed} on the MPC test episodes, per seed (each seed a "
              "full study) and over seeds: mean, BCa bootstrap 95 % CI over seeds, p of a "
              "t test across seeds against 0 (time to goal over each one's successful "
              "episodes; a seed where one has none is left out).", "",
              "| quantity | per seed | mean | 95 % CI | p |", "|---|---|---|---|---|"]
    for name, (label, fmt) in VALUE_QUANTITIES.items():
        values = per_seed[per_seed["quantity"] == name]["difference"].to_numpy(float)
        if len(values):
            lines.append(_over_seeds_row(label, values, _signed(fmt)))
    lines.append("")
    if controls is not None and not controls.empty:
        lines += [f"Does {informed} use its information? The same agent on the same MPC "
                  "episodes told \"correct\" at every step (zeros) or a case drawn at random "
                  "per interval, minus told the truth, per seed and over seeds:", "",
                  "| told | quantity | per seed | mean | 95 % CI | p |",
                  "|---|---|---|---|---|---|"]
        for control in CONTROLS:
            for name, (label, fmt) in QUANTITIES.items():
                values = controls[(controls["told"] == control)
                                  & (controls["quantity"] == name)]["difference"]
                if len(values):
                    lines.append(f"| {control} " + _over_seeds_row(
                        label, values.to_numpy(float), _signed(fmt)))
        lines.append("")
    return lines
