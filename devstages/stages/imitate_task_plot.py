"""Plot of stage `imitate_task`: the first tasks on the robot's side of the table, one panel per
key point (true positions after the robot's step, the relations it had to reproduce, OK or not),
like the seed's Figure 9 strip but for the imitation."""

from __future__ import annotations

import numpy as np

COLOURS = {"red": "tab:red", "green": "tab:green", "blue": "tab:blue", "yellow": "gold",
           "purple": "tab:purple", "cyan": "tab:cyan", "orange": "tab:orange"}


def plot_tasks(ctx, tasks, region, rows: int = 3) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = tasks[:rows]
    if not shown:
        return
    cols = max(1 + len(t["steps"]) for t in shown)
    fig, axes = plt.subplots(len(shown), cols, figsize=(2.3 * cols, 2.3 * len(shown)),
                             squeeze=False)
    cells = region.grid()
    for r, task in enumerate(shown):
        points = [("initial", task["initial"])] + [(s["kind"], s) for s in task["steps"]]
        for c in range(cols):
            ax = axes[r][c]
            ax.set_xticks([])
            ax.set_yticks([])
            if c >= len(points):
                ax.axis("off")
                continue
            kind, score = points[c]
            ax.scatter(cells[:, 1], cells[:, 0], s=1, color="0.85")
            for name, xy in score.get("true_xy", {}).items():
                colour = COLOURS.get(name.split()[0], "k")
                ax.scatter([xy[1]], [xy[0]], s=120, color=colour, edgecolor="k")
            # the robot's view: its left (+y) on the left, away from it (+x) up
            ax.set_xlim(region.y_m[1] + 0.02, region.y_m[0] - 0.02)
            ax.set_ylim(region.x_m[0] - 0.02, region.x_m[1] + 0.02)
            ok = "OK" if score.get("ok") else "FAIL"
            ax.set_title(f"task {task['task']} point {c} ({kind}): {ok}", fontsize=7)
    fig.suptitle(f"{ctx.label}: the robot's side after each step (true positions; its left "
                 "on the left)", fontsize=9)
    fig.tight_layout()
    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(ctx.plots_dir / f"{ctx.label}_tasks.png", dpi=90)
    plt.close(fig)
