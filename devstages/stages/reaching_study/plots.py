"""The study's figures: D5.2's Figures 2-5 re-drawn from measured movements, plus a summary."""

from __future__ import annotations

import numpy as np

from devstages.control.multimodal import CONTROLLERS

STYLE = {  # D5.2's Figure 2 line styles and Figure 3 colours
    "angular": {"color": "tab:blue", "linestyle": ":"},
    "cartesian": {"color": "tab:red", "linestyle": "-."},
    "multimodal": {"color": "tab:green", "linestyle": "--"},
    "rest": {"color": "black", "linestyle": (0, (6, 2, 1, 2, 1, 2))},
    "adaptive": {"color": "saddlebrown", "linestyle": "-"},
}


def draw_all(out, label, p, joint_names, traces, scores, grid, switch, go_traces=None) -> None:
    """Every figure into `out`: those of the grid, the switch and the GO signal when given."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    _fig2_hand_paths(plt, out, label, p, traces)
    _fig3_joints(plt, out, label, p, joint_names, traces)
    _summary(plt, out, label, p, traces, scores)
    if grid is not None:
        _fig4_isj_grid(plt, out, label, grid)
    if switch is not None:
        _fig5_switch(plt, out, label, p, joint_names, switch)
    if go_traces:
        _go_signal(plt, out, label, go_traces)


def _fig2_hand_paths(plt, out, label, p, traces) -> None:
    """Figure 2: hand paths, first movement per set, the five controllers."""
    sets = (p.centre_set, p.boundary_set)
    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    for col, s in enumerate(sets):
        views = ((0, 1, ("x forward (m)", "y left (m)")), (0, 2, ("x forward (m)", "z up (m)")))
        for row, (a, b, names) in enumerate(views):
            ax = axes[row, col]
            for c in CONTROLLERS:
                h = traces[(c, s)].hand_m
                ax.plot(h[:, a], h[:, b], label=c, linewidth=1.8, **STYLE[c])
            t = traces[(CONTROLLERS[0], s)]
            ax.plot(*t.hand_m[0, [a, b]], "ko", label="start")
            ax.plot(*t.targets_m[-1, [a, b]], "k*", markersize=12, label="target")
            ax.set_xlabel(names[0]); ax.set_ylabel(names[1]); ax.set_aspect("equal", "datalim")
            ax.set_title(f"{s} movement: {'top' if row == 0 else 'side'} view")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Figure 2: simulated hand paths of the five controllers (D5.2's line styles)")
    fig.tight_layout(); fig.savefig(out / f"{label}_fig2_hand_paths.png", dpi=90); plt.close(fig)


def _fig3_joints(plt, out, label, p, joint_names, traces) -> None:
    """Figure 3: joint angle, velocity, acceleration for the boundary movement."""
    tr0 = traces[(CONTROLLERS[0], p.boundary_set)]
    n = tr0.q_meas.shape[1]
    fig, axes = plt.subplots(n, 3, figsize=(12, 2.2 * n + 1), sharex=True, squeeze=False)
    for c in CONTROLLERS:
        tr = traces[(c, p.boundary_set)]
        t = np.arange(len(tr.q_meas)) * tr.dt_s
        qdd = np.gradient(tr.qd_meas, tr.dt_s, axis=0)
        for j in range(n):
            for k, y in enumerate((tr.q_meas[:, j], tr.qd_meas[:, j], qdd[:, j])):
                axes[j, k].plot(t, y, color=STYLE[c]["color"], label=c, linewidth=1.2)
    for j in range(n):
        axes[j, 0].set_ylabel(f"{joint_names[j]}")
    for k, title in enumerate(("angle (rad)", "velocity (rad/s)", "acceleration (rad/s^2)")):
        axes[0, k].set_title(title); axes[-1, k].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Figure 3: joints during the boundary movement of Figure 2 (simulated arm, "
                 "each until settled)\nblue angular, red Cartesian, green multimodal, black rest, "
                 "brown adaptive")
    fig.tight_layout(); fig.savefig(out / f"{label}_fig3_joints.png", dpi=90); plt.close(fig)


def _summary(plt, out, label, p, traces, scores) -> None:
    """The summary: raw ISJ, dimensionless jerk, path ratio, final error; per movement (dots)
    and median (bar), per controller and set."""
    sets = (p.centre_set, p.boundary_set)
    tr0 = traces[(CONTROLLERS[0], p.boundary_set)]
    panels = (("isj", "hand ISJ (m^2/s^5)", True), ("dimensionless_jerk",
              "dimensionless jerk ISJ T^5/D^2 (720: min jerk)", True),
              ("path_ratio", "hand path / start-to-target distance", False),
              ("final_error_mm", "final error (mm)", True))
    fig, axes = plt.subplots(1, 4, figsize=(18, 4.5))
    x = np.arange(len(CONTROLLERS))
    for ax, (fld, title, log) in zip(axes, panels):
        for k, s in enumerate(sets):
            vals = [np.array([getattr(r, fld) for r in scores[(c, s)]]) for c in CONTROLLERS]
            ax.bar(x + 0.4 * k, [np.median(v) for v in vals], 0.4, label=f"{s} (median)",
                   alpha=0.5)
            for i, v in enumerate(vals):
                jitter = np.linspace(-0.12, 0.12, v.size) if v.size > 1 else np.zeros(1)
                ax.plot(x[i] + 0.4 * k + jitter, v, ".", color="k", markersize=2)
        if log:
            ax.set_yscale("log")
        if fld == "dimensionless_jerk":
            ax.axhline(720.0, color="tab:gray", linestyle=":", label="minimum jerk")
        ax.set_title(title, fontsize=10)
        ax.set_xticks(x + 0.2, CONTROLLERS, rotation=20); ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.suptitle("Per controller and set: every movement (dots) and the median (bars), each "
                 f"movement until the hand settled (control step {1000 * tr0.dt_s:.1f} ms)")
    fig.tight_layout(); fig.savefig(out / f"{label}_summary.png", dpi=90); plt.close(fig)


def _fig4_isj_grid(plt, out, label, grid) -> None:
    """Figure 4: geometric-mean ISJ over kappa, one line per rest influence, adaptive diamonds."""
    cells = grid.cells()
    paths = np.median(grid.path_ratio, axis=2)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    palette = ["tab:green", "black", "tab:purple", "tab:olive", "tab:cyan", "tab:pink"]
    for k, ((lab, c, _), row, prow) in enumerate(zip(grid.rows, cells, paths)):
        style = (dict(marker="D", color="saddlebrown") if c == "adaptive"
                 else dict(marker="o", color=palette[k % len(palette)]))
        axes[0].plot(grid.kappas, row, label=lab, **style)
        axes[1].plot(grid.kappas, prow, label=lab, **style)
        j = int(np.nanargmin(row))
        axes[0].plot(grid.kappas[j], row[j], "o", markersize=14, markerfacecolor="none",
                     markeredgecolor=style["color"])
    axes[0].set_yscale("log")
    axes[0].set_ylabel(f"hand ISJ, geometric mean of {grid.isj.shape[2]} boundary "
                       "movements (m^2/s^5)")
    axes[0].set_title("Figure 4: ISJ over Cartesian and rest influence (circles: row minima)")
    axes[1].set_ylabel("median hand path / start-to-target distance")
    axes[1].set_title("the other side of the trade-off: hand path length")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("Cartesian influence kappa = W^x / (L^2 W^theta); A for adaptive")
        ax.grid(alpha=0.3, which="both"); ax.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(out / f"{label}_fig4_isj_grid.png", dpi=90); plt.close(fig)


def _fig5_switch(plt, out, label, p, joint_names, switch) -> None:
    """Figure 5: a target switch mid-reach, the hand path and the joint velocities."""
    tr, t1, t2 = switch
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    h = tr.hand_m
    spread = np.ptp(np.vstack([h, t1[None], t2[None]]), axis=0)
    a, b = np.argsort(spread)[::-1][:2]
    axn = "xyz"
    s = p.switch_step
    axes[0].plot(h[:s + 1, a], h[:s + 1, b], color="tab:gray", label="before the switch")
    axes[0].plot(h[s:, a], h[s:, b], color="saddlebrown", label="after the switch")
    axes[0].plot(t1[a], t1[b], "kx", markersize=10, label="first target")
    axes[0].plot(t2[a], t2[b], "k*", markersize=12, label="second target")
    axes[0].set_xlabel(f"{axn[a]} (m)"); axes[0].set_ylabel(f"{axn[b]} (m)")
    axes[0].set_aspect("equal", "datalim"); axes[0].legend(fontsize=8); axes[0].grid(alpha=0.3)
    axes[0].set_title(f"hand path ({p.switch_controller} controller)")
    t = np.arange(len(tr.qd_meas)) * tr.dt_s
    for j in range(tr.qd_meas.shape[1]):
        axes[1].plot(t, tr.qd_meas[:, j], label=joint_names[j])
    axes[1].axvline(s * tr.dt_s, color="k", linestyle=":", label="switch")
    axes[1].set_xlabel("time (s)"); axes[1].set_ylabel("joint velocity (rad/s)")
    axes[1].legend(fontsize=8); axes[1].grid(alpha=0.3)
    axes[1].set_title("joint velocities at the switch")
    fig.suptitle("Figure 5: a target switch mid-reach")
    fig.tight_layout(); fig.savefig(out / f"{label}_fig5_switch.png", dpi=90); plt.close(fig)


def _go_signal(plt, out, label, go_traces) -> None:
    """GO signal: hand speed and acceleration at onset with and without the ramp."""
    main, alt, ramps = go_traces
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for tr, ramp in ((main, ramps[0]), (alt, ramps[1])):
        lab = f"GO ramp {ramp} steps" if ramp else "no GO signal"
        t = np.arange(len(tr.hand_m)) * tr.dt_s
        v = np.gradient(tr.hand_m, tr.dt_s, axis=0)
        acc = np.gradient(v, tr.dt_s, axis=0)
        axes[0].plot(t, np.linalg.norm(v, axis=1), label=lab)
        axes[1].plot(t, np.linalg.norm(acc, axis=1), label=lab)
    axes[0].set_ylabel("hand speed (m/s)"); axes[1].set_ylabel("hand acceleration (m/s^2)")
    for ax in axes:
        ax.set_xlabel("time (s)"); ax.legend(); ax.grid(alpha=0.3)
    fig.suptitle("GO signal: the ramp removes the acceleration step at onset "
                 "(multimodal, first centre movement)")
    fig.tight_layout(); fig.savefig(out / f"{label}_go_signal.png", dpi=90); plt.close(fig)
