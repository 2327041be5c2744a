"""Figure 9 (right) redrawn: the key frames of one demonstration as a strip, the relations
written under each, and a timeline of where the true task states and the occlusions were."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np


def _relations_text(point: dict, viewer: str) -> str:
    lines = []
    for subject, relation, *objects in point["relations"][viewer]:
        if relation == "left of":
            lines.append(f"{subject} left of {objects[0]}")
        elif relation == "between":
            lines.append(f"{subject} between {objects[0]} & {objects[1]}")
    if point["step"] == "absolute":
        for name, where in point["absolute_m"].items():
            x, y = where["robot"]
            lines.append(f"ABSOLUTE: {name} to ({x:.2f}, {y:.2f}) m")
    return "\n".join(textwrap.fill(s, 30) for s in lines) or "(all level)"


def plot_strip(path: Path, key_images: list, description: dict, states, seen, truth, score, *,
               dt_s: float, title: str) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = description["task_points"]
    n = max(len(points), 1)
    fig = plt.figure(figsize=(2.6 * n + 0.5, 7.2))
    grid = fig.add_gridspec(3, n, height_ratios=[1.0, 1.25, 0.55])
    for k, point in enumerate(points):
        ax = fig.add_subplot(grid[0, k])
        if k < len(key_images):
            ax.imshow(key_images[k])
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{k}: {point['step']}, frame {point['frame']}", fontsize=8)
        text_ax = fig.add_subplot(grid[1, k])
        text_ax.axis("off")
        text_ax.text(0.0, 1.0, "demonstrator's view:\n" + _relations_text(point, "demonstrator")
                     + "\n\nrobot's view:\n" + _relations_text(point, "robot"),
                     va="top", fontsize=6.5, family="monospace")
    ax = fig.add_subplot(grid[2, :])
    frames = np.arange(len(truth))
    occluded = [any(v > 0.02 for v in f.occlusion.values()) for f in truth]
    ax.fill_between(frames, 0, np.array(occluded, float) * 0.4, step="mid", color="tab:red",
                    alpha=0.5, label="demonstrator covers an object (truth)")
    for s in states:
        ax.axvspan(s.first - 0.5, s.last + 0.5, ymin=0.5, ymax=1.0,
                   color="tab:green" if s.required else "tab:olive", alpha=0.4)
    marked = [k for k, f in enumerate(seen) if f.key_point is not None]
    for k in marked:
        ax.axvline(k, color="k", lw=1.2)
    ax.set_xlim(-1, len(truth))
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    ax.set_xlabel(f"frame ({dt_s * 1000:.0f} ms each); green: true task states, black: key "
                  f"frames marked online")
    ax.legend(loc="lower right", fontsize=7)
    prec = score.true_positives / max(score.true_positives + score.false_positives, 1)
    rec = score.true_positives / max(score.required_states, 1)
    fig.suptitle(f"{title}: {len(truth)} frames, key-frame precision {prec:.2f}, recall "
                 f"{rec:.2f}, {score.occluded_frames} occluded frames", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
