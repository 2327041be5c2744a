"""How stage `arm_head_map` moves and senses: movements that arrive under encoder noise, and a
found blob measured as a 3-D point in fixation coordinates.

Sensing is noisy, so a sample is not one image at one encoder read: once both blobs are near
the image centres, the head is held still, its joints read until their mean is known (reads are
free, images are not), the centroids averaged over as many images as their learned scatter
needs (one when sensing is exact), and both rays triangulated with the robot's own head model.
A movement has arrived when the joints have slowed down near their command, not when a noisy
encoder reads exactly the command.
"""

from __future__ import annotations

import math

import numpy as np

from devstages.control.gaze import solve_eyes, solve_neck
from devstages.control.gaze_loop import EYES, NECK, Fixator
from devstages.learning.arm_head_map import FixationFrame


class HandSensing:
    """Movements and point measurements with the stage's parameters; learns the centroid scatter
    of the eyes over its measurements (a retry keeps it)."""

    def __init__(self, params, frame: FixationFrame) -> None:
        self.params = params
        self.frame = frame
        self._scatter_sum, self._scatter_dof = 0.0, 0  # pooled centroid variance (px^2)

    def move(self, world, group: str, target: np.ndarray, tol_rad: float) -> bool:
        """Command a posture and run the world until the joints have arrived: read within
        `tol_rad`, or slowed below `settle_speed_rad_s` within `arrive_tolerance_rad` (a noisy
        encoder rarely reads the command exactly). False: blocked or out of time."""
        p = self.params
        limits = world.groups[group]
        target = np.clip(np.asarray(target, float), limits.lower_rad, limits.upper_rad)
        world.command_joints(group, target)
        chunk = max(1, int(round(0.02 / world.dt_s)))
        for _ in range(int(math.ceil(p.move_timeout_s / (chunk * world.dt_s)))):
            world.step(chunk)
            error = np.max(np.abs(world.read_joints(group) - target))
            if error < tol_rad:
                return True
            if (error < p.arrive_tolerance_rad and np.max(np.abs(
                    world.read_joint_velocities(group))) < p.settle_speed_rad_s):
                return True
        return False

    def move_arm(self, world, q: np.ndarray) -> bool:
        return self.move(world, "arm", q, tol_rad=0.01)

    def point_head(self, world, head, point_m: np.ndarray) -> None:
        """Move neck and eyes to the posture that fixates a point (the map's arm -> head use)."""
        neck = solve_neck(head, point_m, world.read_joints(NECK), iterations=6)
        eyes = solve_eyes(head, point_m, neck, world.read_joints(EYES), iterations=6)
        world.command_joints(NECK, neck)
        world.command_joints(EYES, eyes)
        self.move(world, NECK, neck, tol_rad=0.005)
        self.move(world, EYES, eyes, tol_rad=0.005)

    def fixate(self, ctx, fixator: Fixator, what: str, max_steps: int, min_frames: int,
                joint_reads: int, give_up_steps: int | None = None) -> tuple[np.ndarray | None, int]:
        """(fixation coordinates of the blob, frames measured), or (None, frames).

        Find: gaze control until both blobs are within `settle_tolerance_px` of the image
        centres (a head already pointed there by the map passes on its first image). Measure,
        with the head held still: the joints read `joint_reads` times (one per physics step:
        reads are free, images are not) and averaged, the blob centroids averaged over as many
        images as the learned centroid scatter needs (one when sensing is exact), then both
        rays triangulated with the robot's own head model. The map stores the coordinates of
        that point; the exact foveation D5.2's robot ends in is not needed for it.
        `give_up_steps`: stop if no image so far showed the blob to both eyes (a head the map
        pointed at the hand that sees it in one eye only is looking at an occluded marker)."""
        p = self.params
        fixator.reset()
        _, blobs = fixator.look()
        ctx.log("gaze", {"what": what, "step": 0, "phase": "look",
                         **self._blob_message(blobs)})
        settled = self._settled(fixator, blobs)
        seen_by_both = all(blobs.get(e) is not None for e in ("left", "right"))
        for step in range(1, max_steps):
            if settled or (give_up_steps is not None and step >= give_up_steps
                           and not seen_by_both):
                break
            obs = fixator.step()
            seen_by_both = seen_by_both or all(obs.blobs.get(e) is not None
                                               for e in ("left", "right"))
            ctx.log_images("eyes", obs.images)
            ctx.log("gaze", {"what": what, "step": step, **obs.message()})
            settled = obs.detected_error_px(fixator.head) <= p.settle_tolerance_px
            if settled:  # that image was taken before the last command: look again, still
                self._hold_still(fixator.world)
                _, blobs = fixator.look()
                settled = self._settled(fixator, blobs)
        if not settled:
            return None, 0
        return self._measure_blob_point(fixator, blobs, min_frames, joint_reads)

    def _settled(self, fixator: Fixator, blobs) -> bool:
        head = fixator.head
        for eye, intr in (("left", head.intr_left), ("right", head.intr_right)):
            blob = blobs.get(eye)
            if blob is None or np.linalg.norm(blob.centroid_px - intr.centre_px) > \
                    self.params.settle_tolerance_px:
                return False
        return True

    @staticmethod
    def _blob_message(blobs) -> dict:
        return {f"{eye}_centroid_px": None if b is None else b.centroid_px.tolist()
                for eye, b in blobs.items()}

    def _hold_still(self, world) -> None:
        """Let the head finish its last command (commands unchanged; bounded wait)."""
        chunk = max(1, int(round(0.01 / world.dt_s)))
        for _ in range(20):
            world.step(chunk)
            speed = max(np.max(np.abs(world.read_joint_velocities(g))) for g in (NECK, EYES))
            if speed < self.params.settle_speed_rad_s:
                return

    def _frames_needed(self, min_frames: int) -> int:
        """Images to average: from the centroid scatter measured so far (pooled over earlier
        fixations), enough for a standard error of `centroid_sem_px`."""
        p = self.params
        if self._scatter_dof < p.noise_probe_dof:
            return max(min_frames, 3)  # still learning how noisy the eyes are
        variance = self._scatter_sum / self._scatter_dof
        return int(np.clip(math.ceil(variance / p.centroid_sem_px ** 2), 1, p.max_measure_frames))

    def _measure_blob_point(self, fixator: Fixator, blobs, min_frames: int,
                            joint_reads: int) -> tuple[np.ndarray | None, int]:
        p, world = self.params, fixator.world
        n_frames = self._frames_needed(min_frames)
        reads_neck, reads_eyes = [], []
        centroids = [[blobs["left"].centroid_px, blobs["right"].centroid_px]]
        for k in range(joint_reads):  # until the mean read is known to joint_sem_rad
            if k:
                world.step(1)
            reads_neck.append(world.read_joints(NECK))
            reads_eyes.append(world.read_joints(EYES))
            if k >= 2:
                reads = np.hstack([reads_neck, reads_eyes])
                if np.max(reads.std(axis=0, ddof=1)) / math.sqrt(k + 1) <= p.joint_sem_rad:
                    break
        for _ in range(n_frames - 1):
            _, more = fixator.look()
            if more.get("left") is not None and more.get("right") is not None:
                centroids.append([more["left"].centroid_px, more["right"].centroid_px])
        c = np.array(centroids)  # (frames, eye, uv)
        if len(c) > 1:
            self._scatter_sum += float(np.sum((c - c.mean(axis=0)) ** 2)) / 4.0
            self._scatter_dof += len(c) - 1
        uv = c.mean(axis=0)
        ray = fixator.head.triangulate(uv[0], uv[1], np.mean(reads_neck, axis=0),
                                       np.mean(reads_eyes, axis=0))
        if ray.degenerate:
            return None, len(c)
        return self.frame.coords(ray.point_m), len(c)
