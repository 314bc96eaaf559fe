"""The body: NASA's Valkyrie as a parameter table, its generated MJCF, and Pinocchio's model of it."""

from __future__ import annotations

import mujoco
import numpy as np

from aihgm.body import valkyrie_table as table
from aihgm.body.valkyrie_mjcf import MODEL_PATH, valkyrie_spec

ROBOTS = ("valkyrie",)
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in table.JOINTS)


def geometry_extent_z(model: mujoco.MjModel, data: mujoco.MjData, root: int = 1) -> tuple[float, float]:
    """Lowest and highest world z of the geometry below body ``root`` (boxes by corners, round shapes by radius)."""
    lows, highs = [], []
    for g in range(model.ngeom):
        if model.body_rootid[model.geom_bodyid[g]] != root:
            continue
        centre, rot, size = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), model.geom_size[g]
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size
            z = centre[2] + corners @ rot[2]
            lows.append(z.min()), highs.append(z.max())
        else:
            half = size[1] if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0
            ends = centre[2] + np.array([-1, 1]) * half * rot[2, 2]
            lows.append(ends.min() - size[0]), highs.append(ends.max() + size[0])
    return float(min(lows)), float(max(highs))


def describe(name: str = "valkyrie") -> dict:
    """Masses, height, joints with limits, and sensors of a robot model (``aihgm model show``)."""
    if name not in ROBOTS:
        raise ValueError(f"unknown robot {name!r}; known robots: {', '.join(ROBOTS)}")
    model = valkyrie_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    zero_low, zero_high = geometry_extent_z(model, data)
    for joint, angle in table.NOMINAL_POSE.items():
        data.joint(joint).qpos[0] = angle
    mujoco.mj_kinematics(model, data)
    low, high = geometry_extent_z(model, data)
    joints = []
    for j in table.JOINTS:
        joint = model.joint(j.name)
        joints.append({"name": j.name, "lower": float(joint.range[0]), "upper": float(joint.range[1]),
                       "effort": float(model.actuator(j.name).ctrlrange[1]), "velocity": float(model.jnt_user[joint.id, 0])})
    sensors = [{"name": model.sensor(i).name, "type": mujoco.mjtSensor(model.sensor_type[i]).name.removeprefix("mjSENS_").lower(),
                "dim": int(model.sensor_dim[i])} for i in range(model.nsensor)]
    return {
        "name": name,
        "total_mass_kg": round(float(model.body_mass.sum()), 4),
        "height_m": round(high - low, 4),
        "height_note": "top of the head above the lowest point of the soles in the nominal standing pose",
        "zero_pose_height_m": round(zero_high - zero_low, 4),
        "timestep_s": float(model.opt.timestep),
        "n_joints": len(joints),
        "joints": joints,
        "sensors": sensors,
        "limits_source": "val_description URDF values (Table S1 of the seed paper rounds them)",
        "model_file": str(MODEL_PATH.relative_to(MODEL_PATH.parents[2])),
    }
