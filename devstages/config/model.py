"""The frozen, resolved run configuration that the scheduler runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from devstages.param import param


@dataclass(frozen=True)
class LogConfig:
    """What the MCAP log records and how often (rates in simulated time)."""

    image_hz: float = param(2.0, min=0.0, unit="Hz",
                            help="eye images per simulated second (0: no images)")
    state_hz: float = param(20.0, min=0.0, unit="Hz",
                            help="robot joint state samples per simulated second")
    tf_hz: float = param(5.0, min=0.0, unit="Hz",
                         help="link poses (foxglove.FrameTransforms) per simulated second")
    flush_s: float = param(2.0, min=0.1, unit="s",
                           help="wall time between flushes, so a killed run keeps its log")
    chunk_kib: int = param(1024, min=16, max=65536, unit="KiB", help="MCAP chunk size")
    compression: str = param("zstd", choices=("zstd", "lz4", "none"),
                             help="MCAP chunk compression")
    image_format: str = param("png", choices=("png", "raw"),
                              help="eye images as foxglove.CompressedImage PNG (lossless) or "
                                   "foxglove.RawImage rgb8")
    scene_hz: float = param(1.0, min=0.0, unit="Hz",
                            help="3-D scene snapshots (foxglove.SceneUpdate: robot, table, "
                                 "objects) per simulated second (0: none)")


@dataclass(frozen=True)
class GateBound:
    """One gate condition on a metric: value >= min and/or value <= max."""

    min: float | None = param(None, help="the metric must be at least this")
    max: float | None = param(None, help="the metric must be at most this")

    def holds(self, value: float) -> bool:
        if value != value:  # NaN: a failed measurement never passes
            return False
        if self.min is not None and value < self.min:
            return False
        if self.max is not None and value > self.max:
            return False
        return True

    def describe(self) -> str:
        parts = []
        if self.min is not None:
            parts.append(f">= {self.min:g}")
        if self.max is not None:
            parts.append(f"<= {self.max:g}")
        return " and ".join(parts)


@dataclass(frozen=True)
class StageEntry:
    stage: str  # registered stage name
    label: str  # unique in the curriculum; topics and products are named by it
    params: Any  # the stage's frozen Params instance
    gate: dict[str, GateBound]
    max_attempts: int


@dataclass(frozen=True)
class RunConfig:
    name: str
    seed: int
    robot: str
    robot_dir: Path
    scene: Any  # devstages.sim.scene_config.SceneConfig
    log: LogConfig
    stages: tuple[StageEntry, ...]
    source: Path
    robot_sha256: str = ""  # of robot.yaml and the URDF: what "the same robot" means for resume
    stage_table: dict = field(default_factory=dict, compare=False, repr=False)
    # things a run may do but a user would not expect (file: key path: why), shown by
    # validate and run and kept in summary.json
    warnings: tuple[str, ...] = field(default=(), compare=False)

    def plain(self) -> dict:
        """The resolved config as plain data, every default filled in (written as config.yaml)."""
        from devstages.config.dataclass_io import to_plain

        return {
            "name": self.name,
            "seed": self.seed,
            "robot": self.robot,
            "scene": to_plain(self.scene),
            "log": to_plain(self.log),
            "stages": [
                {
                    "stage": s.stage,
                    "name": s.label,
                    "params": to_plain(s.params),
                    "gate": {m: {k: v for k, v in to_plain(b).items() if v is not None}
                             for m, b in s.gate.items()},
                    "max_attempts": s.max_attempts,
                }
                for s in self.stages
            ],
        }
