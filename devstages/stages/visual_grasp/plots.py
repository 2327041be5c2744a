"""Plots of stage `visual_grasp`: a strip of one grasp seen from the robot's left eye (like
D5.2's Figure 8, right) and the image error against servo steps for every trial."""

from __future__ import annotations

import numpy as np


def plot_servo(ctx, results, strip) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    if strip:
        fig, axes = plt.subplots(1, len(strip), figsize=(2.4 * len(strip), 2.2))
        for ax, (title, image) in zip(np.atleast_1d(axes), strip):
            ax.imshow(image)
            ax.set_title(title, fontsize=9)
            ax.axis("off")
        fig.suptitle(f"{ctx.label}: one grasp from the left eye", fontsize=10)
        fig.tight_layout()
        fig.savefig(ctx.plots_dir / f"{ctx.label}_strip.png", dpi=90)
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    cmap = plt.get_cmap("viridis")
    n = max(len(results), 1)
    for r in results:
        errs = r.get("servo_errors") or []
        if errs:
            style = "-" if r.get("lifted") else ":"
            ax.plot(range(len(errs)), errs, style, color=cmap(r["trial"] / n), lw=1)
    ax.set_yscale("log")
    ax.set_xlabel("servo step (after exploration; the approach follows alignment)")
    ax.set_ylabel("image error, largest coordinate (px)")
    ax.set_title(f"{ctx.label}: every trial (colour: order; dotted: not lifted)", fontsize=9)
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_servo_error.png", dpi=90)
    plt.close(fig)
