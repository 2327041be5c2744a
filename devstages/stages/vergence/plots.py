"""The vergence stage's figure."""

from __future__ import annotations

import numpy as np


def plot_fixation(ctx, fix_px, settle, pursuit, settle_tolerance_px: float) -> None:
    """Each trial's fixation error against the settling tolerance, and the control steps to
    settle (plots/<label>_fixation.png)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    axes[0].bar(range(len(fix_px)), fix_px)
    axes[0].axhline(settle_tolerance_px, color="k", ls="--", lw=0.8)
    axes[0].set_xlabel("trial")
    axes[0].set_ylabel("fixation error (px)")
    axes[1].hist(settle, bins=20)
    axes[1].set_xlabel("control steps to settle")
    title = f"pursuit error {np.mean(pursuit):.2f} px" if pursuit else "no pursuit trials"
    fig.suptitle(f"{ctx.label}: {title}")
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_fixation.png", dpi=90)
    plt.close(fig)
