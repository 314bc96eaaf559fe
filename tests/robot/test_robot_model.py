"""Valkyrie's hierarchical model: its structure, its joint level as a generative model, and its levels in the runner
(arm set-point steps settle; the joint belief filters encoder noise)."""

from __future__ import annotations

import dataclasses
import sys

import jax
import numpy as np
import pytest

from aihgm.body.valkyrie_table import NOMINAL_POSE
from aihgm.model import Continuous, Descending, GaussianPrior, HierarchicalModel, Level, LinearGaussianTransition, log_joint, sample
from aihgm.model.policies import ComponentPolicy
from aihgm.robot.joint import JointBelief
from aihgm.robot.model import JOINT, PLANNING, STABILITY, joint_level, valkyrie_hierarchy
from aihgm.robot.runner import Runner
from aihgm.sim.sensors import SensorNoise
from aihgm.tasks.reach import Reach

ARM = ("rightShoulderPitch", "rightShoulderRoll", "rightShoulderYaw", "rightElbowPitch")
ARM_JOINTS = ARM + tuple(n.replace("right", "left") for n in ARM)


def test_the_model_has_the_seeds_three_levels_and_its_information_factorisation():
    model = valkyrie_hierarchy()
    assert model.level_names == (JOINT, STABILITY, PLANNING) and model.periods == (1, 20, 50)
    assert set(model.level(JOINT).modalities) == {"encoders", "velocity"}
    assert set(model.level(STABILITY).modalities) == {"leg_odometry", "imu_acceleration", "joint_state"}
    assert set(model.level(PLANNING).modalities) == {"command"}
    assert {k.name for k in model.links} == {"stability->joint", "joint->stability", "planning->stability"}
    from aihgm.body import JOINT_NAMES

    amputee = valkyrie_hierarchy(joints=tuple(n for n in JOINT_NAMES if not n.startswith("rightAnkle")))
    assert amputee.level(JOINT).factors["x"].dim == 42
    with pytest.raises(KeyError, match="unknown joint"):
        valkyrie_hierarchy(joints=("leftWrist",))


def test_the_sensors_declared_noise_is_the_joint_levels_precision():
    noisy = valkyrie_hierarchy(noise=SensorNoise(encoder=2e-3, velocity=0.05))
    assert noisy.get("joint/precision/encoders") == pytest.approx(1 / 2e-3**2)
    assert noisy.get("joint/precision/velocity") == pytest.approx(1 / 0.05**2)
    quiet, loud = valkyrie_hierarchy(noise=SensorNoise().scaled(0.0)), valkyrie_hierarchy(noise=SensorNoise().scaled(4.0))
    for path in ("stability/precision/leg_odometry", "stability/precision/imu_acceleration"):  # the sensors' noise adds
        assert np.all(np.asarray(loud.get(path)) < np.asarray(quiet.get(path)))


class _SetPoint:
    """A JAX stability stub for the joint level alone: it sends down a fixed set point, no rate, no feedforward."""

    def __init__(self, q, kd):
        self.q, self.kd = np.asarray(q), np.asarray(kd)

    def __call__(self, belief, context):
        import jax.numpy as jnp

        return jnp.concatenate([self.q, 0 * self.q, 0 * self.q, self.kd])


def _with_stub(n=4):
    lv = joint_level(ARM[:n], 0.002, SensorNoise())
    stub = Level("stability", states=[Continuous("s", 1)], actions=[Continuous("legs", 4 * n)],
                 transitions={"s": LinearGaussianTransition("s", F=np.eye(1), precision=1e6)},
                 initial_states={"s": GaussianPrior(np.zeros(1), 1.0)},
                 policies={"legs": ComponentPolicy(_SetPoint([0.1, 1.3, 0.2, 1.0], [80.0, 62.0, 11.5, 20.5]), 1e8)},
                 period=20)
    down = Descending("stability", JOINT, fn=lambda a: {"q_set": a["legs"][:n], "dq_set": a["legs"][n:2 * n],
                                                       "tau_ff": a["legs"][2 * n:3 * n], "kd": a["legs"][3 * n:]},
                      outputs=[Continuous(k, n) for k in ("q_set", "dq_set", "tau_ff", "kd")])
    return HierarchicalModel([lv, stub], [down])


