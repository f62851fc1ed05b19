"""The paper's figures, from a study's tables (PNG, matplotlib's headless backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from agent.evaluate.metrics import shown_in
from agent.tables import atomic_write
from sumo_scenario.cases import COLOURS, MPC_CASES, ordered
from sumo_scenario.cases import label as case_label


def save(fig: plt.Figure, path: Path) -> Path:
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110,
                                               bbox_inches="tight"))
    plt.close(fig)
    return path


def reward_progression(train: dict[str, pd.DataFrame], validation: dict[str, pd.DataFrame],
                       path: Path) -> Path:
    """Training returns (and their running mean) and validation mean returns per episode."""
    fig, axes = plt.subplots(1, len(train), figsize=(5 * len(train), 3.6), squeeze=False,
                             sharey=True)
    for ax, (name, episodes) in zip(axes[0], train.items(), strict=True):
        if not episodes.empty:
            ax.plot(episodes["episode"], episodes["return"], ".", ms=2, alpha=0.3,
                    color="tab:blue", label="training episode")
            window = max(1, min(50, len(episodes) // 5))
            ax.plot(episodes["episode"], episodes["return"].rolling(window, min_periods=1).mean(),
                    color="tab:blue", label=f"training, mean of {window}")
        val = validation.get(name)
        if val is not None and not val.empty:
            ax.plot(val["episode"], val["mean_return"], "o-", color="tab:orange", ms=3,
                    label="validation (20 episodes)")
        ax.set(title=name, xlabel="training episode", ylabel="return")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    return save(fig, path)


def front_distance(traces: pd.DataFrame, case: str, path: Path) -> Path:
    """Bumper gap to the true front vehicle over the first test episode of ``case``."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for name, rows in traces[(traces["case"] == case) & (traces["episode"] == 0)].groupby(
            "experiment", sort=True):
        ax.plot(rows["step"], rows["gap"], label=name)
    ax.set(title=f"distance to the front vehicle, one test episode, case {case_label(case)}",
           xlabel="time step", ylabel="bumper gap [m]")
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend()
    else:
        ax.text(0.5, 0.5, f"no kept trace of case {case_label(case)}", ha="center",
                transform=ax.transAxes)
    return save(fig, path)


def boxplots(episodes: pd.DataFrame, path: Path) -> Path:
    """The grid: the boxplotted metrics (rows, ``agent.evaluate.metrics``) by case
    (columns), one box per experiment."""
    cases = ordered(set(episodes["case"]))
    names = sorted(episodes["experiment"].unique())
    metrics = shown_in("boxplot")
    fig, axes = plt.subplots(len(metrics), len(cases),
                             figsize=(2.3 * len(cases), 2.25 * len(metrics)),
                             squeeze=False, sharex="col", sharey="row")
    for row, (column, label) in enumerate((m.name, m.label) for m in metrics):
        for col, case in enumerate(cases):
            ax = axes[row][col]
            data = [episodes[(episodes["case"] == case) & (episodes["experiment"] == n)][column]
                    .dropna().to_numpy() for n in names]
            shown = [(n, d) for n, d in zip(names, data, strict=True) if d.size]
            if shown:
                ax.boxplot([d for _, d in shown], tick_labels=[n for n, _ in shown])
            ax.tick_params(axis="x", labelsize=7, rotation=50)
            if row == 0:
                ax.set_title(case_label(case), fontsize=9)
            if col == 0:
                ax.set_ylabel(label, fontsize=8)
            ax.grid(alpha=0.3)
    return save(fig, path)


def mpc_episode(traces: pd.DataFrame, experiment: str, path: Path) -> Path:
    """One MPC test episode of ``experiment``: gap and speed, the active case shaded."""
    rows = traces[(traces["experiment"] == experiment) & (traces["case"] == "mpc")
                  & (traces["episode"] == 0)]
    fig, ax = plt.subplots(figsize=(9, 3.8))
    if not rows.empty:
        steps, cases = rows["step"].to_numpy(), rows["active_case"].to_numpy()
        change = np.flatnonzero(np.r_[True, cases[1:] != cases[:-1]])
        for start, end in zip(change, np.r_[change[1:], len(cases)], strict=True):
            c = cases[start]
            ax.axvspan(steps[start], steps[end - 1] + 1, color=COLOURS.get(c, "grey"),
                       alpha=0.18, lw=0)
        ax.plot(steps, rows["gap"], color="black", label="bumper gap [m]")
        twin = ax.twinx()
        twin.plot(steps, rows["speed"], color="tab:blue", alpha=0.7, label="speed [m/s]")
        twin.set_ylabel("speed [m/s]", color="tab:blue")
    shown = ordered(set(rows["active_case"])) if not rows.empty else list(MPC_CASES)
    handles = [plt.Rectangle((0, 0), 1, 1, color=COLOURS.get(c, "grey"), alpha=0.3)
               for c in shown]
    ax.legend(handles, [case_label(c) for c in shown], fontsize=7, ncol=5, loc="upper left")
    ax.set(title=f"{experiment}: one MPC test episode (shading: the case in force)",
           xlabel="time step", ylabel="bumper gap [m]")
    return save(fig, path)


