"""What a scene contains, as frozen dataclasses the config loader fills from YAML.

No pybullet here: stages import this module to know what a scene holds without pulling in the
simulator; the colours are `devstages.palette` (re-exported here under their old names).
"""

from __future__ import annotations

from dataclasses import dataclass

# the palette's names stay importable from here
from devstages.palette import (COLOURS, DEMONSTRATOR_HAND_COLOUR,  # noqa: F401
                               HAND_MARKER_COLOUR, OBJECT_COLOURS)
from devstages.param import param

SHAPES: tuple[str, ...] = ("sphere", "box", "cylinder")


@dataclass(frozen=True)
class ImageConfig:
    """Overrides of the eye cameras' image size and field of view (0 keeps the robot's value)."""

    width_px: int = param(0, min=0, max=1024, unit="px", help="image width (0: robot default)")
    height_px: int = param(0, min=0, max=1024, unit="px", help="image height (0: robot default)")
    fov_y_deg: float = param(0.0, min=0.0, max=170.0, unit="deg",
                             help="vertical field of view (0: robot default)")


@dataclass(frozen=True)
class ObjectConfig:
    """One scene object. Shape and colour are what a later imitation stage names."""

    name: str = param("ball", help="unique object name (used by experimenter and truth)")
    shape: str = param("sphere", choices=SHAPES, help="sphere (a 'fruit'), box or cylinder")
    colour: str = param("red", choices=tuple(COLOURS), help="named colour from COLOURS")
    size_m: float = param(0.04, min=0.005, max=0.5, unit="m",
                          help="sphere/cylinder diameter or box edge")
    height_m: float = param(0.0, min=0.0, max=0.5, unit="m",
                            help="box/cylinder height (0: same as size_m)")
    mass_kg: float = param(0.05, min=0.0, max=5.0, unit="kg", help="mass (ignored if kinematic)")
    lateral_friction: float = param(1.0, min=0.0, max=5.0, help="friction coefficient")
    position_m: tuple[float, ...] = param((0.3, 0.0, 0.0), unit="m",
                                          help="centre (x, y, z); z ignored when on_table")
    randomize_m: tuple[float, ...] = param((0.0, 0.0, 0.0), unit="m",
                                           help="uniform half-range per axis (seeded)")
    on_table: bool = param(True, help="rest on the table top (z from the table)")
    kinematic: bool = param(False, help="mass 0: floats where placed (e.g. a vergence target)")


@dataclass(frozen=True)
class OverviewCameraConfig:
    """A third-person camera for `devstages look` and visualisation (not a robot sensor)."""

    eye_m: tuple[float, ...] = param((0.55, -1.25, 1.30), unit="m", help="camera position")
    target_m: tuple[float, ...] = param((0.42, 0.0, 0.75), unit="m", help="point looked at")
    width_px: int = param(320, min=16, max=2048, unit="px", help="image width")
    height_px: int = param(240, min=16, max=2048, unit="px", help="image height")
    fov_y_deg: float = param(45.0, min=1.0, max=170.0, unit="deg", help="vertical field of view")


@dataclass(frozen=True)
class DemoStepConfig:
    """One step of a demonstrator script.

    action: `reach` (hand to position_m or above object), `pick` (reach object, close, lift),
    `carry` (move the held object to position_m), `place` (lower it on the table there and
    release), `rest` (back to the rest posture), `pause` (stay still duration_s).
    """

    action: str = param("rest", choices=("reach", "pick", "carry", "place", "rest", "pause"),
                        help="what the demonstrator does")
    object: str = param("", help="object name for pick")
    position_m: tuple[float, ...] = param((), unit="m", help="target point (x, y[, z])")
    duration_s: float = param(0.0, min=0.0, max=60.0, unit="s",
                              help="movement time (0: from distance, Fitts-like)")


@dataclass(frozen=True)
class DemonstratorConfig:
    """A human-like arm seated across the table, moving kinematically along scripted steps."""

    shoulder_m: tuple[float, ...] = param((0.85, 0.12, 0.85), unit="m",
                                          help="shoulder position (demonstrator faces -x)")
    rest_hand_m: tuple[float, ...] = param((0.65, 0.12, 0.72), unit="m",
                                           help="hand position at rest")
    peak_speed_m_s: float = param(0.5, min=0.01, max=5.0, unit="m/s",
                                  help="peak hand speed used to time movements")
    curvature: float = param(0.08, min=0.0, max=0.5,
                             help="path bulge as a fraction of the movement length")
    pause_s: float = param(0.3, min=0.0, max=10.0, unit="s", help="pause after each step")
    script: tuple[DemoStepConfig, ...] = param((), help="steps played at start (empty: none)")


