"""Plot of stage `imitate_task`: the first tasks on the robot's side of the table, one panel per
key point (true positions after the robot's step, the relations it had to reproduce, OK or not),
like D5.2's Figure 9 strip but for the imitation."""

from __future__ import annotations

import numpy as np

COLOURS = {"red": "tab:red", "green": "tab:green", "blue": "tab:blue", "yellow": "gold",
           "purple": "tab:purple", "cyan": "tab:cyan", "orange": "tab:orange"}
PAD_M = 0.06  # around the region: an object put down at its edge, or pushed past it, is shown


def plot_tasks(ctx, tasks, region, rows: int = 3) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = tasks[:rows]
    if not shown:
        return
    cols = max(1 + len(t["steps"]) for t in shown)
    # panels in the table's true proportions (the robot's side is far wider than deep)
    aspect = ((region.x_m[1] - region.x_m[0] + 2 * PAD_M)
              / (region.y_m[1] - region.y_m[0] + 2 * PAD_M))
    panel_h = 2.3 * min(1.0, aspect) + 0.35
    fig, axes = plt.subplots(len(shown), cols, squeeze=False,
                             figsize=(2.3 * cols, panel_h * len(shown) + 0.4))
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
            ax.set_xlim(region.y_m[1] + PAD_M, region.y_m[0] - PAD_M)
            ax.set_ylim(region.x_m[0] - PAD_M, region.x_m[1] + PAD_M)
            ax.set_aspect("equal")
            ok = "OK" if score.get("ok") else "FAIL"
            ax.set_title(f"task {task['task']} point {c} ({kind}): {ok}", fontsize=7)
    fig.suptitle(f"{ctx.label}: the robot's side after each step (true positions; its left "
                 "on the left)", fontsize=9)
    fig.tight_layout()
    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(ctx.plots_dir / f"{ctx.label}_tasks.png", dpi=90)
    plt.close(fig)
