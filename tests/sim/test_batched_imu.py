"""The 500 Hz path's batched pelvis IMU: recorded exact, its noise added per tick, integrated at once, equals the
samples one by one (the same noise draws in the same order)."""

import numpy as np

from aihgm.components.locomotion import WalkParams, make_estimator
from aihgm.components.locomotion.leg_ik import RobotKinematics
from aihgm.sim.simulator import Simulator
from aihgm.worlds import build_world


def test_a_ticks_imu_samples_at_once_equal_them_one_by_one():
    one, batched = (Simulator(build_world("flat", ["noise=0.003"]), seed=3) for _ in range(2))
    e1, e2 = (make_estimator(RobotKinematics(one.joints), WalkParams()) for _ in range(2))
    for _ in range(7):  # seven ticks of 19 samples: across the noise block's refill (100 samples)
        rows, singles = np.zeros((19, 7)), []
        for i in range(19):
            for sim in (one, batched):
                sim.step(np.zeros(len(sim.joints)))
            accelerometer, orientation = one.sense_pelvis_imu()
            singles.append(np.concatenate([accelerometer, orientation]))
            e1.imu_sample(accelerometer, orientation, 0.002)
            batched.record_pelvis_imu(rows[i])
        sensed = batched.sensed_pelvis_imu(rows)
        np.testing.assert_allclose(sensed, np.array(singles), rtol=0, atol=1e-15)
        e2.imu_samples(sensed[:, :3], sensed[:, 3:], 0.002)
        (dv1, t1), (dv2, t2) = e1.integrated, e2.integrated
        np.testing.assert_allclose(dv2, dv1, rtol=0, atol=1e-14)
        assert abs(t1 - t2) < 1e-15
        for a, b in zip(one.sense_pelvis_imu(), batched.sense_pelvis_imu()):  # the stream goes on in step
            np.testing.assert_array_equal(a, b)
