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


def plot_learning(ctx, records, marks) -> None:
    """The held-out learning curve: servo steps (probes apart), final alignment error and
    first-attempt success against the training grasps the frozen memory had seen."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    def per_mark(key, reduce=np.mean):
        out = []
        for m in marks:
            vals = [r[key] for r in records if r["checkpoint"] == m and key in r]
            out.append(float(reduce(vals)) if vals else np.nan)
        return np.array(out)
    steps, probes = per_mark("servo_steps"), per_mark("probes")
    final = per_mark("final_alignment_px", np.median)
    success = np.array([np.mean([r["lifted"] for r in records if r["checkpoint"] == m] or [np.nan])
                        for m in marks])
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
    axes[0].plot(marks, steps, "o-", label="servo steps")
    axes[0].plot(marks, steps + probes, "s--", label="+ exploratory probes")
    axes[0].set_ylabel("steps to align (mean)")
    axes[0].legend(fontsize=8)
    axes[1].plot(marks, final, "o-")
    axes[1].set_ylabel("final alignment error (px, median)")
    axes[2].plot(marks, success, "o-")
    axes[2].set_ylim(-0.05, 1.05)
    axes[2].set_ylabel("first-attempt success")
    for ax in axes:
        ax.set_xlabel("training grasps before the memory froze")
    n = len({r["placement"] for r in records})
    fig.suptitle(f"{ctx.label}: {n} held-out placements, memory frozen at each checkpoint",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_learning.png", dpi=90)
    plt.close(fig)