def outcome_rates(episodes: pd.DataFrame, path: Path) -> Path:
    """Stacked outcome shares per experiment and case."""
    cases = ordered(set(episodes["case"]))
    names = sorted(episodes["experiment"].unique())
    outcomes = ("success", "collision", "timeout", "stuck")
    colours = ("#4daf4a", "#e41a1c", "#ff7f00", "#999999")
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.4), squeeze=False,
                             sharey=True)
    for ax, name in zip(axes[0], names, strict=True):
        sub = episodes[episodes["experiment"] == name]
        present = [c for c in cases if c in set(sub["case"])]
        bottom = np.zeros(len(present))
        for outcome, colour in zip(outcomes, colours, strict=True):
            share = np.array([(sub[sub["case"] == c]["outcome"] == outcome).mean()
                              for c in present])
            ax.bar([case_label(c) for c in present], share, bottom=bottom, color=colour,
                   label=outcome)
            bottom += share
        ax.set(title=name, ylabel="share of test episodes", ylim=(0, 1))
        ax.tick_params(axis="x", labelsize=7, rotation=45)
        plt.setp(ax.get_xticklabels(), ha="right", rotation_mode="anchor")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, ncol=len(outcomes), loc="lower center",
               bbox_to_anchor=(0.5, 1.0), frameon=False)  # above the panels, off the bars
    return save(fig, path)


def by_point(table: pd.DataFrame, column: str, path: Path) -> Path:
    """A sweep's points side by side: the success rate (``column="outcome"``) or the mean
    of a metric, per case, one bar per point and experiment."""
    values = table.assign(value=(table["outcome"] == "success") if column == "outcome"
                          else table[column])
    means = values.groupby(["case", "point", "experiment"])["value"].mean().unstack("case")
    cases = ordered(means.columns)
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(means)), 3.8))
    width = 0.8 / max(1, len(cases))
    x = np.arange(len(means))
    for i, case in enumerate(cases):
        ax.bar(x + i * width, means[case].to_numpy(), width, label=case_label(case),
               color=COLOURS.get(case, "#555555"))
    ax.set_xticks(x + 0.4 - width / 2, [f"{p}\n{e}" for p, e in means.index], fontsize=6)
    ax.set_ylabel("success rate" if column == "outcome" else column)
    ax.legend(fontsize=7, ncol=len(cases))
    return save(fig, path)


def seed_points(table: pd.DataFrame, path: Path) -> Path:
    """Per seed (points) the success rate and the mean of each boxplot metric, with the
    mean over seeds and its bootstrap 95 % band, by case and experiment: a single run
    would hide the spread between seeds."""
    from agent.analyse.seed_stats import bootstrap_ci

    data = table.assign(success=(table["outcome"] == "success").astype(float))
    panels = (("success", "success rate"), *((m.name, m.label) for m in shown_in("boxplot")))
    per_seed = data.groupby(["experiment", "case", "value:seed"])[
        [c for c, _ in panels]].mean().reset_index()
    names = sorted(per_seed["experiment"].unique())
    cases = ordered(set(per_seed["case"]))
    #: at most 10 inches wide: readable at the docs' width whatever the cases and seeds
    fig, axes = plt.subplots(len(panels), 1, figsize=(min(10, max(6, 0.7 * len(cases)
                                                                  * len(names))),
                                                      2.2 * len(panels)), sharex=True)
    rng = np.random.default_rng(0)
    width = 0.8 / max(1, len(names))
    for ax, (column, label) in zip(axes, panels, strict=True):
        for j, name in enumerate(names):
            for i, case in enumerate(cases):
                values = per_seed[(per_seed["experiment"] == name)
                                  & (per_seed["case"] == case)][column].dropna().to_numpy()
                if values.size == 0:
                    continue
                x = i + (j - (len(names) - 1) / 2) * width
                lo, hi = bootstrap_ci(values, rng)
                ax.plot([x, x], [lo, hi], color=f"C{j}", lw=6, alpha=0.3)
                ax.plot([x - width / 3, x + width / 3], [values.mean()] * 2, color=f"C{j}")
                ax.plot(np.full(values.size, x), values, "o", color=f"C{j}", ms=3,
                        label=name if i == 0 else None)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=8, ncol=len(names), loc="lower center",
                   bbox_to_anchor=(0.5, 1.0), frameon=False)
    axes[-1].set_xticks(range(len(cases)), [case_label(c) for c in cases], fontsize=8,
                        rotation=30, ha="right")
    return save(fig, path)


