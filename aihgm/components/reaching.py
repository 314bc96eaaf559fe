"""The arm component of the stability level (25 Hz): minimum-jerk MPC in Cartesian space, then IK, then set points.

Each 25 Hz tick, per hand: the receding-horizon minimum-jerk MPC advances the hand's planned state (position,
velocity, acceleration; pelvis frame) by one step toward the target with the time to go shrinking to zero (then
holding); Pinocchio IK turns both planned palm positions into the 8 arm joint set points, warm-started from the
last solution; gravity compensation from the joint belief and the pelvis IMU goes down as feedforward.

``planner="direct"`` skips the MPC and sends the target straight to IK (the baseline the MPC is compared with).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from aihgm.components.arm_ik import ARM_JOINTS, SIDES, HandIK
from aihgm.components.min_jerk_mpc import MinimumJerkMPC

# Hand workspace bounds in the pelvis frame (m), and speed/acceleration bounds (m/s, m/s²) for the MPC.
HAND_BOUNDS = {"right": [(-0.3, 0.9), (-1.0, 0.35), (-0.6, 0.8)], "left": [(-0.3, 0.9), (-0.35, 1.0), (-0.6, 0.8)]}
HAND_SPEED, HAND_ACCELERATION = 1.0, 4.0


@dataclass
class ReachLog:
    times: list = field(default_factory=list)
    planned: list = field(default_factory=list)  # (6,) planned palm positions, right then left
    set_points: list = field(default_factory=list)  # (8,) arm joint set points
    solve_ms: list = field(default_factory=list)
    ik_error_m: list = field(default_factory=list)


class ArmReacher:
    def __init__(self, dt: float = 0.04, planner: str = "mpc"):
        if planner not in ("mpc", "direct"):
            raise ValueError(f"planner must be 'mpc' or 'direct', got {planner!r}")
        self.dt, self.planner = dt, planner
        self.ik = HandIK()
        self.joints = ARM_JOINTS["right"] + ARM_JOINTS["left"]
        bounds = np.array(HAND_BOUNDS["right"] + HAND_BOUNDS["left"])
        self.mpc = MinimumJerkMPC(dt=dt, horizon_max=50, p_bounds=bounds, v_bounds=(-HAND_SPEED, HAND_SPEED),
                                  a_bounds=(-HAND_ACCELERATION, HAND_ACCELERATION), n_axes=6).prepare()
        self.bounds = bounds
        self.state: np.ndarray | None = None  # (6, 3) planned p, v, a
        self.target: np.ndarray | None = None
        self.arrival_time = 0.0
        self.q_set: np.ndarray | None = None
        self.log = ReachLog()

    def start(self, q_arms: np.ndarray, targets: dict[str, np.ndarray], duration: float, torso: dict[str, float] | None = None,
              now: float = 0.0, from_plan: bool = False) -> None:
        """Begin a reach from the current arm joint belief to palm ``targets`` (pelvis frame) in ``duration`` s.

        ``from_plan``: go on from the planned palm state of the last reach instead (a sequence of reaches: where a
        hand presses on something, the plan is ahead of the hand, and restarting from the hand would let go)."""
        hands = self.ik.hand_positions(q_arms, torso)
        target = np.concatenate([np.asarray(targets.get(side, hands[side]), float) for side in SIDES])
        low, high = self.bounds[:, 0], self.bounds[:, 1]
        if np.any(target < low) or np.any(target > high):
            raise ValueError(f"hand target {target.reshape(2, 3).tolist()} is outside the arm workspace bounds {self.bounds.tolist()}")
        if not (from_plan and self.state is not None):
            self.state = np.zeros((6, 3))
            self.state[:, 0] = np.concatenate([hands[side] for side in SIDES])
            self.q_set = np.asarray(q_arms, float).copy()
        self.target, self.arrival_time = target, now + duration

    def update(self, now: float, torso: dict[str, float] | None = None) -> np.ndarray:
        """One 25 Hz tick: returns the 8 arm joint set points (``self.joints`` order)."""
        start = time.perf_counter()
        if self.planner == "mpc":
            time_to_go = max(self.arrival_time - now, 0.0)
            self.state, _ = self.mpc.step(self.state, self.target, time_to_go)
            planned = self.state[:, 0]
        else:
            planned = self.target
        solve_ms = (time.perf_counter() - start) * 1e3
        result = self.ik.solve({"right": planned[:3], "left": planned[3:]}, torso, q_start=self.q_set)
        self.q_set = result.q
        self.log.times.append(now), self.log.planned.append(planned.copy()), self.log.set_points.append(result.q.copy())
        self.log.solve_ms.append(solve_ms), self.log.ik_error_m.append(max(result.error_m.values()))
        return self.q_set
