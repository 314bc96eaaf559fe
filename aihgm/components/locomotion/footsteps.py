"""Footstep planning toward a pelvis target (x, y, optional heading), turning included.

A footstep is a :class:`Foothold`: the sole centre's horizontal position and the foot's yaw. The planner works
one step at a time (the walker re-plans each step from where the robot really is) and is also unrolled into a
whole sequence by :func:`plan_footsteps` (for previews and tests). Its rules:

* far from the target (``FACE_DISTANCE``) the robot turns to face it and walks forward; closer, it turns to the
  final heading (or keeps its own) and side-/back-steps the rest;
* a step advances at most ``max_forward`` (``max_backward`` back, ``max_lateral`` sideways, the latter only with the
  foot on that side) and turns the swing foot at most ``max_turn_out`` away from the stance foot (toward the swing
  side) or ``max_turn_in`` toward it, so the feet never cross;
* the forward step shrinks with the heading error, so the robot turns on the spot when the target is behind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Foothold:
    side: str  # "left" or "right"
    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class StepLimits:
    width: float = 0.26  # nominal lateral distance between the sole centres (m)
    max_forward: float = 0.36
    max_backward: float = 0.15
    max_lateral: float = 0.12
    max_turn_out: float = 0.40  # rad, swing foot turning away from the stance foot
    max_turn_in: float = 0.12
    face_distance: float = 0.7  # m: beyond it, face the target while walking
    arrive_distance: float = 0.06  # m: close enough to put the feet together
    arrive_heading: float = 0.08  # rad
    # the turn-to-walk transition: a step whose swing foot turns by θ (from its own yaw before the step) advances at
    # most max_forward · cos²(min(π/2, k θ)), k = ``turn_travel_gain`` (0: off; needs the swing foot's yaw; with the
    # fast gait and turns 0.8 / 0.5: k 0.5 20/20 at 0.346 m/s, 0.35 20/20 at 0.358, 0.25 19/20 at 0.367, slower)
    turn_travel_gain: float = 0.0


def wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def rot(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def other(side: str) -> str:
    return "right" if side == "left" else "left"


def desired_heading(centre: np.ndarray, yaw: float, target: np.ndarray, heading: float | None, limits: StepLimits) -> float:
    d = np.asarray(target) - centre
    if np.hypot(*d) > limits.face_distance:
        return float(np.arctan2(d[1], d[0]))
    return yaw if heading is None else heading


def next_footstep(stance: Foothold, target: np.ndarray, heading: float | None, limits: StepLimits = StepLimits(),
                  centre_offset: np.ndarray | None = None, swing_yaw: float | None = None) -> tuple[Foothold, bool]:
    """The swing foot's next foothold (the side opposite ``stance``) and whether it brings the feet together at the target.

    The walking "centre" (where the pelvis goes) is midway between the feet: ``stance`` offset by half the width.
    ``centre_offset`` adds the pelvis' offset from that midpoint in the stance foot's frame (default none);
    ``swing_yaw``, the swing foot's yaw before the step, bounds the step's advance by its turn (``turn_travel_gain``).
    """
    swing = other(stance.side)
    sgn = 1.0 if swing == "left" else -1.0  # swing foot lies at +sgn·width along the stance foot's y axis
    R = rot(stance.yaw)
    centre = stance.xy + R @ np.array([0.0, sgn * limits.width / 2])
    if centre_offset is not None:
        centre = centre + R @ centre_offset
    target = np.asarray(target, float)
    psi_d = desired_heading(centre, stance.yaw, target, heading, limits)
    dpsi = wrap(psi_d - stance.yaw)
    # turning toward the swing side opens the feet (out), toward the stance side closes them (in)
    if dpsi * sgn >= 0:
        dpsi = float(np.clip(dpsi, -limits.max_turn_out, limits.max_turn_out))
    else:
        dpsi = float(np.clip(dpsi, -limits.max_turn_in, limits.max_turn_in))
    yaw_new = stance.yaw + dpsi
    # where the centre should go in this step, in the new heading's frame; two steps per centre displacement
    d_local = rot(yaw_new).T @ (target - centre)
    heading_error = abs(wrap(psi_d - yaw_new))
    scale = max(0.0, np.cos(heading_error)) ** 2 if np.hypot(*d_local) > limits.face_distance else 1.0
    fwd_max = limits.max_forward * scale
    if limits.turn_travel_gain and swing_yaw is not None:
        fwd_max *= np.cos(min(np.pi / 2, limits.turn_travel_gain * abs(wrap(yaw_new - swing_yaw)))) ** 2
    fwd = float(np.clip(d_local[0] * scale, -limits.max_backward, fwd_max))
    lat = float(np.clip(d_local[1], -limits.max_lateral, limits.max_lateral))
    if lat * sgn < 0:  # sideways toward the stance foot: only the other foot can lead
        lat = 0.0
    new_centre = centre + rot(yaw_new) @ np.array([fwd, lat])
    foot = new_centre + rot(yaw_new) @ np.array([0.0, sgn * limits.width / 2])
    arrived = (np.hypot(*(target - new_centre)) < limits.arrive_distance and
               abs(wrap(psi_d - yaw_new)) < limits.arrive_heading and abs(dpsi) < limits.arrive_heading)
    # step length along the new heading, measured between successive footholds
    return Foothold(swing, float(foot[0]), float(foot[1]), float(yaw_new)), bool(arrived)


def plan_footsteps(left: Foothold, right: Foothold, target, heading: float | None = None, first: str | None = None,
                   limits: StepLimits = StepLimits(), max_steps: int = 200) -> list[Foothold]:
    """Unroll :func:`next_footstep` from the feet at ``left``/``right`` until the feet stand together at the target.

    The last two footholds are side by side (the final stance). ``first`` picks the first swing side (default:
    the side the target lies on, right when straight ahead).
    """
    target = np.asarray(target, float)
    if first is None:
        mid = (left.xy + right.xy) / 2
        local = rot(left.yaw).T @ (target - mid)
        turn = wrap(desired_heading(mid, left.yaw, target, heading, limits) - left.yaw)
        first = "left" if (turn > 0.05 or (abs(turn) <= 0.05 and local[1] > 0.05)) else "right"
    stance = right if first == "left" else left
    steps: list[Foothold] = []
    arrived_once = False
    for _ in range(max_steps):
        swing_foot = left if stance.side == "right" else right
        step, arrived = next_footstep(stance, target, heading, limits, swing_yaw=swing_foot.yaw)
        steps.append(step)
        left, right = (step, right) if step.side == "left" else (left, step)
        stance = step
        if arrived:
            if arrived_once:
                break
            arrived_once = True
        else:
            arrived_once = False
    return steps
