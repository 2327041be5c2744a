"""Figure 8 (left) of D5.2: the near-space map in head coordinates and on the overview image."""

from __future__ import annotations

import math

import numpy as np

from devstages.perception.camera import Intrinsics, project


def overview_camera_pose(eye_m, target_m) -> np.ndarray:
    """World <- camera (OpenCV) of a look-at camera with z up (the overview camera)."""
    eye, target = np.asarray(eye_m, float), np.asarray(target_m, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose


def plot_map(ctx, final, arm_head_map, coverage, scores) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from devstages.palette import COLOURS

    world = ctx.world
    ctx.plots_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    cam = world.scene.overview_camera
    ax.imshow(world.render_overview())
    intr = Intrinsics.from_vertical_fov(cam.width_px, cam.height_px, cam.fov_y_deg)
    pose = overview_camera_pose(cam.eye_m, cam.target_m)
    for o in final:
        uv, depth = project(np.asarray(o.position_m), pose, intr)
        if depth[0] <= 0:
            continue
        ax.plot(*uv[0], marker="o", ms=14, mfc="none", mec="k" if o.reachable else "w", mew=1.5)
        ax.annotate(f"{o.id}: {o.colour} {o.shape}", uv[0] + (8, -8), fontsize=7, color="k",
                    bbox=dict(fc="w", alpha=0.6, lw=0))
    ax.set_title("mapped objects on the overview (black ring: reachable)", fontsize=9)
    ax.axis("off")

    ax = axes[1]
    if arm_head_map.samples:
        h = arm_head_map.head_coords
        ax.scatter(np.degrees(h[:, 0]), np.degrees(h[:, 1]), s=4, c="0.75",
                   label="babbled hand (arm-head map)")
    for o in final:
        az, el, verg = (math.degrees(v) for v in o.head_coords)
        rgb = np.array(COLOURS.get(o.colour, (128, 128, 128))) / 255.0
        ax.scatter([az], [el], s=40 + 25 * verg, color=rgb, edgecolors="k" if o.reachable
                   else "none", linewidths=1.5, zorder=3)
        ax.annotate(f"{o.id} ({verg:.1f} deg)", (az, el), (4, 4), textcoords="offset points",
                    fontsize=7)
    ax.set_xlabel("azimuth (deg, + left)")
    ax.set_ylabel("elevation (deg)")
    ax.invert_xaxis()
    ax.legend(fontsize=7, loc="best")
    ax.set_title("near-space map in head coordinates (size: vergence)", fontsize=9)
    n = sum(s["true"] for s in scores)
    tp = sum(s["tp"] for s in scores)
    fig.suptitle(f"{ctx.label}: configured scene, {len(final)} objects mapped; "
                 f"randomized scenes: {tp}/{n} objects found", fontsize=10)
    fig.tight_layout()
    fig.savefig(ctx.plots_dir / f"{ctx.label}_map.png", dpi=90)
    plt.close(fig)
