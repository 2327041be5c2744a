"""Plots of stage `arm_head_map`: the kinematic learning curve and the babbled workspace."""

from __future__ import annotations

import numpy as np


def plot_learning_curve(ctx, learners, gate_cm: float | None) -> None:
    """CSV and PNG of the learning curve: reach error by the arm's kinematics (FK of the
    predicted posture, no movement) on the held-out targets, against babbling samples; the
    configured gate drawn where there is one."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    rows = ["babbling,samples,reach_error_cm"] + [
        f"{lr.mode},{n},{e:.4f}" for lr in learners for n, e in lr.curve]
    (ctx.plots_dir / f"{ctx.label}_learning_curve.csv").write_text("\n".join(rows) + "\n")
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for learner in learners:
        curve = [(n, e) for n, e in learner.curve if n > 0]  # log axis: no empty map
        if curve:
            counts, errs = zip(*curve)
            ax.plot(counts, errs, "o-", label=f"{learner.mode} babbling")
    if gate_cm is not None:
        ax.axhline(gate_cm, color="k", ls="--", lw=0.8,
                   label=f"gate reach_error_cm <= {gate_cm:g}")
    ax.set_xscale("log")
    ticks = sorted({n for n, _ in learners[0].curve if n > 0}) if learners else []
    if ticks:
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
    ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%d"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("babbling samples")
    ax.set_ylabel("reach error (cm)")
    ax.set_title(f"{ctx.label}: kinematic reach error (FK of the predicted\n"
                 "posture, no movement) on held-out targets", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_learning_curve.png", dpi=90)
    plt.close(fig)


def plot_workspace(ctx, babbled_m: np.ndarray, targets_m: np.ndarray, table_z_m) -> None:
    """Babbled hand positions (fixation points) and held-out targets, from above and the side."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for ax, (i, j, a, b) in zip(axes, ((0, 1, "x (m)", "y (m)"), (0, 2, "x (m)", "z (m)"))):
        if len(babbled_m):
            ax.scatter(babbled_m[:, i], babbled_m[:, j], c=np.arange(len(babbled_m)), s=6,
                       cmap="viridis", label="babbled hand (fixated)")
        if len(targets_m):
            ax.scatter(targets_m[:, i], targets_m[:, j], marker="x", c="r", s=20,
                       label="held-out targets")
        if j == 2 and table_z_m is not None:
            ax.axhline(table_z_m, color="saddlebrown", lw=1.0, label="table top")
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.suptitle(f"{ctx.label}: {len(babbled_m)} babbled hand positions (colour: order)")
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_workspace.png", dpi=90)
    plt.close(fig)
