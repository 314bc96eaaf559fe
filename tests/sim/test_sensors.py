"""The sensors' declared noise: each channel's white noise and bias have the declared statistics, drawn from the seed."""

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from aihgm.sim.sensors import SensorNoise, rotation_quaternions
from aihgm.sim.simulator import NOISE_BLOCK, Simulator
from aihgm.worlds import build_world

# the defaults, with the joint channels biased too, so that every channel's bias is tested
BIASED = dataclasses.replace(SensorNoise(), encoder_bias=0.002, velocity_bias=0.02)
EXACT_IMU_FT = dataclasses.replace(SensorNoise(), **{f"{k}{b}": 0.0 for k in ("orientation", "gyro", "accelerometer", "force", "torque")
                                                     for b in ("", "_bias")})
CHANNELS = {  # channel -> the SensorNoise field of its σ
    "q": "encoder", "dq": "velocity", "pelvis_orientation": "orientation", "pelvis_gyro": "gyro",
    "pelvis_accelerometer": "accelerometer", "torso_orientation": "orientation", "torso_gyro": "gyro",
    "left_force": "force", "right_force": "force", "left_torque": "torque", "right_torque": "torque",
}


@pytest.fixture(scope="module")
def world():
    return build_world("flat")


def rotation_vector(q_true: np.ndarray, q_measured: np.ndarray) -> np.ndarray:
    """r with q_measured = q_true ⊗ exp(½ r)."""
    conjugate, d = np.empty(4), np.empty(4)
    mujoco.mju_negQuat(conjugate, q_true)
    mujoco.mju_mulQuat(d, conjugate, q_measured)
    d *= np.sign(d[0])
    vector = np.linalg.norm(d[1:])
    return 2.0 * np.arctan2(vector, d[0]) * d[1:] / vector if vector > 0 else np.zeros(3)


def errors(sim: Simulator) -> dict[str, np.ndarray]:
    """Each channel's error, sensed minus exact, for one call of ``sense()`` (the state is not stepped)."""
    p = sim.sense()
    out = {"q": p.q - sim.data.qpos[sim._qpos], "dq": p.dq - sim.data.qvel[sim._qvel],
           "pelvis_orientation": rotation_vector(sim.sensor("pelvis_imu:orientation"), p.pelvis_orientation),
           "torso_orientation": rotation_vector(sim.sensor("torso_imu:orientation"), p.torso_orientation),
           "pelvis_gyro": p.pelvis_gyro - sim.sensor("pelvis_imu:gyro"), "torso_gyro": p.torso_gyro - sim.sensor("torso_imu:gyro"),
           "pelvis_accelerometer": p.pelvis_accelerometer - sim.sensor("pelvis_imu:accelerometer")}
    for s in sim.sides:
        out[f"{s}_force"] = p.foot_force[s] - sim.sensor(f"{s}_foot_ft:force")
        out[f"{s}_torque"] = p.foot_torque[s] - sim.sensor(f"{s}_foot_ft:torque")
    return out


def sampled(sim: Simulator, n: int) -> dict[str, np.ndarray]:
    samples = [errors(sim) for _ in range(n)]
    return {k: np.array([s[k] for s in samples]) for k in samples[0]}


def test_each_channel_has_its_white_noise_about_a_constant_bias(world):
    sim = Simulator(world, seed=11, sensor_noise=BIASED)
    n = 1500
    for channel, e in sampled(sim, n).items():
        sigma = getattr(BIASED, CHANNELS[channel])
        assert e.std(axis=0).mean() == pytest.approx(sigma, rel=0.05), channel
        assert np.all(np.abs(e.std(axis=0) - sigma) < 0.1 * sigma), channel
        # the bias: constant over the run, what the mean converges to (checked against the drawn value)
        bias = {"q": sim._encoder_bias, "dq": sim._velocity_bias}.get(channel)
        if bias is not None:
            assert np.all(np.abs(e.mean(axis=0) - bias) < 5 * sigma / np.sqrt(n)), channel


