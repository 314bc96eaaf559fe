"""Generate the primitive-geometry MJCF of Valkyrie from :mod:`aihgm.body.valkyrie_table` with ``mujoco.MjSpec``.

The generated XML is committed as ``models/valkyrie/valkyrie.xml``; ``python -m aihgm.body.valkyrie_mjcf`` rewrites
it and a test fails when the committed file drifts from what this module writes.

Modelling choices (no meshes): a box for the pelvis and the torso, capsules along each limb segment, the foot and
sole boxes of the original, a sphere at each palm point. Inertial properties come from the table, never from the
geometry. Self-collision is off (``contype``/``conaffinity`` bits); the robot collides with the world. Every
joint is driven by a torque motor clipped at its effort limit, and carries its velocity limit as joint user datum
0 (the simulator's drives deliver no torque that would speed a joint up beyond it); joints carry the paper's viscous damping (0.1
N·m·s/rad) and a reflected rotor inertia (``armature``) standing in for the series-elastic drive.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from aihgm.body import valkyrie_table as table

TIMESTEP = 0.002  # s, 500 Hz
SPAWN_HEIGHT = 1.175  # m, pelvis height in the zero pose with the soles on the ground (paper)
ARMATURE = 0.05  # kg·m², reflected rotor inertia per joint

# Collision bits: robot geoms collide with the world but not with one another.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 3

# Capsule radii (m), chosen so the forearms can squeeze a box and the legs clear each other in a gait.
RADIUS = {"thigh": 0.07, "shank": 0.055, "shoulder": 0.05, "upper_arm": 0.05, "forearm": 0.045, "palm": 0.05}

MODEL_PATH = Path(__file__).resolve().parents[2] / "models" / "valkyrie" / "valkyrie.xml"


def _capsule(body, name, start, end, radius, rgba=(0.75, 0.75, 0.78, 1.0), friction=None):
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*start, *end], size=[radius, 0, 0], rgba=rgba)
    _robot_contact(geom, friction)
    return geom


def _box(body, name, full_size, pos, rgba=(0.85, 0.85, 0.88, 1.0), friction=None):
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[s / 2 for s in full_size], pos=list(pos), rgba=rgba)
    _robot_contact(geom, friction)
    return geom


def _robot_contact(geom, friction):
    geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    geom.mass = 0.0
    if friction is not None:
        geom.friction = [friction, 0.005, 0.0001]


def _set_inertial(body, link: table.Link):
    body.mass = link.mass
    body.ipos = list(link.com)
    body.fullinertia = list(link.inertia)
    body.explicitinertial = True


def _add_geometry(bodies: dict) -> None:
    """Primitive shapes per link (positions in the link frame)."""
    _box(bodies["pelvis"], "pelvis_box", (0.2, 0.3, 0.16), (-0.01, 0.0, -0.05))
    _box(bodies["torso"], "torso_box", (0.28, 0.36, 0.44), (-0.08, 0.0, 0.2), rgba=(0.9, 0.9, 0.92, 1.0))
    head_in_neck = np.sum([f.origin for f in table.FIXED if f.name in ("neckYawLink", "upperNeckPitchLink", "head")], axis=0)
    _capsule(bodies["lowerNeckPitchLink"], "neck", (0, 0, 0), tuple(head_in_neck), 0.045, rgba=(0.3, 0.3, 0.33, 1.0))
    _box(bodies["head"], "head_box", (0.131, 0.12, 0.059), (-0.050, 0.0, -0.002), rgba=(0.2, 0.2, 0.22, 1.0))
    _box(bodies["head"], "head_top_box", (0.047, 0.12, 0.118), (-0.093, 0.0, 0.087), rgba=(0.2, 0.2, 0.22, 1.0))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        joint = {j.name: j for j in table.JOINTS}
        _capsule(bodies[f"{side}HipPitchLink"], f"{side}_thigh", (0, 0, 0), joint[f"{side}KneePitch"].origin, RADIUS["thigh"])
        _capsule(bodies[f"{side}KneePitchLink"], f"{side}_shank", (0, 0, 0), joint[f"{side}AnklePitch"].origin, RADIUS["shank"])
        foot = bodies[f"{side}Foot"]
        _box(foot, f"{side}_foot", *table.FOOT_BOX, rgba=(0.3, 0.3, 0.35, 1.0), friction=table.FOOT_FRICTION)
        _box(foot, f"{side}_sole", *table.SOLE_BOX, rgba=(0.1, 0.1, 0.1, 1.0), friction=table.FOOT_FRICTION)
        _capsule(bodies[f"{side}ShoulderPitchLink"], f"{side}_shoulder", (0, 0, 0), joint[f"{side}ShoulderRoll"].origin, RADIUS["shoulder"])
        _capsule(bodies[f"{side}ShoulderYawLink"], f"{side}_upper_arm", (0, 0, 0), joint[f"{side}ElbowPitch"].origin, RADIUS["upper_arm"])
        palm = table.HAND_OFFSET[side]
        elbow = bodies[f"{side}ElbowPitchLink"]
        _capsule(elbow, f"{side}_forearm", (0, 0, 0), palm, RADIUS["forearm"], friction=table.HAND_FRICTION)
        hand = elbow.add_geom(name=f"{side}_palm", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RADIUS["palm"], 0, 0], pos=list(palm),
                              rgba=(0.2, 0.2, 0.22, 1.0))
        _robot_contact(hand, table.HAND_FRICTION)
        assert sign  # left/right only name the geometry here


def _add_sensors(spec: mujoco.MjSpec, bodies: dict) -> None:
    S = mujoco.mjtSensor
    for joint in table.JOINTS:
        spec.add_sensor(name=f"q:{joint.name}", type=S.mjSENS_JOINTPOS, objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=joint.name)
    for joint in table.JOINTS:
        spec.add_sensor(name=f"dq:{joint.name}", type=S.mjSENS_JOINTVEL, objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=joint.name)
    for imu, body, pos in (("pelvis_imu", "pelvis", table.PELVIS_IMU), ("torso_imu", "torso", table.TORSO_IMU)):
        bodies[body].add_site(name=imu, pos=list(pos), size=[0.01, 0, 0])
        site = dict(objtype=mujoco.mjtObj.mjOBJ_SITE, objname=imu)
        spec.add_sensor(name=f"{imu}:orientation", type=S.mjSENS_FRAMEQUAT, **site)
        spec.add_sensor(name=f"{imu}:gyro", type=S.mjSENS_GYRO, **site)
        spec.add_sensor(name=f"{imu}:accelerometer", type=S.mjSENS_ACCELEROMETER, **site)
    for side in ("left", "right"):
        foot = f"{side}_foot_ft"
        bodies[f"{side}Foot"].add_site(name=foot, pos=[0, 0, 0], size=[0.01, 0, 0])
        spec.add_sensor(name=f"{foot}:force", type=S.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=foot)
        spec.add_sensor(name=f"{foot}:torque", type=S.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=foot)
        hand = f"{side}_hand"
        bodies[f"{side}ElbowPitchLink"].add_site(name=hand, pos=list(table.HAND_OFFSET[side]), size=[0.01, 0, 0])
        spec.add_sensor(name=f"{hand}:position", type=S.mjSENS_FRAMEPOS, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=hand)
        bodies[f"{side}Foot"].add_site(name=f"{side}_sole_centre", pos=[0.0189, 0.0, -table.SOLE_DEPTH], size=[0.01, 0, 0])


def valkyrie_spec() -> mujoco.MjSpec:
    """The robot alone (no floor) as an ``MjSpec``: free-floating pelvis, 23 torque-driven hinges, sensors."""
    spec = mujoco.MjSpec()
    spec.modelname = "valkyrie"
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO
    spec.nuser_jnt = 1  # joint user datum 0: the velocity limit (rad/s), enforced by the simulator's drives

    pelvis = spec.worldbody.add_body(name="pelvis", pos=[0.0, 0.0, SPAWN_HEIGHT])
    pelvis.add_freejoint(name="floating_base")
    _set_inertial(pelvis, table.LINKS["pelvis"])
    bodies = {"pelvis": pelvis}
    for joint in table.JOINTS:
        child = bodies[joint.parent].add_body(name=joint.child, pos=list(joint.origin))
        _set_inertial(child, table.LINKS[joint.child])
        hinge = child.add_joint(name=joint.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(joint.axis),
                                range=[joint.lower, joint.upper], armature=ARMATURE)
        hinge.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        hinge.damping = np.array([table.JOINT_DAMPING, 0.0, 0.0])
        hinge.userdata = [joint.velocity]
        bodies[joint.child] = child
    for frame in table.FIXED:
        body = bodies[frame.parent].add_body(name=frame.name, pos=list(frame.origin))
        _set_inertial(body, table.LINKS[frame.name])
        bodies[frame.name] = body
    _add_geometry(bodies)
    _add_sensors(spec, bodies)
    for joint in table.JOINTS:
        spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          ctrlrange=[-joint.effort, joint.effort], ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
                          gear=[1, 0, 0, 0, 0, 0])
    return spec


def valkyrie_xml() -> str:
    """The robot's MJCF text, exactly as committed under ``models/valkyrie/``."""
    spec = valkyrie_spec()
    spec.compile()
    return spec.to_xml()


def write_model(path: Path = MODEL_PATH) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(valkyrie_xml())
    return path


if __name__ == "__main__":
    print(write_model())
