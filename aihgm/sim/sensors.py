r"""The robot's sensors' declared noise: white noise and a constant bias per channel, drawn from the run's seed.

Every channel reads

.. math:: y_t = x_t + b + \varepsilon_t,\qquad b \sim \mathcal N(0, \sigma_b^2)\ \text{once per run},\qquad
          \varepsilon_t \sim \mathcal N(0, \sigma^2)\ \text{at each sample},

component by component for a vector sensor. An orientation quaternion q (w, x, y, z) is perturbed by a small
rotation about the sensor's own axes, the bias and the white noise summed as a rotation vector r = b + ε:

.. math:: q_{\text{meas}} = q \otimes \exp(\tfrac12 r) = q \otimes \big(\cos\tfrac{|r|}2,\ \sin\tfrac{|r|}2\, \hat r\big),

so the reading stays a unit quaternion, its error angle is |r| (a per-axis σ gives an error about each axis of σ).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of each sensor channel's white noise and of its bias (drawn once per run).

    The values are typical of the sensor classes Valkyrie carries, not taken from its own calibration:

    - joint encoders (rad) and velocity sensors (rad/s): the worlds' long-standing defaults, 1e-3 rad (a 12-bit
      absolute encoder's quantum is 1.5e-3 rad) and 0.01 rad/s, unbiased (the encoders are taken as calibrated);
    - IMU (pelvis and torso), typical of a MEMS AHRS of the Microstrain 3DM-GX class: orientation 0.002 rad white
      and 0.003 rad bias (about 0.1° and 0.2°, within the class's sub-degree static attitude accuracy); gyro
      0.005 rad/s white (a noise density of a few hundredths of °/s/√Hz over a ~250 Hz band) and 0.002 rad/s bias
      (a residual bias of ~0.1 °/s); accelerometer 0.02 m/s² white and 0.02 m/s² bias (about 2 mg each);
    - foot force/torque cells, typical of six-axis strain-gauge F/T sensors of the ankle's size: force 1 N white
      and 2 N bias (the zero drifting between tares), torque 0.05 N·m white and 0.1 N·m bias;
    - vision (the head's stereo camera, :meth:`Simulator.see`): an object's position in the world, 0.01 m white per
      axis, unbiased (a depth camera's error at 1–2 m; the tasks' objects are seen, never read from the simulator).

    The torso IMU has the same noise model as the pelvis IMU, with its own biases. ``noise=SIGMA`` on a world
    scales all of them (see :func:`aihgm.worlds.perturbations.declared_sensor_noise`).
    """

    encoder: float = 1e-3  # rad
    encoder_bias: float = 0.0
    velocity: float = 0.01  # rad/s
    velocity_bias: float = 0.0
    orientation: float = 0.002  # rad, per axis of the rotation vector
    orientation_bias: float = 0.003
    gyro: float = 0.005  # rad/s
    gyro_bias: float = 0.002
    accelerometer: float = 0.02  # m/s²
    accelerometer_bias: float = 0.02
    force: float = 1.0  # N
    force_bias: float = 2.0
    torque: float = 0.05  # N·m
    torque_bias: float = 0.1
    vision: float = 0.01  # m

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, numbers.Real) or not math.isfinite(value) or value < 0:
                raise ValueError(f"SensorNoise.{f.name} must be a finite standard deviation >= 0, got {value!r}")

    def scaled(self, factor: float) -> "SensorNoise":
        """Every white noise and bias multiplied by ``factor`` (>= 0; 0 makes every sensor exact)."""
        if not math.isfinite(factor) or factor < 0:
            raise ValueError(f"SensorNoise.scaled: factor must be finite and >= 0, got {factor!r}")
        return SensorNoise(**{k: v * factor for k, v in self.as_dict().items()})

    def as_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}


def rotation_quaternions(r: np.ndarray) -> np.ndarray:
    """exp(½ r) for rotation vectors ``r`` (..., 3): unit quaternions (..., 4), (w, x, y, z)."""
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    # sin(|r|/2)/|r| = ½ sinc(|r|/2π), smooth through r = 0
    return np.concatenate([np.cos(0.5 * angle), 0.5 * np.sinc(angle / (2 * np.pi)) * r], axis=-1)


class NoiseStream:
    """The noise of a fixed list of 3-axis channels, one sample per call, drawn ``block`` samples at a time.

    ``channels`` are (kind, bias) pairs: ``kind`` a :class:`SensorNoise` field naming the white noise's σ,
    ``bias`` the channel's 3-vector bias b. Each call returns, per channel, b + ε (additive channels) or the
    quaternion exp(½(b + ε)) (``"orientation"``), as read-only rows of the current block.
    """

    def __init__(self, rng: np.random.Generator, noise: SensorNoise, channels: list[tuple[str, np.ndarray]], block: int):
        self.rng, self.block = rng, block
        self.kinds = [kind for kind, _ in channels]
        self.scale = np.repeat([getattr(noise, kind) for kind in self.kinds], 3)
        self.bias = np.concatenate([np.asarray(b, float) for _, b in channels]) if channels else np.zeros(0)
        self.active = bool(np.any(self.scale > 0) or np.any(self.bias != 0))  # else every reading is exact
        self._rows: list[np.ndarray] = []
        self._row = block

    def _refill(self) -> None:
        total = self.bias + self.rng.normal(0.0, self.scale, (self.block, len(self.scale)))
        self._rows = [rotation_quaternions(total[:, 3 * i:3 * i + 3]) if kind == "orientation" else total[:, 3 * i:3 * i + 3]
                      for i, kind in enumerate(self.kinds)]
        self._row = 0

    def __call__(self) -> list[np.ndarray]:
        if self._row == self.block:
            self._refill()
        row, self._row = self._row, self._row + 1
        return [channel[row] for channel in self._rows]

    def take(self, k: int) -> list[np.ndarray]:
        """The next ``k`` samples at once, per channel (k, 3) or (k, 4): the same as ``k`` calls, in order."""
        parts = []
        while k > 0:
            if self._row == self.block:
                self._refill()
            n = min(k, self.block - self._row)
            parts.append([channel[self._row:self._row + n] for channel in self._rows])
            self._row += n
            k -= n
        return [np.concatenate(chunks) for chunks in zip(*parts)] if len(parts) > 1 else parts[0]


def _product_table() -> np.ndarray:
    """(16, 4): row (j, k) is e_j ⊗ e_k for the unit quaternions e_0..e_3, so that q ⊗ r = Σ_jk q_j r_k (e_j ⊗ e_k)."""
    e = np.eye(4)
    table = np.zeros((4, 4, 4))
    for j in range(4):
        w1, x1, y1, z1 = e[j]
        for k in range(4):
            w2, x2, y2, z2 = e[k]
            table[j, k] = (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                           w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)
    return table.reshape(16, 4)


_PRODUCT = _product_table()


def quaternion_products(q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """q ⊗ r row by row for quaternions (k, 4), (w, x, y, z) (what ``mujoco.mju_mulQuat`` computes): the product is
    bilinear, so it is the outer products q_j r_k times the product table, one matrix product for all rows."""
    return (q[:, :, None] * r[:, None, :]).reshape(len(q), 16) @ _PRODUCT
