"""A world: the robot and its surroundings as an ``MjSpec``, with its named places and run-time mechanisms."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco

from aihgm.worlds.mechanisms import Mechanism
from aihgm.worlds.perturbations import Perturbation


@dataclass
class World:
    """Everything a simulator needs to run a task: spec, start pose, places, mechanisms, declared perturbations."""

    name: str
    spec: mujoco.MjSpec
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # pelvis x, y and heading (rad)
    places: dict[str, tuple] = field(default_factory=dict)  # named points (goals, tables, ...) in the world frame
    mechanisms: list[Mechanism] = field(default_factory=list)
    perturbations: list[Perturbation] = field(default_factory=list)
    encoder_noise: float = 1e-3  # rad, standard deviation of the joint encoders' white noise (``noise=SIGMA``)
    velocity_noise: float = 0.01  # rad/s, of the joint velocity sensors (``noise=SIGMA,velocity=SIGMA_V``)

    def compile(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = self.spec.compile()
        for mechanism in self.mechanisms:
            mechanism.bind(model)
        return model, mujoco.MjData(model)