@dataclass(frozen=True)
class ModelErrorConfig:
    """How the robot's own kinematic model differs from the simulated body it lives in.

    `world.chain(tip)`, `world.eye_poses()` and `world.camera_intrinsics(eye)` (what stages
    compute with) use the erred model; rendering, physics and `world.truth` use the true one.
    Every amount is the half-width of a uniform draw, made once per world from `seed`, so the
    robot is off by at most that much and a run is reproducible. The robot is never told the
    error: it has to learn (or tolerate) it from what it sees.
    """

    joint_origin_m: float = param(0.0, min=0.0, max=0.05, unit="m",
                                  help="offset of every joint origin, per axis, up to +-this")
    joint_origin_rad: float = param(0.0, min=0.0, max=0.1, unit="rad",
                                    help="rotation of every joint origin, per axis (roll, pitch, "
                                         "yaw), up to +-this")
    camera_focal_frac: float = param(0.0, min=0.0, max=0.3,
                                     help="relative error of each eye's focal length (fx, fy "
                                          "scaled together), up to +-this")
    camera_centre_px: float = param(0.0, min=0.0, max=50.0, unit="px",
                                    help="principal-point error of each eye, per axis, up to "
                                         "+-this")
    seed: int | None = param(None, min=0, max=2**32 - 1,
                             help="draw of the error (null: the run's seed)")


def _default_objects() -> tuple[ObjectConfig, ...]:
    return (
        ObjectConfig(name="red_ball", shape="sphere", colour="red", size_m=0.05,
                     position_m=(0.30, -0.12, 0.0)),
        ObjectConfig(name="green_block", shape="box", colour="green", size_m=0.04,
                     position_m=(0.38, 0.02, 0.0)),
        ObjectConfig(name="blue_cylinder", shape="cylinder", colour="blue", size_m=0.04,
                     height_m=0.06, position_m=(0.34, 0.15, 0.0)),
    )


@dataclass(frozen=True)
class SceneConfig:
    """The scene around the robot. `SceneConfig()` is a table scene for baltazar."""

    table: bool = param(True, help="put a table in front of the robot")
    table_top_z_m: float | None = param(None, unit="m", help="table top height (None: robot's)")
    table_near_edge_x_m: float | None = param(None, unit="m",
                                              help="x of the edge facing the robot (None: robot's)")
    table_depth_m: float = param(0.7, min=0.1, max=3.0, unit="m", help="table extent along x")
    table_width_m: float = param(1.0, min=0.1, max=3.0, unit="m", help="table extent along y")
    physics_hz: float = param(240.0, min=30.0, max=2000.0, unit="Hz", help="fixed physics rate")
    gravity_m_s2: float = param(9.81, min=0.0, max=20.0, unit="m/s^2", help="gravity magnitude")
    encoder_noise_rad: float = param(0.0, min=0.0, max=0.5, unit="rad",
                                     help="std of Gaussian noise on read joint positions")
    pixel_noise_std: float = param(0.0, min=0.0, max=100.0, unit="grey levels",
                                   help="std of Gaussian noise added to eye images")
    image: ImageConfig | None = param(None, help="eye-camera overrides (None: robot's)")
    model_error: ModelErrorConfig | None = param(
        None, help="the robot's own kinematic model is off by these amounts (None: exact)")
    objects: tuple[ObjectConfig, ...] = param(_default_objects(), help="scene objects")
    demonstrator: DemonstratorConfig | None = param(None, help="demonstrator across the table")
    overview_camera: OverviewCameraConfig = param(OverviewCameraConfig(),
                                                  help="third-person camera")


def scene_problems(scene: SceneConfig) -> list[tuple[tuple, str]]:
    """Problems the field types cannot express, as (key path under `scene`, message), so the
    loader reports them as bad input before a world is built."""
    problems: list[tuple[tuple, str]] = []
    seen: set[str] = set()
    for i, obj in enumerate(scene.objects):
        where = ("objects", i)
        if obj.name in seen:
            problems.append((where + ("name",), f"object name '{obj.name}' is used twice"))
        seen.add(obj.name)
        if len(obj.position_m) not in (2, 3):
            problems.append((where + ("position_m",), f"needs (x, y) or (x, y, z), got "
                             f"{len(obj.position_m)} values"))
        if len(obj.randomize_m) not in (1, 2, 3):
            problems.append((where + ("randomize_m",), f"needs 1 to 3 values, got "
                             f"{len(obj.randomize_m)}"))
    if scene.demonstrator is not None:
        for j, step in enumerate(scene.demonstrator.script):
            if step.object and step.object not in seen:
                problems.append((("demonstrator", "script", j, "object"),
                                 f"no scene object named '{step.object}'"))
    return problems
