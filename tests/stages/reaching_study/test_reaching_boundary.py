"""The study's boundary movements are ones the HOAP-2 arm can make with self-collision on.

D5.2's boundary experiment (section 2.4) is about the joint limits: its targets are the hand
positions of postures near them. A target posture that puts the arm inside its torso or head
cannot be reached (the simulated body blocks it), and the study would then measure the
collision, not the controllers. These tests open the shipped study's world and draw its boundary
set the way the stage draws it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from devstages.config.loader import load_config
from devstages.control.fast_chain import CachedChain
from devstages.control.multimodal import MultimodalReacher, ReachingGains
from devstages.sim.world import World
from devstages.stages.reaching_study.experiment import (draw_movements, draw_sets, execute,
                                                        fractions, free_of_self_contact,
                                                        score_trace)

CONFIG = Path(__file__).resolve().parents[3] / "configs" / "reaching_study.yaml"
DRAW_SEEDS = (11, 12)
HOLD_STEPS = 48          # 0.2 s of physics with the servos holding the posture
HELD_RAD = 0.005         # a posture the body allows stays put ...
PUSHED_RAD = 0.02        # ... one inside the body is pushed out by more than this
NEAR_LIMIT = 0.15        # the D5.2 boundary: within this fraction of a joint's range of a limit
# behind the neck, across the body: the target ranges the study once used
INSIDE_THE_BODY = dict(target_low=(0.88, 0.1, 0.3, 0.85), target_high=(0.97, 0.35, 0.8, 0.97))


@pytest.fixture(scope="module")
def study():
    cfg = load_config(CONFIG)
    params = next(s.params for s in cfg.stages if s.stage == "reaching_study")
    world = World.open(cfg.scene, cfg.robot_dir, cfg.seed)
    chain = CachedChain(world.chain("hand"))
    sets, _ = draw_sets(world, chain, params, DRAW_SEEDS)
    yield params, world, chain, sets[params.boundary_set]
    world.close()


def _drift_rad(world, q) -> float:
    """How far the simulated arm moves from posture q while its servos hold it there."""
    world.set_joints("arm", q)
    world.step(HOLD_STEPS)
    return float(np.max(np.abs(world.truth.joint_state()["arm"] - q)))


def test_every_boundary_target_is_near_the_joint_limits_and_held_by_the_body(study):
    params, world, chain, boundary = study
    lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
    assert len(boundary) == len(DRAW_SEEDS) * next(
        s.movements for s in params.movement_sets if s.name == params.boundary_set)
    for start, target, posture in boundary:
        np.testing.assert_allclose(chain.position(posture), target, atol=1e-9)
        depth = np.minimum(posture - lower, upper - posture) / (upper - lower)
        assert np.sum(depth <= NEAR_LIMIT) >= 2, posture      # at the workspace boundary
        assert world.experimenter.self_clearance_m("arm", posture) >= 0.0
        assert _drift_rad(world, posture) < HELD_RAD, posture  # the body takes it: no push
        assert _drift_rad(world, start) < HELD_RAD, start


def test_postures_inside_the_body_are_pushed_out_and_never_drawn(study):
    params, world, chain, _ = study
    mset = next(s for s in params.movement_sets if s.name == params.boundary_set)
    inside = dataclasses.replace(mset, movements=2, **INSIDE_THE_BODY)
    lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
    rng = np.random.default_rng(0)
    lo, hi = (fractions(v, lower.size, "x") for v in INSIDE_THE_BODY.values())
    posture = lower + rng.uniform(lo, hi) * (upper - lower)
    assert world.experimenter.self_clearance_m("arm", posture) < -0.005
    assert _drift_rad(world, posture) > PUSHED_RAD   # the simulated body does block it
    with pytest.raises(ValueError, match="clear of the robot"):
        draw_movements(chain, inside, np.random.default_rng(1),
                       body_allows=free_of_self_contact(world, 0.0))


def test_an_adaptive_reach_to_a_boundary_target_ends_within_the_claim_threshold(study):
    params, world, chain, boundary = study
    lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
    rest = lower + fractions(params.rest_posture_fraction, lower.size, "rest") * (upper - lower)
    gains = ReachingGains(controller="adaptive", alpha=params.alpha, beta=params.beta,
                          cartesian_influence=params.cartesian_influence,
                          go_ramp_steps=params.go_ramp_steps)
    # the target nearest the head and the torso: the hardest to get to
    start, target, _ = max(boundary, key=lambda m: m.target_m[1])
    reacher = MultimodalReacher(chain, gains, levers_m=params.levers_m, rest_posture_rad=rest,
                                rng=np.random.default_rng(1000))
    n_phys = max(1, int(round(params.control_period_s / world.dt_s)))
    trace = execute(world, reacher, start, target, params, n_phys)
    score = score_trace(trace, lower, upper, params)
    assert not trace.capped
    assert score.final_error_mm <= params.reach_error_mm
    assert score.distance_m >= 0.1   # a real movement, from in front to behind the head
