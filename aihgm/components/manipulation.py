"""The arms' component for manipulation at the stability level: an arm mode becomes a sequence of palm targets.

The planning level sends an arm mode (nominal, box, button); where the robot stands, this component turns it into
motions, each a list of palm targets (pelvis frame) reached in a given time by the minimum-jerk MPC and hand IK
(:class:`~aihgm.components.reaching.ArmReacher`):

- **grasp** (mode box, the box within reach, the hands empty): both hands up and apart above the table's edge,
  then to either side of the box (palm spheres ``OPEN`` outside its faces), then squeezed toward each other,
  ``SQUEEZE`` inside them, so the arms' impedance presses the box between the palms (no fingers, no weld: friction
  at the palms holds it, as in the seed), then lifted and drawn in to the carrying pose;
- **carry**: the squeeze held at the carrying pose, walking or standing;
- **place** (another mode, standing at the sub-goal, the box held): at a table carried forward over the top, then
  lowered straight down until its bottom is just above it or it is seen to touch it (elsewhere let go where it is:
  dropped), opened,
  withdrawn up and back, then nominal;
- **press** (mode button, the button within reach, the hands free): the right palm in front of the button, pushed
  ``PRESS_DEPTH`` into it along the wall's normal and back;
- **nominal**: the hands back to the nominal pose, through a point up and back when they are out in front; the last
  stretch in joint space (a minimum-jerk path to the nominal angles: the hanging arm is near a singularity of the
  hand's inverse kinematics).

Each motion runs to its end unless the mode asks for another; an unreachable box or button leaves the hands at a
ready pose in front of the body.
"""

from __future__ import annotations

import numpy as np

from aihgm.components.arm_ik import SIDES
from aihgm.components.reaching import ArmReacher

OPEN, SQUEEZE = 0.09, -0.12  # m, palm-sphere centre beyond (+) or inside (−) the box's side faces
PALM_RADIUS = 0.05  # m, the palm sphere of the body model
LIFT = np.array([-0.08, 0.0, 0.2])  # m, from the squeeze to the carrying pose (up, drawn in)
PLACE_CLEARANCE = 0.02  # m, the box's bottom above the table top when it is let go
BLOCKED_M = 0.03  # m, the palms this far above their planned height while lowering: the table holds the box up
TOUCH_M = 0.015  # m, the box's bottom seen this close above the table's top: it is down, the hands open
PLACE_OVERLAP, PLACE_REACH = 0.03, 0.1  # m, the box's near face past the table's edge; the most the hands reach
# forward for it
PRESS_DEPTH, PRESS_STANDOFF = 0.05, 0.10  # m, past the button's face; in front of it before and after
LOST_TICKS = 8  # ticks (0.32 s) of a failed grip test while carrying: the box is lost
REACH_BOX = ((0.25, 0.65), (-0.25, 0.25), (-0.3, 0.2))  # where the box may be (pelvis frame, x, y, z) to be grasped
REACH_BUTTON = ((0.3, 0.65), (-0.45, -0.05), (-0.2, 0.3))
READY = {"right": np.array([0.25, -0.28, -0.05]), "left": np.array([0.25, 0.28, -0.05])}
MOTION_TIMES = {"over": 1.0, "raise": 1.0, "open": 1.2, "squeeze": 1.0, "lift": 1.4, "lower": 1.4, "release": 0.8,
                "withdraw": 1.0, "nominal": 1.4, "approach": 1.2, "press": 0.8, "back": 0.8, "ready": 1.2}


def _within(p: np.ndarray, box) -> bool:
    return all(lo <= v <= hi for v, (lo, hi) in zip(p, box))


