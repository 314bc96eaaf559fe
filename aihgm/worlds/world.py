"""A world: the robot and its surroundings as an ``MjSpec``, with its named places and run-time mechanisms."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco

from aihgm.sim.sensors import SensorNoise
from aihgm.worlds.mechanisms import Mechanism
from aihgm.worlds.perturbations import Perturbation


@dataclass
class World:
    """Everything a simulator needs to run a task: spec, start pose, places, mechanisms, declared perturbations,
    and the robot's sensors' declared noise (``noise=SIGMA`` scales it)."""

    name: str
    spec: mujoco.MjSpec
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # pelvis x, y and heading (rad)
    places: dict[str, tuple] = field(default_factory=dict)  # named points (goals, tables, ...) in the world frame
    # the robot's map: floor footprints (x_min, y_min, x_max, y_max) of the static furniture, by name
    footprints: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    mechanisms: list[Mechanism] = field(default_factory=list)
    perturbations: list[Perturbation] = field(default_factory=list)
    sensor_noise: SensorNoise = field(default_factory=SensorNoise)

    @property
    def encoder_noise(self) -> float:
        """rad, standard deviation of the joint encoders' white noise (``noise=SIGMA``)."""
        return self.sensor_noise.encoder

    @property
    def velocity_noise(self) -> float:
        """rad/s, of the joint velocity sensors (``noise=SIGMA,velocity=SIGMA_V``)."""
        return self.sensor_noise.velocity

    def compile(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = self.spec.compile()
        for mechanism in self.mechanisms:
            mechanism.bind(model)
        return model, mujoco.MjData(model)