def test_the_joint_level_samples_its_reflex_and_its_terms_are_named():
    model = _with_stub()
    traj = sample(model, jax.random.PRNGKey(0), 400)
    joint = traj[JOINT]
    x, torque = np.asarray(joint["x"]), np.asarray(joint["torque"])
    kp = model.get("joint/component/torque").kp
    expected = np.clip(kp * (np.asarray(joint["q_set"]) - x[:, :4]) - np.asarray(joint["kd"]) * x[:, 4:], -190, 190)
    np.testing.assert_allclose(torque[:, :2], expected[:, :2], atol=0.1)  # policy precision 1e4: σ = 0.01 N·m
    terms = log_joint(model, traj)
    assert np.isfinite(float(terms["total"])) and "joint/policy/torque" in terms
    weaker = log_joint(model.replace("joint/precision/torque", 1.0), traj)
    changed = {k for k in terms if not np.isclose(float(terms[k]), float(weaker[k]))}
    assert changed == {"joint/policy/torque", "total"}


def test_the_joint_belief_filters_encoder_noise():
    noise = SensorNoise(encoder=5e-3, velocity=0.01)
    model = valkyrie_hierarchy(noise=noise)
    rng = np.random.default_rng(4)
    T, dt = 2000, 0.002
    t = np.arange(T)[:, None] * dt
    q = 0.2 * np.sin(2 * np.pi * 1.5 * t + np.arange(23))
    dq = 0.2 * 2 * np.pi * 1.5 * np.cos(2 * np.pi * 1.5 * t + np.arange(23))
    belief = JointBelief(model, T)
    raw, filtered = [], []
    for k in range(T):
        y = q[k] + noise.encoder * rng.normal(size=23)
        belief.update(y, dq[k] + noise.velocity * rng.normal(size=23))
        raw.append(y - q[k]), filtered.append(belief.q - q[k])
    assert np.std(filtered[200:]) < 0.3 * np.std(raw[200:])


class _ArmStep(Reach):
    """Stand, then step one arm joint's set point by ``step`` rad at 0.5 s (gravity feedforward for the arms)."""

    name = "arm-step"

    def __init__(self, joint, step):
        super().__init__()
        self.joint, self.step = joint, step

    def arms(self, prop, st, time):
        return None

    def legs(self, prop, st, first, arms, time):
        command = super().legs(prop, st, first, arms, time)
        if time >= 0.5 - 1e-9:
            q = command.q.copy()
            q[self.sim.joints.index(self.joint)] += self.step
            command = dataclasses.replace(command, q=q)
        return command

    def finish(self, sim, episode):
        return True, {}


@pytest.mark.parametrize("joint", ARM_JOINTS)
def test_an_arm_set_point_step_settles_within_0p3s_with_little_overshoot(tmp_path, joint):
    step = -0.2 if joint == "rightShoulderRoll" else 0.2  # inside the joint limit (nominal 1.25, upper 1.519)
    runner = Runner(_ArmStep(joint, step), seed=1, duration=2.0, out_dir=str(tmp_path))
    i = runner.sim.joints.index(joint)
    trace, lowest = [], np.inf
    while runner.step():
        trace.append(runner.sim.joint_positions()[i])
        lowest = min(lowest, runner.sim.pelvis_height())
    start = int(round(0.5 / runner.dt)) + 1  # the stepped set point reaches the joint level on the tick's next step
    response = (np.array(trace[start:]) - NOMINAL_POSE[joint]) / step  # from the set point before the step
    outside = np.flatnonzero(np.abs(response - 1.0) > 0.05)
    settling = 0.0 if len(outside) == 0 else (outside[-1] + 1) * runner.dt
    assert settling < 0.3, f"{joint} settled in {settling:.3f} s"
    assert response.max() - 1.0 < 0.10, f"{joint} overshot by {response.max() - 1.0:.1%}"
    assert lowest > 1.0  # the robot stays standing


def test_inference_depends_on_no_robot_code():
    import subprocess

    code = ("import sys, aihgm.messages, aihgm.model, aihgm.lesions; "
            "print(sorted(m for m in sys.modules if m.startswith(('aihgm.components', 'aihgm.body', 'aihgm.sim', "
            "'aihgm.robot', 'aihgm.worlds', 'aihgm.tasks'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
