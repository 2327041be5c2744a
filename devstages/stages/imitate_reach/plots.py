"""The imitate-reach stage's figure."""

from __future__ import annotations


def plot_goals(ctx, scores, params) -> None:
    """Paired decision times per demonstration (both predictors) and reach errors
    (plots/<label>_goals.png); `scores` is the RoundScores of the rounds."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rounds = scores.rounds
    if not rounds:
        return
    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    ax = axes[0]
    for i, r in enumerate(rounds):
        ax.plot([i, i], [r["frac_nearest"], r["frac_direction"]], color="0.8", lw=1, zorder=1)
        for name, marker, colour in (("nearest", "o", "tab:blue"),
                                     ("direction", "s", "tab:orange")):
            ax.scatter(i, r[f"frac_{name}"], marker=marker, zorder=2,
                       facecolors=colour if r[f"right_{name}"] else "none", edgecolors=colour,
                       label=name if i == 0 else None)
        if r["switch"]:
            ax.axvspan(i - 0.4, i + 0.4, color="0.93", zorder=0)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_ylim(0, 2.1)
    ax.set_xlabel("demonstration (grey: goal switch; hollow: wrong goal)")
    ax.set_ylabel("final decision / reach duration")
    ax.legend(loc="upper right", fontsize=8)
    errors = [100 * r["reach_error_m"] for r in rounds if r["reach_error_m"] is not None]
    axes[1].hist(errors, bins=15)
    axes[1].axvline(100 * params.success_tolerance_m, color="k", ls="--", lw=0.8)
    axes[1].set_xlabel("palm to pre-grasp point when the reach ended (cm)")
    fig.suptitle(f"{ctx.label}: acting predictor {params.predictor}, response {params.response}")
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_goals.png", dpi=90)
    plt.close(fig)
