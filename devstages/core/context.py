"""The run context: everything a stage may touch during one attempt (see docs/ARCHITECTURE.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np


def stage_seed(run_seed: int, stage_index: int, attempt: int = 0) -> int:
    """A 32-bit seed that depends only on (run seed, stage position, attempt)."""
    return int(np.random.SeedSequence([run_seed, stage_index, attempt]).generate_state(1)[0])


class RunContext:
    """Handed to `Stage.__init__` and `Stage.run`; the scheduler updates it for each attempt."""

    def __init__(self, *, world_opener: Callable[[], Any], recorder, log_config,
                 products: dict[str, Any], out_dir: Path, progress, run_seed: int) -> None:
        self._world_opener = world_opener
        self._world = None
        self.recorder = recorder
        self.log_config = log_config
        self.products = products
        self.out_dir = Path(out_dir)
        self.plots_dir = self.out_dir / "plots"
        self._progress = progress
        self.run_seed = run_seed
        self.label = ""
        self.stage_name = ""
        self.stage_index = -1
        self.attempt = 0
        self.rng = np.random.default_rng(run_seed)
        self.provided: dict[str, Any] = {}
        self._gate: dict[str, Any] = {}
        self._topics: dict[str, Any] = {}
        self._last_image_ns: dict[str, int] = {}
        self._clock_ns = 0  # used when no world is open

    # -- set by the scheduler ---------------------------------------------------------------------
    def begin(self, label: str, stage_name: str, stage_index: int, attempt: int) -> None:
        self.label, self.stage_name = label, stage_name
        self.stage_index, self.attempt = stage_index, attempt
        self.rng = np.random.default_rng(stage_seed(self.run_seed, stage_index, attempt))

    def set_gate(self, gate: dict[str, Any]) -> None:
        self._gate = dict(gate)

    def set_topics(self, topics: dict[str, Any]) -> None:
        """The stage's declared signals (`Stage.topics`): signal -> fields, see
        devstages.topic_schema.message_schema."""
        self._topics = dict(topics)

    @property
    def gate(self) -> dict[str, Any]:
        """This stage's configured gate (metric -> bound with `.min`/`.max`), read-only: for
        plots and reports that draw the threshold the run is judged by."""
        return dict(self._gate)

    @property
    def world(self):
        """The simulated world, opened on first use (stages that need none never open it)."""
        if self._world is None:
            self._world = self._world_opener()
        return self._world

    @property
    def world_is_open(self) -> bool:
        return self._world is not None

    @property
    def time_ns(self) -> int:
        return self._world.time_ns if self._world is not None else self._clock_ns

    # -- for stages -------------------------------------------------------------------------------
    def provide(self, name: str, product: Any) -> None:
        """Hand a product to later stages (saved and attached when this stage passes)."""
        self.provided[name] = product

    def log(self, signal: str, message: dict) -> None:
        """A JSON message on /<label>/<signal> at the current simulated time. Its first message
        declares the topic's schema from the stage's `topics` table; a signal the table lacks
        gets an open schema (any object) and a warning on /run/log, so a stage written before
        stages declared their topics still runs (`check_stage` reports it)."""
        topic = f"/{self.label}/{signal}"
        if not self.recorder.declared(topic):
            from devstages.topic_schema import message_schema, undeclared_schema

            title = f"devstages.{self.stage_name}.{signal}"
            if signal in self._topics:
                self.recorder.declare(topic, message_schema(title, self._topics[signal]))
            else:
                self.recorder.declare(topic, undeclared_schema(title))
                self.recorder.log_line("warning", f"{self.label}: '{signal}' is not declared in "
                                       f"the stage's topics table: {topic} has an open schema",
                                       self.time_ns, name=self.label)
        self.recorder.write(topic, message, self.time_ns)

    def log_images(self, signal: str, images: dict[str, np.ndarray]) -> bool:
        """Eye images (foxglove.CompressedImage PNG, or RawImage with `log.image_format: raw`)
        in the eye's camera frame, at most `log.image_hz` per simulated second."""
        rate = self.log_config.image_hz
        if rate <= 0:
            return False
        key = f"/{self.label}/{signal}"
        now = self.time_ns
        last = self._last_image_ns.get(key)
        if last is not None and now - last < 1e9 / rate:
            return False
        self._last_image_ns[key] = now
        intrinsics = self._camera_intrinsics()
        for eye, image in images.items():
            frame = self._camera_frame(eye)
            self.recorder.image(f"{key}/{eye}", image, now, frame_id=frame)
            intr = intrinsics.get(eye)
            if intr is not None and (intr.height_px, intr.width_px) == image.shape[:2]:
                self.recorder.camera_calibration(
                    f"{key}/{eye}/calibration", now, frame, intr.width_px, intr.height_px,
                    intr.fx_px, intr.fy_px, intr.cx_px, intr.cy_px)
        return True

    def _camera_intrinsics(self) -> dict:
        """Eye -> the intrinsics the images are rendered with (the log's camera calibrations)."""
        from devstages.record.scene import rendered_intrinsics

        return rendered_intrinsics(self._world)

    def _camera_frame(self, eye: str) -> str:
        cameras = getattr(getattr(self._world, "robot", None), "cameras", None) or {}
        camera = cameras.get(eye)
        return getattr(camera, "link", None) or f"{eye}_eye"

    def log_beliefs(self, namespace: str, beliefs: list[dict]) -> None:
        """What the robot believes, drawn in the 3-D scene beside the truth: a foxglove.SceneUpdate
        on /<label>/beliefs/<namespace> replacing the namespace's earlier beliefs. Each belief is a
        dict: `id`, `position_m` (world, 3), optional `shape` (sphere|box|cylinder), `size_m`,
        `colour` (palette name or rgb 0-1), `label`. Skipped when `log.scene_hz` is 0."""
        if getattr(self.log_config, "scene_hz", 1.0) <= 0:
            return
        from devstages.record.scene import belief_entities, write_scene

        now = self.time_ns
        write_scene(self.recorder, f"/{self.label}/beliefs/{namespace}",
                    belief_entities(namespace, beliefs, now), now)

    def progress(self, k: int, n: int, **latest: float) -> None:
        """Trial k of n and the latest values of the gate metrics, for the terminal."""
        self._progress.trial(k, n, latest)

    def close(self) -> None:
        if self._world is not None:
            self._world.close()
            self._world = None
