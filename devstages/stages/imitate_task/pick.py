"""Pick and place for `imitate_task`: find the object with the eyes, grasp it (arm-head map to
the vicinity, Broyden visual servoing, reflex grasp: contact and friction), feel whether it is
held, try again if not, and put it down where the plan says (`control.place`).

Where the robot believes an object is: `Perceived.position_m`, the fixation point corrected by
what babbling taught (the near-space map's estimate, ~1 cm under realistic sensing). The
arm-head map's own estimate (`target_m`) is as good only inside the map's coverage: on the far
side of the robot's table (x > 0.30 m on baltazar) it stays where the babbled postures end.

A pick that the touch sensors say did not hold (both jaws must press) is let go and tried again
from a fresh look (`pick_retries`): the infant's "restart the grasp". A reach that ends at the
grasp point with nothing felt closes the hand there too (`close_at_reach`). A touch that comes
while the palm (own arm model) is still more than `early_touch_m` from the grasp point is not the
object between the jaws: the hand does not close on it (it would squeeze a neighbour, or fling
the object), backs out and looks again; if the object has not moved, something else is in the
way and the pick gives up (the step's repair moves the others first). Early touches with a
neighbour the robot believes inside the object's keep-out name it; the step moves it aside
(`make_room`) and plans again. The servo's refined image Jacobian is remembered
only after a grasp that held, so one that went wrong (a neighbour touched, the table scraped)
does not mislead the next servo near there.
"""

from __future__ import annotations

import collections

import numpy as np

from devstages.control.multimodal import ReachingGains
from devstages.control.place import PlaceParams, held_offset, place_held
from devstages.imitation.placement import nearest_clear_cell
from devstages.stages.imitate_task.topics import loggable_pick


class DeferredMemory:
    """The servo's Jacobian memory with its `store` held back until `commit` (after a grasp the
    touch sensors say holds): a servo that ended on a neighbour or on the table refined a
    Jacobian for a movement that went wrong."""

    def __init__(self, memory) -> None:
        self.memory = memory
        self.pending: list[tuple] = []

    def __len__(self) -> int:
        return len(self.memory)

    def recall(self, key):
        return self.memory.recall(key)

    def store(self, key, jacobian) -> None:
        self.pending.append((np.array(key, float), np.array(jacobian, float)))

    def commit(self) -> None:
        for key, jac in self.pending:
            self.memory.store(key, jac)
        self.pending = []

    def discard(self) -> None:
        self.pending = []


def believed_position(seen) -> np.ndarray:
    """The robot's best 3-D estimate of a perceived object (own arm frame)."""
    return np.asarray(seen.position_m if seen.position_m is not None else seen.target_m, float)


