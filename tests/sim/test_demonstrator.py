"""The demonstrator's scripted motions: human-like timing, picks and places objects."""

from pathlib import Path

import numpy as np

from devstages.sim.demonstrator import min_jerk
from devstages.sim.scene_config import (DemonstratorConfig, DemoStepConfig, ImageConfig,
                                        ObjectConfig, SceneConfig)
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"
OBJECTS = (ObjectConfig(name="red_ball", position_m=(0.45, 0.10, 0.0)),
           ObjectConfig(name="blue_block", shape="box", colour="blue", position_m=(0.5, -0.1, 0)))


def _scene(script=()):
    return SceneConfig(image=ImageConfig(width_px=64, height_px=48), objects=OBJECTS,
                       demonstrator=DemonstratorConfig(script=tuple(script)))


def test_min_jerk_profile():
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0 and min_jerk(0.5) == 0.5
    speeds = np.diff([min_jerk(t) for t in np.linspace(0, 1, 101)])
    assert np.argmax(speeds) in (49, 50)  # bell-shaped, peak in the middle


def test_pick_and_place_moves_the_object_with_bell_shaped_speed():
    script = [DemoStepConfig(action="pick", object="red_ball"),
              DemoStepConfig(action="place", position_m=(0.55, 0.2)),
              DemoStepConfig(action="rest")]
    with World.open(_scene(script), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        assert demo.busy
        hand, speeds = [], []
        while demo.busy and world.time_s < 20:
            world.step(4)
            hand.append(world.truth.demonstrator_hand_position())
        hand = np.array(hand)
        speeds = np.linalg.norm(np.diff(hand, axis=0), axis=1) / (4 * world.dt_s)
        assert not demo.busy and world.time_s < 15
        ball = world.truth.object_position("red_ball")
        assert np.allclose(ball[:2], (0.55, 0.2), atol=0.01)
        assert abs(ball[2] - (world.table.top_z_m + 0.02)) < 0.005  # resting on the table
        assert np.allclose(hand[-1], world.scene.demonstrator.rest_hand_m, atol=0.01)
        assert speeds.max() < 0.55  # peak speed as configured (0.5 m/s)
        assert np.mean(speeds < 1e-6) > 0.15  # pauses between movements
        world.step(120)
        assert np.allclose(world.truth.object_position("red_ball"), ball, atol=1e-3)


def test_random_script_is_seeded_and_replayable():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        a = demo.random_script(np.random.default_rng(4), n_moves=2)
        b = demo.random_script(np.random.default_rng(4), n_moves=2)
        assert a == b and [s.action for s in a] == ["pick", "place", "pick", "place", "rest"]
        demo.play(a)
        while demo.busy and world.time_s < 30:
            world.step(24)
        assert not demo.busy
        for name in world.experimenter.object_names():
            pos = world.truth.object_position(name)
            assert world.table.contains_xy(pos[0], pos[1])
        assert "demonstrator/demo_hand" in world.link_poses()


def _reach_trace(world, obj, **options):
    demo = world.demonstrator
    demo.reach_for(obj, **options)
    hand = []
    while demo.busy and world.time_s < 20:
        world.step(2)
        hand.append(world.truth.demonstrator_hand_position())
    return np.array(hand)


def test_goal_reach_switch_keeps_the_velocity_continuous_and_ends_at_the_second_goal():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        hand = _reach_trace(world, "red_ball", switch_to="blue_block", switch_at_frac=0.4)
        velocity = np.diff(hand, axis=0) / (2 * world.dt_s)
        jumps = np.linalg.norm(np.diff(velocity, axis=0), axis=1)
        assert jumps.max() < 0.1 * np.linalg.norm(velocity, axis=1).max()  # no velocity step
        blue = world.truth.object_position("blue_block")
        assert np.linalg.norm(hand[-1] - (blue + [0, 0, 0.08])) < 0.01  # above the new goal
        events = [(e["event"], e["goal"]) for e in world.demonstrator.timeline]
        assert events[:3] == [("move_start", "red_ball"), ("switch", "blue_block"),
                              ("move_end", "blue_block")]
        red = world.truth.object_position("red_ball")
        # it had headed for the red ball first: closer to it than a straight path would be
        closest_red = np.min(np.linalg.norm(hand[:, :2] - red[:2], axis=1))
        assert closest_red < np.linalg.norm(hand[0, :2] - red[:2]) - 0.05


def test_goal_reach_bows_sideways_and_runs_at_its_speed():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        straight = _reach_trace(world, "red_ball", lateral_curvature=0.0, peak_speed_m_s=0.3)
        world.demonstrator.reset()
        world.step(2)
        bowed = _reach_trace(world, "red_ball", lateral_curvature=0.15, peak_speed_m_s=0.6)
        start, end = straight[0, :2], straight[-1, :2]
        axis = (end - start) / np.linalg.norm(end - start)
        normal = np.array([-axis[1], axis[0]])
        off = lambda path: np.max(np.abs((path[:, :2] - start) @ normal))  # noqa: E731
        assert off(straight) < 0.005 and off(bowed) > 0.03
        assert len(bowed) < 0.7 * len(straight)  # twice as fast: about half the time


def test_wait_for_robot_waits_until_the_robot_arm_moved_and_stopped():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        demo.wait_for_robot(still_s=0.3, timeout_s=10.0, reaction_s=0.0)
        world.step(240)
        assert demo.busy and demo.waiting_for_robot  # the robot has not taken its turn
        q = world.read_joints("arm")
        world.command_joints("arm", q + 0.3)
        world.step(240)
        assert demo.busy or world.time_s > 1.9
        world.step(240)
        assert not demo.busy  # it moved, then stayed still for 0.3 s
        assert world.time_s < 4.0


def test_can_reach_tells_near_from_far():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        assert demo.can_reach((0.45, 0.1, 0.73))
        assert not demo.can_reach((0.05, 0.1, 0.73))  # across the whole table


def test_the_demonstrator_is_away_until_it_has_something_to_show():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        assert not demo.present
        assert np.linalg.norm(world.truth.demonstrator_hand_position()) > 10.0  # out of view
        demo.play([{"action": "pause", "duration_s": 0.1}])
        world.step(2)
        assert demo.present
        assert np.allclose(world.truth.demonstrator_hand_position(),
                           world.scene.demonstrator.rest_hand_m, atol=0.01)
        world.reset(0)
        assert not demo.present


def test_occlusion_from_the_eye_render_equals_its_own_renders():
    """truth.demonstrator_occlusion takes the body ids of the demonstrator-covered view from the
    eye render of the same state (one render fewer per eye and frame): the fractions must be
    what separate segmentation renders give, and a stale eye render must not be used."""
    script = [DemoStepConfig(action="pick", object="red_ball"),
              DemoStepConfig(action="place", position_m=(0.5, -0.1)),
              DemoStepConfig(action="rest")]
    with World.open(_scene(script), BALTAZAR, seed=0) as world:
        truth = world.truth
        truth.demonstrator_occlusion()  # the first query asks eye renders for their body ids
        covered = 0
        while world.demonstrator.busy and world.time_s < 20:
            world.step(24)
            world.render_eyes()
            for eye in world.eyes:  # this state's eye render is the one used
                ids = truth._segmentation_with_demonstrator(eye, truth.camera_intrinsics(eye))
                assert ids is truth._eye_segmentation[eye][1]
            reused = truth.demonstrator_occlusion()
            truth._eye_segmentation.clear()
            rendered = truth.demonstrator_occlusion()
            assert reused == rendered
            covered += any(v > 0 for v in rendered.values())
        assert covered > 0  # the hand did pass in front of an object
        world.render_eyes()
        body = world._objects["blue_block"]
        pos, orn = world._client.getBasePositionAndOrientation(body)
        world._client.resetBasePositionAndOrientation(body, [pos[0] + 0.05, pos[1], pos[2]], orn)
        for eye in world.eyes:  # the scene has moved since: a fresh render
            ids = truth._segmentation_with_demonstrator(eye, truth.camera_intrinsics(eye))
            assert ids is not truth._eye_segmentation[eye][1]