def against_value(table: pd.DataFrame, key: str, path: Path) -> Path:
    """Success rate, brake frequency and mean distance to the front vehicle against one
    swept numeric value (e.g. the estimator's miss rate), one line per experiment and
    case."""
    column = f"value:{key}"
    data = table.assign(value=pd.to_numeric(table[column]),
                        success=table["outcome"] == "success")
    panels = (("success", "success rate"), ("brake_frequency", "brake frequency"),
              ("mean_gap", "distance to front vehicle [m]"))
    fig, axes = plt.subplots(1, len(panels), figsize=(15, 3.6))
    for (name, case), rows in data.groupby(["experiment", "case"]):
        means = rows.groupby("value")[[c for c, _ in panels]].mean()
        style = {"color": COLOURS.get(case, "black"), "marker": "o", "ms": 3,
                 "ls": "--" if case == "s4" else "-",
                 "label": f"{name} {case_label(case)}"}
        for ax, (column_name, _) in zip(axes, panels, strict=True):
            ax.plot(means.index, means[column_name], **style)
    for ax, (_, label) in zip(axes, panels, strict=True):
        ax.set(xlabel=key, ylabel=label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    axes[-1].legend(fontsize=6, ncol=2)
    return save(fig, path)


def criterion(seeds: pd.DataFrame, settings: pd.DataFrame, keys: list[str],
              limits: dict[str, float], path: Path) -> Path:
    """The calibration criterion's three quantities per setting: each training seed a
    point, the value over all seeds a bar (green where the setting passes), the
    threshold a dashed line."""
    from agent.analyse.calibration import label, varying

    shown = varying(settings, keys)
    panels = (("success", "success rate on e"), ("reach", "share of steps in reach"),
              ("speed_ratio", "speed / reference speed"))
    names = [label(r, shown).replace(", ", "\n") for _, r in settings.iterrows()]
    fig, axes = plt.subplots(1, len(panels), figsize=(max(9, 1.6 * len(names) * 3), 4))
    x = np.arange(len(names))
    for ax, (column, title) in zip(axes, panels, strict=True):
        colours = ["#4daf4a" if ok else "#bbbbbb" for ok in settings["passes"]]
        ax.bar(x, settings[column].to_numpy(), 0.6, color=colours)
        for i, (_, row) in enumerate(settings.iterrows()):
            mine = seeds
            for k in keys:
                mine = mine[mine[k] == row[k]]
            ax.plot(np.full(len(mine), i), mine[column], "o", color="black", ms=4)
        ax.axhline(limits[column], ls="--", color="#e41a1c", lw=1)
        ax.annotate(f"threshold {limits[column]:g}", xy=(1, limits[column]),
                    xycoords=("axes fraction", "data"), ha="right", va="bottom",
                    fontsize=7, color="#e41a1c")
        ax.set_xticks(x, names, fontsize=6)
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    return save(fig, path)


def information_over_seeds(per_seed: pd.DataFrame, controls: pd.DataFrame | None,
                           informed: str, uninformed: str, path: Path) -> Path:
    """The value of information with the seed as the unit: per quantity (success,
    collisions, mean speed [m/s]) the per-seed differences (points), their mean and BCa
    95 % band, for ``informed − uninformed`` and, when tested, the informed agent told
    zeros or a random case minus told the truth. Zero is marked: a band across it is no
    effect shown."""
    from agent.analyse.information import CONTROLS, QUANTITIES
    from agent.analyse.seed_stats import bootstrap_ci

    comparisons = [(f"{informed} − {uninformed}", per_seed)]
    if controls is not None and not controls.empty:
        comparisons += [(f"{informed}: {c} − truth", controls[controls["told"] == c])
                        for c in CONTROLS]
    quantities = ("success", "collision", "mean_speed")
    fig, axes = plt.subplots(1, len(quantities), figsize=(3.2 * len(quantities), 3.2))
    rng = np.random.default_rng(0)
    for ax, quantity in zip(axes, quantities, strict=True):
        for i, (_, rows) in enumerate(comparisons):
            values = rows[rows["quantity"] == quantity]["difference"].dropna().to_numpy(float)
            if values.size == 0:
                continue
            lo, hi = bootstrap_ci(values, rng)
            ax.plot([i, i], [lo, hi], color=f"C{i}", lw=8, alpha=0.3)
            ax.plot([i - 0.25, i + 0.25], [values.mean()] * 2, color=f"C{i}")
            ax.plot(np.full(values.size, i), values, "o", color=f"C{i}", ms=4)
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_title(f"{QUANTITIES[quantity][0]}: difference", fontsize=9)
        ax.set_xticks(range(len(comparisons)), [name for name, _ in comparisons], fontsize=7,
                      rotation=30, ha="right")
        ax.grid(alpha=0.3)
    return save(fig, path)