def test_the_biases_are_drawn_once_per_run_with_the_declared_spread(world):
    sim = Simulator(world, seed=0, sensor_noise=BIASED)
    means = {k: [] for k in CHANNELS}
    n = 40
    for seed in range(150):
        sim._init_sensor_noise(seed)  # a fresh run's biases, without recompiling the world
        for channel, e in sampled(sim, n).items():
            means[channel].append(e.mean(axis=0))
    for channel, m in means.items():
        field = CHANNELS[channel]
        sigma, sigma_b = getattr(BIASED, field), getattr(BIASED, f"{field}_bias")
        # the mean of n samples of one run: its bias, plus the white noise's mean (σ/√n)
        assert np.std(m) == pytest.approx(np.hypot(sigma_b, sigma / np.sqrt(n)), rel=0.15), channel
        assert abs(np.mean(m)) < 0.2 * sigma_b, channel


def test_the_fast_pelvis_imu_path_has_the_same_noise_and_bias(world):
    sim = Simulator(world, seed=5)
    noise, n = sim.sensor_noise, 1000
    reads = [sim.sense_pelvis_imu() for _ in range(n)]
    accelerometer = np.array([a for a, _ in reads]) - sim.sensor("pelvis_imu:accelerometer")
    orientation = np.array([rotation_vector(sim.sensor("pelvis_imu:orientation"), q) for _, q in reads])
    assert accelerometer.std(axis=0) == pytest.approx(np.full(3, noise.accelerometer), rel=0.1)
    assert orientation.std(axis=0) == pytest.approx(np.full(3, noise.orientation), rel=0.1)
    through_sense = sampled(sim, n)  # the same sensor: the same bias
    for e, channel in ((accelerometer, "pelvis_accelerometer"), (orientation, "pelvis_orientation")):
        sigma = getattr(noise, CHANNELS[channel])
        assert np.all(np.abs(e.mean(axis=0) - through_sense[channel].mean(axis=0)) < 5 * sigma * np.sqrt(2 / n))


def test_sensing_is_reproducible_from_the_seed(world):
    a, b, c = (Simulator(world, seed=s) for s in (3, 3, 4))
    for _ in range(NOISE_BLOCK + 20):  # across a block's end
        ea, eb, ec = errors(a), errors(b), errors(c)
        np.testing.assert_array_equal(a.sense_pelvis_imu()[1], b.sense_pelvis_imu()[1])
        assert all(np.array_equal(ea[k], eb[k]) for k in ea)
        assert not any(np.array_equal(ea[k], ec[k]) for k in ea)


@pytest.mark.parametrize("quiet", [SensorNoise().scaled(0.0), "noise=0"])
def test_zero_noise_makes_every_sensor_exact(world, quiet):
    sim = Simulator(build_world("flat", [quiet]), seed=2) if isinstance(quiet, str) else Simulator(world, seed=2, sensor_noise=quiet)
    assert all(v == 0.0 for v in sim.sensor_noise.as_dict().values())
    for _ in range(3):
        assert all(np.array_equal(e, np.zeros_like(e)) for e in errors(sim).values())
        accelerometer, orientation = sim.sense_pelvis_imu()
        np.testing.assert_array_equal(accelerometer, sim.sensor("pelvis_imu:accelerometer"))
        np.testing.assert_array_equal(orientation, sim.sensor("pelvis_imu:orientation"))
        sim.step(np.zeros(len(sim.joints)))


def test_noise_perturbation_scales_every_channel():
    assert build_world("flat", ["noise=0.002"]).sensor_noise == SensorNoise().scaled(2.0)
    explicit = build_world("flat", ["noise=0.002,velocity=0.01"]).sensor_noise
    assert explicit == dataclasses.replace(SensorNoise().scaled(2.0), velocity=0.01)
    assert build_world("flat", ["noise=0.001"]).sensor_noise == SensorNoise()
    # the same seed's errors, twice as large on every channel (the draws are σ times the same standard normals)
    one, two = Simulator(build_world("flat"), seed=8), Simulator(build_world("flat", ["noise=0.002"]), seed=8)
    for _ in range(5):
        e1, e2 = errors(one), errors(two)
        for channel in CHANNELS:
            np.testing.assert_allclose(e2[channel], 2.0 * e1[channel], rtol=1e-6, atol=1e-12, err_msg=channel)