class Manipulation:
    """Arm modes to arm joint set points: :meth:`update` once per 25 Hz tick.

    ``nominal_arms``: the arms' nominal joint angles (the reacher's joint order); ``box_half_width``: half the box's
    width across the hands."""

    def __init__(self, reacher: ArmReacher, nominal_arms: np.ndarray, box_half_width: float):
        self.reacher = reacher
        self.nominal_q = np.asarray(nominal_arms, float)
        upright = {n: 0.0 for n in ("torsoYaw", "torsoPitch", "torsoRoll")}
        self.nominal = reacher.ik.hand_positions(self.nominal_q, upright)
        self.joint_path = None  # (q from, q to, start time, duration): the way back to nominal, in joint space
        self.half = float(box_half_width)
        self.program: str = "nominal"  # the motion sequence being played
        self.stages: list[tuple[str, dict]] = []
        self.stage: str | None = None
        self.stage_end = -np.inf
        self.holding = False  # a grasp has been completed and not released
        self._lost_ticks = 0  # ticks the grip test has failed while carrying
        self.log: list[tuple[float, str, str]] = []  # (time, program, stage) at each stage's start

    # -- the programs ---------------------------------------------------------------------------------------------
    def _grasp(self, box: np.ndarray) -> list:
        wide, tight = self.half + PALM_RADIUS + OPEN, self.half + PALM_RADIUS + SQUEEZE
        side = {"right": -1.0, "left": 1.0}
        above = {s: np.array([0.15, side[s] * (wide + 0.05), box[2] + 0.1]) for s in SIDES}
        opened = {s: box + [0.0, side[s] * wide, 0.0] for s in SIDES}
        squeezed = {s: box + [0.0, side[s] * tight, 0.0] for s in SIDES}
        lifted = {s: squeezed[s] + LIFT for s in SIDES}
        return [("raise", above), ("open", opened), ("squeeze", squeezed), ("lift", lifted)]

    def _place(self, held: dict, table, box_height: float, box: np.ndarray) -> list:
        """``held``: the palm targets that hold the box; ``box``: its centre; ``table``: (its top's height, its near
        edge's x), pelvis frame; no table: let go where it is."""
        drop = 0.0 if table is None else box[2] - (table[0] + box_height / 2 + PLACE_CLEARANCE)
        reach = 0.0 if table is None else float(np.clip(table[1] + self.half + PLACE_OVERLAP - box[0], 0.0, PLACE_REACH))
        over = {s: held[s] + [reach, 0.0, 0.0] for s in SIDES}
        lowered = {s: over[s] + [0.0, 0.0, -max(drop, 0.0)] for s in SIDES}
        side = {"right": -1.0, "left": 1.0}
        released = {s: lowered[s] + [0.0, side[s] * (OPEN - SQUEEZE), 0.0] for s in SIDES}
        withdrawn = {s: released[s] + [-0.15, 0.0, 0.1] for s in SIDES}
        return [("over", over), ("lower", lowered), ("release", released), ("withdraw", withdrawn), ("nominal", self.nominal)]

    def _press(self, button: np.ndarray, normal: np.ndarray) -> list:
        """``normal``: the unit vector out of the wall at the button (pelvis frame)."""
        face = button + PALM_RADIUS * normal
        before = face + PRESS_STANDOFF * normal
        return [("approach", {"right": before, "left": self.nominal["left"]}),
                ("press", {"right": face - PRESS_DEPTH * normal, "left": self.nominal["left"]}),
                ("back", {"right": before, "left": self.nominal["left"]})]

    def _to_nominal(self, hands: dict) -> list:
        if max(hands[s][0] for s in SIDES) > 0.25:  # out in front: up and back first
            return [("withdraw", {s: hands[s] + [-0.12, 0.0, 0.08] for s in SIDES}), ("nominal", self.nominal)]
        return [("nominal", self.nominal)]

    def _touched_down(self, hands: dict, box, table, box_height: float) -> bool:
        """The box is down: seen resting on the table's top, or the palms held up above where the plan lowers them
        (their prediction error: the table carries the box)."""
        if box is not None and table is not None and box[2] - box_height / 2 <= table[0] + TOUCH_M:
            return True
        planned = self.reacher.state[:, 0] if self.reacher.state is not None else None
        if planned is None:
            return False
        lag = np.mean([hands[s][2] - planned[3 * k + 2] for k, s in enumerate(SIDES)])
        return bool(lag > BLOCKED_M)

    def busy(self, time: float) -> bool:
        """A grasp, put-down or press under way (the legs stand still for it)."""
        return self.program in ("grasp", "place", "press") and (bool(self.stages) or time < self.stage_end)

    # -- the tick -------------------------------------------------------------------------------------------------
    def update(self, time: float, mode: str, standing: bool, q_arms: np.ndarray, torso: dict, box: np.ndarray | None,
               table, box_height: float, button=None, gripping: bool = True) -> np.ndarray:
        """One tick: ``mode`` the arm mode sent down; ``standing`` at the sub-goal's place; ``box`` the box's centre
        and ``button`` (its centre, the wall's outward normal), pelvis frame, as seen; ``table`` the top's height and its
        near edge's x (pelvis frame) of the table the robot stands at (None: none); ``gripping`` the grip test (a box that is no longer
        held is let go of). Returns the 8 arm set points."""
        hands = self.reacher.ik.hand_positions(q_arms, torso)
        self._lost_ticks = 0 if gripping or self.program != "carry" else self._lost_ticks + 1
        if self.holding and self._lost_ticks >= LOST_TICKS:  # (lost: the hands let go of nothing)
            self.holding = False
        if self.program == "press" and not self.stages and time >= self.stage_end:
            self.program = "pressed"  # (done: a press still asked for, the door still shut, is pressed again)
        want = self._wanted(mode, standing, box, table, button)
        if want != self.program:
            self.program = want
            self.stages = self._stages(want, hands, box, table, box_height, button)
            self.stage_end = -np.inf
        if self.stage == "lower" and self._touched_down(hands, box, table, box_height):
            self.stage_end = min(self.stage_end, time)  # (down: let go now, before the arms press on the table)
        if time >= self.stage_end - 1e-9 and self.stages:
            self.stage, targets = self.stages.pop(0)
            duration = MOTION_TIMES[self.stage]
            if self.stage == "nominal":
                self.joint_path = (self.reacher.q_set if self.reacher.q_set is not None else np.asarray(q_arms, float),
                                   self.nominal_q, time, duration)
            else:
                from_plan = self.joint_path is None  # (after the joint-space way to nominal: from the hands)
                self.joint_path = None
                self.reacher.start(q_arms, targets, duration, torso, now=time, from_plan=from_plan)
            self.stage_end = time + duration + 0.2  # (a short dwell at each stage's end)
            self.log.append((round(time, 3), self.program, self.stage))
            if self.stage == "lift":
                self.holding = True
            elif self.stage == "release":
                self.holding = False
        if self.joint_path is not None:
            q0, q1, t0, duration = self.joint_path
            tau = min(max((time - t0) / duration, 0.0), 1.0)
            q = q0 + (10 * tau**3 - 15 * tau**4 + 6 * tau**5) * (q1 - q0)
            self.reacher.q_set = q  # (the hand IK's next warm start)
            return q
        if self.reacher.target is None:
            return np.asarray(q_arms, float)
        return self.reacher.update(time, torso)

    def _wanted(self, mode, standing, box, table, button) -> str:
        if self.holding:
            return "place" if mode != "box" and standing else "carry"
        if self.program == "place" and self.stages:  # (finishing the put-down)
            return "place"
        if mode == "box" and standing and box is not None and (self.program == "grasp" or _within(box, REACH_BOX)):
            return "grasp"
        if mode == "button" and standing and button is not None and _within(button[0], REACH_BUTTON):
            return "press"
        return "ready" if mode != "nominal" else "nominal"

    def _stages(self, program, hands, box, table, box_height, button) -> list:
        if program == "grasp":
            return self._grasp(box)
        if program == "place":
            held = {s: np.asarray(self.reacher.target[3 * k:3 * k + 3], float) for k, s in enumerate(SIDES)}
            centre = box if box is not None else (held["right"] + held["left"]) / 2
            return self._place(held, table, box_height, centre)
        if program == "press":
            return self._press(*button)
        if program == "ready":
            return [("ready", READY)]
        if program == "carry":
            return []
        return self._to_nominal(hands)
