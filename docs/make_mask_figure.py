"""Draw docs/img/mask.png: the observation's mask, labelled, beside the perceived mask of
case a (f1 removed). Run from the repository root: python docs/make_mask_figure.py"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sumo_scenario.env import UncertainPerceptionEnv

NAMES = {0: "unlabeled 0", 42: "vehicle 42", 90: "road 90", 118: "sidewalk 118",
         170: "road line 170"}


def masks() -> tuple[np.ndarray, np.ndarray]:
    env = UncertainPerceptionEnv({"perception": "a"})
    try:
        env.reset(seed=3)
        for _ in range(120):
            env.step(np.array([0.4], dtype=np.float32))
        episode = env._episode
        keep = np.ones(len(episode.states.ids), bool)
        true_mask = env.bev.render(*env._drawables(episode.states, keep))
        return true_mask, episode.perceived
    finally:
        env.close()


def main() -> None:
    true_mask, perceived = masks()
    fig, axes = plt.subplots(1, 2, figsize=(6.5, 7.5))
    for ax, mask, title in ((axes[0], true_mask, "true (case e)"),
                            (axes[1], perceived, "perceived, case a (f1 removed)")):
        ax.imshow(mask, cmap="gray", vmin=0, vmax=255, aspect="equal")
        ax.set_title(title, fontsize=9)
        ax.set_xticks(range(4), ["0", "1", "2\nego lane", "3"], fontsize=7)
        rows = (0, 5, 10, 15, 20, 24)
        ax.set_yticks(rows, [f"row {r}: {40 - 2 * r} to {38 - 2 * r} m" for r in rows],
                      fontsize=7)
    handles = [plt.Rectangle((0, 0), 1, 1, color=str(v / 255)) for v in NAMES]
    fig.legend(handles, NAMES.values(), loc="lower center", ncol=5, fontsize=7)
    fig.suptitle("the 25 × 4 mask, 2 m cells, 40 m ahead to 10 m behind the ego's centre",
                 fontsize=9)
    out = Path("docs/img/mask.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
