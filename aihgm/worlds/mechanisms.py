"""Run-time mechanisms of the worlds: a button-opened door, roller conveyor belts, the declared push.

A mechanism is bound to a compiled model by names, then updated once per physics step by the simulator. Door
and belt motors act on world bodies only; the push is the one force on the robot that does not come from its
own joints, gravity or contacts, and every push is logged.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

DOOR_STEP_RAD = np.deg2rad(3.0)  # per 25 Hz tick, as in the paper's release
DOOR_OPEN_RAD = np.deg2rad(120.0)
BUTTON_PRESSED_M = 0.005  # a button counts as pressed when pushed in by 5 mm


class Mechanism:
    """Binding to a freshly compiled model also resets the mechanism's state."""

    def bind(self, model: mujoco.MjModel) -> None: ...

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> None: ...

    def status(self) -> dict:
        return {}


def _button_pressed(data: mujoco.MjData, joint: str) -> bool:
    return bool(data.joint(joint).qpos[0] >= BUTTON_PRESSED_M)


@dataclass
class ButtonDoor(Mechanism):
    """A door on a vertical hinge held shut by a position motor; pressing the button swings it open to 120°."""

    button_joint: str = "door_button_slide"
    door_actuator: str = "door_motor"
    opened_at: float | None = None
    angle: float = 0.0

    def bind(self, model):
        self.opened_at, self.angle = None, 0.0

    def update(self, model, data):
        if self.opened_at is None and _button_pressed(data, self.button_joint):
            self.opened_at = float(data.time)
        if self.opened_at is not None:
            ticks = (data.time - self.opened_at) / 0.04
            self.angle = float(min(DOOR_OPEN_RAD, ticks * DOOR_STEP_RAD))
        data.actuator(self.door_actuator).ctrl[0] = -self.angle  # negative: swings away from the robot

    def status(self):
        return {"door_button_pressed_at_s": self.opened_at, "door_angle_deg": float(np.rad2deg(self.angle))}


@dataclass
class RollerBelt(Mechanism):
    """A conveyor: rollers whose velocity motors turn at ``speed / radius``; the box rides on them by friction.

    ``start_button`` (a slide-joint name) starts a belt that is initially stopped. Belts start smoothly, with
    surface acceleration ``acceleration`` (m/s²), as real drives do.
    """

    name: str
    roller_actuators: list[str]
    radius: float
    speed: float
    running: bool = True
    start_button: str | None = None
    acceleration: float = 0.5
    started_at: float | None = None

    def __post_init__(self):
        self._initially_running = self.running

    def bind(self, model):
        self.running, self.started_at = self._initially_running, None if self.start_button else 0.0
        self._ids = [model.actuator(a).id for a in self.roller_actuators]

    def update(self, model, data):
        if not self.running and _button_pressed(data, self.start_button):
            self.running, self.started_at = True, float(data.time)
        surface = min(self.speed, self.acceleration * (data.time - self.started_at)) if self.running else 0.0
        data.ctrl[self._ids] = surface / self.radius

    def status(self):
        return {f"{self.name}_running": self.running, f"{self.name}_started_at_s": self.started_at}


def push_force(t: float, impulse_parameter: float, duration: float = 0.1) -> float:
    """The seed's push profile F(t) = (4t/T − 4t²/T²)·J/T on 0 ≤ t ≤ T (zero outside).

    Peak J/T at t = T/2; total impulse ∫F dt = 2J/3 (J = 100 N·s gives 66.7 N·s, peak 1000 N for T = 0.1 s).
    """
    if t < 0.0 or t > duration:
        return 0.0
    return (4 * t / duration - 4 * t**2 / duration**2) * impulse_parameter / duration


@dataclass
class PelvisPush(Mechanism):
    """A declared push on the pelvis along its heading (``from_side`` = front pushes backwards), logged per step."""

    impulse_parameter: float
    start_time: float | None = 2.0  # (None: drawn by the runner, ``at=random``)
    from_side: str = "front"
    duration: float = 0.1
    body: str = "pelvis"
    log: list = field(default_factory=list)
    _body_id: int = -1
    _dt: float = 0.002

    DIRECTIONS = {"front": -1.0, "back": 1.0, "left": -1.0, "right": 1.0}

    def bind(self, model):
        self.log = []
        self._body_id = model.body(self.body).id
        self._dt = float(model.opt.timestep)

    def update(self, model, data):
        if self.start_time is None:
            raise RuntimeError("push at=random: its time is drawn by the runner before the run (Runner)")
        force = push_force(data.time - self.start_time, self.impulse_parameter, self.duration)
        applied = data.xfrc_applied[self._body_id]  # declared perturbation, cleared when the push is over
        if force == 0.0:
            applied[:3] = 0.0
            return
        heading = data.xmat[self._body_id].reshape(3, 3)[:, 0 if self.from_side in ("front", "back") else 1].copy()
        heading[2] = 0.0
        heading /= np.linalg.norm(heading)
        applied[:3] = self.DIRECTIONS[self.from_side] * force * heading
        self.log.append((float(data.time), *map(float, applied[:3])))

    def status(self):
        forces = np.array([row[1:] for row in self.log]) if self.log else np.zeros((0, 3))
        return {"push_applied_impulse_Ns": float(np.linalg.norm(forces.sum(axis=0)) * self._dt),
                "push_peak_force_N": float(np.linalg.norm(forces, axis=1).max()) if len(forces) else 0.0,
                "push_steps": len(self.log)}