class Picker:
    """Picks an object up and puts it down with the bench's eyes, arm and hand (`bench`), the
    visual `servo` and its Jacobian `memory` (a `DeferredMemory`); `reach` (`ReachableRegion`)
    says whether an object is worth a pick, `keep_out` (`KeepOut`) which neighbours stand in
    the hand's way, `scorer` (`TaskScorer`) the truth each pick logs as its diagnosis."""

    def __init__(self, params, bench, servo, memory, reach, keep_out, scorer) -> None:
        self.params, self.bench, self.servo, self.memory = params, bench, servo, memory
        self.reach, self.keep_out, self.scorer = reach, keep_out, scorer
        self.grasp_gains = bench.gains
        self.transport_gains = ReachingGains(
            controller="multimodal", alpha=min(1.0, params.vite_alpha * params.transport_speed),
            beta=min(1.0, params.vite_beta * params.transport_speed),
            cartesian_influence=params.cartesian_influence)

    def pick_and_place(self, ctx, scene: dict, scene_name, colour, seen, goal_xy, others_m=None,
                       made_room_for: str | None = None) -> dict:
        """Grasp by visual servoing and reflex, carry, put down at goal_xy (own frame);
        `scene`: the task's objects (the truth diagnosis logs the neighbours); `made_room_for`:
        the object this move clears the way to (logged)."""
        p, world, bench = self.params, ctx.world, self.bench
        out = {"object": scene_name, "found": False, "touched": False, "held": False,
               "feels_held": False, "goal_xy": [float(v) for v in goal_xy],
               "phases": {"before": self.scorer.measure_object(world, scene_name, scene)}}
        if made_room_for is not None:
            out["made_room_for"] = made_room_for
        fresh, offset = self.pick(ctx, scene, scene_name, colour, seen, out, others_m)
        if fresh is not None:
            out["feels_held"] = True
            out["held"] = self.scorer.score_held(world, scene_name)
            out["phases"]["lifted"] = self.scorer.measure_object(world, scene_name, scene)
            bench.gains = self.transport_gains
            where = believed_position(fresh)
            goal = np.array([goal_xy[0], goal_xy[1], where[2]])
            placed = place_held(
                ctx, bench, goal, offset,
                PlaceParams(carry_up_m=p.carry_up_m, retract_m=p.retract_m),
                measure=lambda phase: out["phases"].__setitem__(
                    phase, self.scorer.measure_object(world, scene_name, scene)))
            out["solve_error_m"] = placed["solve_error_m"]
        world.command_joints("hand", world.groups["hand"].lower_rad)
        bench.gains = self.transport_gains
        bench.reach(ctx, np.array(p.arm_rest_rad))
        bench.gains = self.grasp_gains
        bench._step(world, int(round(p.settle_s / world.dt_s)))
        out["stays"] = self.scorer.score_resting(world, scene_name)
        out["phases"]["settled"] = self.scorer.measure_object(world, scene_name, scene)
        ctx.log("pick", loggable_pick(out))
        return out

    def make_room(self, ctx, scene: dict, colours: dict, seen: dict, stuck: str,
                  blocker: str) -> dict | None:
        """Move the neighbour the hand kept touching on its way in to `stuck` to the nearest
        cell of the region clear of every other object (the roomiest keep-out), so that the
        next plan can pick `stuck`; the relations are the next plan's business. `seen`: a
        fresh look at the objects. The pick and place, or None when the robot does not see
        them both or no cell is clear."""
        if stuck not in seen or blocker not in seen:
            return None
        own = {n: believed_position(s)[:2] for n, s in seen.items()}
        best = nearest_clear_cell(own, blocker, self.reach.region, self.keep_out.rule_sets[0])
        if best is None:
            return None
        others_m = {n: believed_position(v) for n, v in seen.items() if n != blocker}
        return self.pick_and_place(ctx, scene, scene[blocker], colours[blocker], seen[blocker],
                                   best, others_m, made_room_for=stuck)

    def pick(self, ctx, scene: dict, scene_name, colour, seen, out, others_m=None
             ) -> tuple[object | None, np.ndarray | None]:
        """Grasp until the touch says held (or the retries run out); (perceived, held offset in
        the palm's frame) when held, else (None, None). `others_m`: name -> where the robot
        believes each other object is; early touches with one inside the object's keep-out
        (twice or more) name it in out["blocked_by"]."""
        others_m = others_m or {}
        out["attempts"] = []
        for _ in range(1 + self.params.pick_retries):
            fresh = self._look_again(ctx, colour, seen, out)
            if fresh is None:
                break
            seen = fresh
            where = believed_position(fresh)
            servo, record = self._servo_to(ctx, fresh, where, scene_name, scene)
            out["attempts"].append(record)
            reached = self._closes_untouched(ctx.world, servo, record, where)
            if servo["touched"] or reached:
                out["touched"] = out.get("touched", False) or bool(servo["touched"])
                if servo["touched"] and self._touched_early(ctx, record, where, others_m):
                    continue
                offset = self._close_and_feel(ctx, servo, record, where)
                if offset is not None:
                    return fresh, offset
            self.memory.discard()
            self._let_go(ctx)
            record["after_let_go"] = self.scorer.measure_object(ctx.world, scene_name, scene)
        blocker = _blamed(out["attempts"])
        if blocker is not None:
            out["blocked_by"] = blocker
        return None, None

    def _look_again(self, ctx, colour, seen, out):
        """Foveate the object again from where the eyes last saw it: the servo needs the head
        where it is fixating the object now (a head sent back to an old reading is off by the
        encoder noise), and a failed grasp may have pushed it. None when the eyes do not find
        it, when it did not move after an early touch with a neighbour by the hand (in the
        way), or when it is out of reach."""
        fresh = self.bench.perceive(ctx, colour, neck=seen.neck_rad, eyes=seen.eyes_rad)
        if fresh is None:
            return None
        where = believed_position(fresh)
        last = out["attempts"][-1] if out["attempts"] else {}
        if last.get("early") and last.get("neighbour_near") and np.linalg.norm(
                where[:2] - believed_position(seen)[:2]) < self.params.early_touch_m / 2:
            out["blocked"] = True  # it did not move, a neighbour is by the hand: in the way
            return None
        if not self.reach.reachable(where):  # fallen off, or pushed out of the robot's reach
            out["out_of_reach"] = True
            out["believed_m"] = [float(v) for v in where]  # (why: its own estimate)
            return None
        out["found"] = True
        return fresh

    def _servo_to(self, ctx, fresh, where, scene_name, scene: dict) -> tuple[dict, dict]:
        """Hand open, over the via point in free space at the transport's pace, then down to
        the pre-grasp point beside the objects at the grasp's, and the visual servo on: the
        servo's answer and the attempt's record (with the truth at the touch)."""
        world, bench = ctx.world, self.bench
        world.command_joints("hand", world.groups["hand"].lower_rad)
        _, pre, via, _ = bench.grasp_plan(where)
        bench.gains = self.transport_gains
        bench.reach(ctx, bench.family.posture(via))
        bench.gains = self.grasp_gains
        bench.reach(ctx, bench.family.posture(pre))
        servo = self.servo.run(ctx, 0, fresh, pre)
        record = {k: servo.get(k) for k in ("touched", "aligned", "touched_by",
                                            "final_alignment_px", "servo_steps")}
        record["at_touch"] = self.scorer.measure_touch(world, scene_name, scene)
        return servo, record

    def _closes_untouched(self, world, servo, record, where) -> bool:
        """With close_at_reach, a reach that ended at the grasp point with nothing felt (a ball
        between the open jaws, under the palm's pad) closes there all the same."""
        p = self.params
        if servo["touched"] or not servo.get("aligned") or not p.close_at_reach:
            return False
        record["short_m"] = self._short_of_grasp_m(world, where)
        reached = record["closed_untouched"] = record["short_m"] <= p.early_touch_m
        return reached

    def _touched_early(self, ctx, record, where, others_m: dict) -> bool:
        """A touch with the palm still more than early_touch_m short of the grasp point: a
        neighbour or the edge of the object itself, not the object between the jaws; closing
        there squeezes whatever it is. Backs out (the servo's Jacobian forgotten) to look again
        (did it move?); blamed on a neighbour when one lies nearer the palm than the object."""
        world = ctx.world
        palm = self.bench.hand_chain.position(world.read_joints("arm"))
        record["short_m"] = self._short_of_grasp_m(world, where)
        if record["short_m"] <= self.params.early_touch_m:
            return False
        mine = np.linalg.norm(where[:2] - palm[:2])
        record["neighbour_near"] = any(np.linalg.norm(np.asarray(o, float)[:2] - palm[:2]) < mine
                                       for o in others_m.values())
        record["in_way"] = self.keep_out.in_way(where, palm, others_m)
        record["early"] = True
        self.memory.discard()
        self._let_go(ctx)
        return True

    def _close_and_feel(self, ctx, servo, record, where) -> np.ndarray | None:
        """The reflex grasp (close, lift, hold): the held object's offset in the palm's frame
        when both jaws feel it (and the servo's Jacobian remembered), else None."""
        world, bench = ctx.world, self.bench
        bench.close_lift_hold(ctx, servo["touch_step"] if servo["touched"]
                              else bench.physics_steps)
        record["felt"] = dict(world.touch())
        if not bench.feels_held(world):
            return None
        self.memory.commit()
        q = world.read_joints("arm")
        lifted = where + np.array([0.0, 0.0, self.params.lift_m])
        return held_offset(bench.hand_chain, q, lifted)

    def _short_of_grasp_m(self, world, where_m) -> float:
        """How far the palm (own arm model, read joints) is from the grasp point it was sent
        to (the believed object centre, grasp_height_m up) when the touch came."""
        palm = self.bench.hand_chain.position(world.read_joints("arm"))
        aim = np.asarray(where_m, float) + np.array([0.0, 0.0, self.params.grasp_height_m])
        return float(np.linalg.norm(palm - aim))

    def _let_go(self, ctx) -> None:
        """After a grasp that did not hold: open, up out of the objects, back to rest."""
        self.bench.gains = self.transport_gains
        self.bench.withdraw(ctx, self.params.via_height_m, open_s=0.2)
        self.bench.gains = self.grasp_gains


def _blamed(attempts: list[dict]) -> str | None:
    """The neighbour nearest the palm in the keep-out at two or more early touches, if any."""
    blamed = collections.Counter(a["in_way"][0] for a in attempts
                                 if a.get("early") and a.get("in_way"))
    if blamed and blamed.most_common(1)[0][1] >= 2:
        return blamed.most_common(1)[0][0]
    return None