def test_orientations_stay_unit_quaternions_under_large_noise():
    sim = Simulator(build_world("flat", ["noise=0.1"]), seed=1)  # orientation σ 0.2 rad, bias σ 0.3 rad
    for _ in range(NOISE_BLOCK + 10):
        p = sim.sense()
        for q in (p.pelvis_orientation, p.torso_orientation, sim.sense_pelvis_imu()[1]):
            assert abs(np.linalg.norm(q) - 1.0) < 1e-12
    r = np.array([[0.0, 0.0, 0.0], [1e-9, 0, 0], [0.3, -0.2, 0.1], [0.0, 0.0, np.pi]])
    np.testing.assert_allclose(rotation_quaternions(r)[:, 0], np.cos(np.linalg.norm(r, axis=1) / 2))
    np.testing.assert_allclose(rotation_quaternions(r)[3], [0.0, 0.0, 0.0, 1.0], atol=1e-15)


def test_the_joint_stream_is_unchanged_by_the_imu_and_ft_noise(world):
    noisy, exact = Simulator(world, seed=6), Simulator(world, seed=6, sensor_noise=EXACT_IMU_FT)
    assert noisy._other_noise.active and not exact._other_noise.active and not exact._pelvis_imu_noise.active
    for k in range(2 * NOISE_BLOCK + 5):
        if k % 10 == 0:  # a walker's tick: everything, else the fast paths
            pn, pe = noisy.sense(), exact.sense()
            q_noisy, q_exact = (pn.q, pn.dq), (pe.q, pe.dq)
        else:
            q_noisy, q_exact = noisy.sense_joints(), exact.sense_joints()
            noisy.sense_pelvis_imu(), exact.sense_pelvis_imu()
        for a, b in zip(q_noisy, q_exact):
            np.testing.assert_array_equal(a, b)
    # ... and it is the stream of one encoder and one velocity draw per channel per read, from default_rng(seed)
    sim, rng = Simulator(world, seed=6), np.random.default_rng(6)
    for _ in range(3):
        q, dq = sim.sense_joints()
        np.testing.assert_array_equal(q, sim.data.qpos[sim._qpos] + rng.normal(0.0, 1e-3, len(sim.joints)))
        np.testing.assert_array_equal(dq, sim.data.qvel[sim._qvel] + rng.normal(0.0, 0.01, len(sim.joints)))


def test_overrides_and_the_worlds_read_only_view(world):
    assert world.encoder_noise == 1e-3 and world.velocity_noise == 0.01
    with pytest.raises(AttributeError):
        world.encoder_noise = 0.5
    sim = Simulator(world, encoder_noise=0.004, sensor_noise=SensorNoise(gyro=0.3))
    assert sim.encoder_noise == 0.004 and sim.sensor_noise.gyro == 0.3 and sim.velocity_noise == 0.01
    assert Simulator(world).sensor_noise == world.sensor_noise
    assert json.loads(json.dumps(SensorNoise().as_dict()))["force_bias"] == 2.0
    # sensor(name) stays exact: ground truth for logs
    np.testing.assert_array_equal(sim.sensor("pelvis_imu:gyro"), sim.data.sensordata[sim._sensor["pelvis_imu:gyro"]])


@pytest.mark.parametrize("field, value", [("gyro", -0.1), ("force_bias", -1.0), ("orientation", float("nan")),
                                          ("encoder", float("inf")), ("torque", "big")])
def test_bad_noise_values_are_named(field, value):
    with pytest.raises(ValueError, match=f"SensorNoise.{field} must be a finite standard deviation >= 0"):
        SensorNoise(**{field: value})


def test_bad_scale_factor_is_refused():
    with pytest.raises(ValueError, match="factor must be finite and >= 0"):
        SensorNoise().scaled(-2.0)


def test_amputated_side_has_no_ft_noise_channel():
    sim = Simulator(build_world("flat", ["amputate=left"]), seed=1)
    p = sim.sense()
    assert set(p.foot_force) == {"right"} and set(p.foot_torque) == {"right"}
    assert not np.array_equal(p.foot_force["right"], sim.sensor("right_foot_ft:force"))
