"""NASA Valkyrie: the parameter table from which the project's primitive-geometry model is generated.

Numbers are those of NASA's public ``val_description`` (the URDF the seed paper's simulation used): joint
origins, axes, position / effort / velocity limits, link masses, centres of mass and inertias. Limits are the
URDF values, of which Table S1 of the seed paper is the rounding. Frames: x forward, y left, z up; metres,
kilograms, radians; all joint ``rpy`` are zero; the zero pose is a T-pose (arms straight out sideways).

Only the 23 joints the paper moves are kept (3 torso, 4 per arm, 6 per leg); the neck, head and sensor links are
rigidly fixed to the torso and the centre-of-pressure frames to the feet.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Joint:
    """A hinge joint: the child link's frame sits at ``origin`` in the parent's frame and turns about ``axis``."""

    name: str
    parent: str
    child: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    effort: float  # N·m
    velocity: float  # rad/s


@dataclass(frozen=True)
class Link:
    """A rigid link: mass (kg), centre of mass in the link frame and inertia about it (kg·m²)."""

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]  # ixx iyy izz ixy ixz iyz


@dataclass(frozen=True)
class FixedFrame:
    """A link rigidly attached to its parent at ``origin`` (no joint)."""

    name: str
    parent: str
    origin: tuple[float, float, float]


def _j(name, parent, child, xyz, axis, lower, upper, effort, velocity):
    return Joint(name, parent, child, xyz, axis, lower, upper, effort, velocity)


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)

# Ordered parent-before-child. Legs first (as a walking controller reads them), then torso, then arms.
JOINTS: tuple[Joint, ...] = (
    _j("leftHipYaw", "pelvis", "leftHipYawLink", (0.0, 0.1016, -0.1853), Z, -0.4141, 1.1000, 190, 5.89),
    _j("leftHipRoll", "leftHipYawLink", "leftHipRollLink", (0.0, 0.0, 0.0), X, -0.4670, 0.5515, 350, 7.0),
    _j("leftHipPitch", "leftHipRollLink", "leftHipPitchLink", (0.0, 0.0, -0.0609), Y, -2.4200, 1.6190, 350, 6.11),
    _j("leftKneePitch", "leftHipPitchLink", "leftKneePitchLink", (0.0001, 0.0361, -0.4310), Y, -0.0830, 2.0570, 350, 6.11),
    _j("leftAnklePitch", "leftKneePitchLink", "leftAnklePitchLink", (-0.0102, 0.0, -0.4063), Y, -0.9300, 0.6500, 205, 11.0),
    _j("leftAnkleRoll", "leftAnklePitchLink", "leftFoot", (0.0, 0.0, 0.0), X, -0.4000, 0.4000, 205, 11.0),
    _j("rightHipYaw", "pelvis", "rightHipYawLink", (0.0, -0.1016, -0.1853), Z, -1.1000, 0.4141, 190, 5.89),
    _j("rightHipRoll", "rightHipYawLink", "rightHipRollLink", (0.0, 0.0, 0.0), X, -0.5515, 0.4670, 350, 7.0),
    _j("rightHipPitch", "rightHipRollLink", "rightHipPitchLink", (0.0, 0.0, -0.0609), Y, -2.4200, 1.6190, 350, 6.11),
    _j("rightKneePitch", "rightHipPitchLink", "rightKneePitchLink", (0.0001, -0.0361, -0.4310), Y, -0.0830, 2.0570, 350, 6.11),
    _j("rightAnklePitch", "rightKneePitchLink", "rightAnklePitchLink", (-0.0102, 0.0, -0.4063), Y, -0.9300, 0.6500, 205, 11.0),
    _j("rightAnkleRoll", "rightAnklePitchLink", "rightFoot", (0.0, 0.0, 0.0), X, -0.4000, 0.4000, 205, 11.0),
    _j("torsoYaw", "pelvis", "torsoYawLink", (0.0, 0.0, 0.0), Z, -1.3290, 1.1810, 190, 5.89),
    _j("torsoPitch", "torsoYawLink", "torsoPitchLink", (0.0419, 0.0, 0.0), Y, -0.1300, 0.6660, 150, 9.0),
    _j("torsoRoll", "torsoPitchLink", "torso", (0.0, 0.0, 0.0203), X, -0.2300, 0.2550, 150, 9.0),
    _j("leftShoulderPitch", "torso", "leftShoulderPitchLink", (-0.0316, 0.0, 0.2984), Y, -2.8500, 2.0000, 190, 5.89),
    _j("leftShoulderRoll", "leftShoulderPitchLink", "leftShoulderRollLink", (0.0, 0.2499, 0.0), X, -1.5190, 1.2660, 190, 5.89),
    _j("leftShoulderYaw", "leftShoulderRollLink", "leftShoulderYawLink", (0.0, 0.0, 0.0), Y, -3.1000, 2.1800, 65, 11.5),
    _j("leftElbowPitch", "leftShoulderYawLink", "leftElbowPitchLink", (0.0254, 0.3300, 0.0), Z, -2.1740, 0.1200, 65, 11.5),
    _j("rightShoulderPitch", "torso", "rightShoulderPitchLink", (-0.0316, 0.0, 0.2984), Y, -2.8500, 2.0000, 190, 5.89),
    _j("rightShoulderRoll", "rightShoulderPitchLink", "rightShoulderRollLink", (0.0, -0.2499, 0.0), X, -1.2660, 1.5190, 190, 5.89),
    _j("rightShoulderYaw", "rightShoulderRollLink", "rightShoulderYawLink", (0.0, 0.0, 0.0), Y, -3.1000, 2.1800, 65, 11.5),
    _j("rightElbowPitch", "rightShoulderYawLink", "rightElbowPitchLink", (0.0254, -0.3300, 0.0), Z, -0.1200, 2.1740, 65, 11.5),
)

FIXED: tuple[FixedFrame, ...] = (
    FixedFrame("lowerNeckPitchLink", "torso", (0.0204, 0.0, 0.3385)),
    FixedFrame("neckYawLink", "lowerNeckPitchLink", (-0.0519, 0.0, 0.0)),
    FixedFrame("upperNeckPitchLink", "neckYawLink", (-0.06, 0.0, 0.196)),
    FixedFrame("head", "upperNeckPitchLink", (0.1836, 0.0, 0.0754)),
    FixedFrame("hokuyo_link", "head", (0.0, 0.0, 0.0)),
    FixedFrame("leftCOP_Frame", "leftFoot", (0.0189, 0.0, -0.0783)),
    FixedFrame("rightCOP_Frame", "rightFoot", (0.0189, 0.0, -0.0783)),
)


def _l(name, mass, com, ixx, iyy, izz, ixy, ixz, iyz):
    return Link(name, mass, com, (ixx, iyy, izz, ixy, ixz, iyz))


LINKS: dict[str, Link] = {link.name: link for link in (
    _l("pelvis", 8.220, (-0.0053, -0.0035, -0.0036), 0.1187, 0.09796, 0.08385, -0.0001435, 0.003271, 0.00216),
    _l("torsoYawLink", 0.500, (0.0, 0.0, -0.0100), 0.0006084, 0.0006203, 0.001078, -1.172e-06, 1.647e-06, -2.33e-07),
    _l("torsoPitchLink", 0.100, (0.0, 0.0, 0.0050), 3.032e-05, 2.127e-05, 2.829e-05, 0, -1.145e-06, 0),
    _l("torso", 39.470, (-0.0955, -0.0033, 0.2431), 0.8733, 1.011, 0.7784, 9.956e-05, 0.06135, 0.001818),
    _l("lowerNeckPitchLink", 1.050, (-0.0200, 0.0, 0.0400), 0.001471, 0.001852, 0.0008321, -0.000126, 0.0006325, 0.000243),
    _l("neckYawLink", 1.400, (-0.0300, -0.0100, 0.1500), 0.001998, 0.00292, 0.00212, -0.0001801, 0.0007237, 0.0002465),
    _l("upperNeckPitchLink", 3.890, (0.1009, 0.0058, 0.0348), 0.03985, 0.04142, 0.03684, -0.0004704, -0.00283, -0.0007826),
    _l("head", 1.420, (-0.0755, 0.0, 0.0277), 0.003969, 0.004118, 0.003524, -1.58e-06, -0.0008929, -6.842e-07),
    _l("hokuyo_link", 0.058, (0.0324, 0.0004, -0.0042), 3.717e-05, 4.241e-05, 4.167e-05, 4.993e-08, 1.102e-05, -9.817e-09),
    _l("rightShoulderPitchLink", 2.650, (0.0120, -0.2510, 0.0), 0.01372, 0.0105, 0.01481, 0, 0, 0),
    _l("rightShoulderRollLink", 3.970, (0.0085, -0.0207, -0.0011), 0.0146, 0.006452, 0.01685, -0.0006676, 3.629e-05, 8.283e-05),
    _l("rightShoulderYawLink", 3.085, (-0.0043, -0.2098, -0.0073), 0.03936, 0.004906, 0.04188, 0.007827, 0.0007539, -0.002724),
    _l("rightElbowPitchLink", 6.030, (-0.0100, -0.1300, 0.0196), 0.01176, 0.005072, 0.01137, -0.001301, -0.0007271, -0.001695),
    _l("leftShoulderPitchLink", 2.650, (-0.0120, 0.2510, 0.0), 0.01372, 0.0105, 0.01481, 0, 0, 0),
    _l("leftShoulderRollLink", 3.970, (-0.0085, 0.0207, -0.0011), 0.0146, 0.006452, 0.01685, -0.0006676, -3.629e-05, -8.283e-05),
    _l("leftShoulderYawLink", 3.085, (-0.0043, 0.2098, 0.0073), 0.03936, 0.004906, 0.04188, -0.007827, -0.0007539, 0.002724),
    _l("leftElbowPitchLink", 6.030, (-0.0100, 0.1300, 0.0196), 0.01176, 0.005072, 0.01137, 0.001301, -0.0007271, 0.001695),
    _l("rightHipYawLink", 2.390, (0.0218, 0.0013, 0.0387), 0.01726, 0.01487, 0.01124, 0, 0, 0),
    _l("rightHipRollLink", 3.665, (0.0130, -0.0076, -0.0159), 0.005979, 0.009373, 0.008193, 0.0002348, 0.000554, -0.000779),
    _l("rightHipPitchLink", 10.200, (0.0167, -0.0914, -0.2079), 0.2408, 0.2569, 0.02328, -3.591e-05, 0.003699, 0.001333),
    _l("rightKneePitchLink", 6.200, (-0.0222, 0.0017, -0.1894), 0.08694, 0.09158, 0.01402, 9.929e-05, 0.0005732, 0.0003137),
    _l("rightAnklePitchLink", 0.030, (0.0, 0.0, 0.0), 4.377e-06, 4.322e-06, 7.015e-06, 0, 0, 0),
    _l("rightFoot", 2.270, (0.0377, 0.0052, -0.0476), 0.006239, 0.01779, 0.02077, 0.0002172, 0.001341, -0.0001877),
    _l("leftHipYawLink", 2.390, (0.0218, -0.0013, 0.0387), 0.01726, 0.01487, 0.01124, 0, 0, 0),
    _l("leftHipRollLink", 3.665, (0.0130, 0.0076, -0.0159), 0.005979, 0.009373, 0.008193, -0.0002348, 0.000554, 0.000779),
    _l("leftHipPitchLink", 10.200, (0.0167, 0.0914, -0.2079), 0.2408, 0.2569, 0.02328, 3.591e-05, 0.003699, -0.001333),
    _l("leftKneePitchLink", 6.200, (-0.0222, 0.0017, -0.1894), 0.08694, 0.09158, 0.01402, 9.929e-05, 0.0005732, 0.0003137),
    _l("leftAnklePitchLink", 0.030, (0.0, 0.0, 0.0), 4.377e-06, 4.322e-06, 7.015e-06, 0, 0, 0),
    _l("leftFoot", 2.270, (0.0377, 0.0052, -0.0476), 0.006239, 0.01779, 0.02077, 0.0002172, 0.001341, -0.0001877),
    _l("leftCOP_Frame", 0.100, (0.0, 0.0, 0.0), 8.333e-05, 8.333e-05, 0.000125, 0, 0, 0),
    _l("rightCOP_Frame", 0.100, (0.0, 0.0, 0.0), 8.333e-05, 8.333e-05, 0.000125, 0, 0, 0),
)}

# Palm points (hand targets) in the elbow-pitch link; the pelvis IMU in the pelvis; the torso IMU in the torso.
HAND_OFFSET = {"right": (-0.03, -0.37, 0.0), "left": (-0.03, 0.37, 0.0)}
PELVIS_IMU = (0.0, 0.0, -0.1082)
TORSO_IMU = (-0.0955, 0.0, 0.2431)  # at the torso's centre of mass (the real IMU's mount is not in the table)

# Foot contact boxes (full sizes, centre in the foot frame): the sole's bottom is 0.092 m below the ankle.
FOOT_BOX = ((0.27, 0.16, 0.064), (0.045, 0.0, -0.056))
SOLE_BOX = ((0.27, 0.16, 0.004), (0.045, 0.0, -0.090))
SOLE_DEPTH = 0.092

# The nominal standing pose of the paper's walking model (VALKYRIE.md); pelvis spawned at 1.175 m in the zero pose.
NOMINAL_POSE: dict[str, float] = {
    "rightHipYaw": 0.0, "rightHipRoll": -0.1, "rightHipPitch": -0.45, "rightKneePitch": 0.944,
    "rightAnklePitch": -0.527, "rightAnkleRoll": 0.1,
    "leftHipYaw": 0.0, "leftHipRoll": 0.1, "leftHipPitch": -0.45, "leftKneePitch": 0.944,
    "leftAnklePitch": -0.527, "leftAnkleRoll": -0.1,
    "torsoYaw": 0.0, "torsoPitch": 0.0, "torsoRoll": 0.0,
    "rightShoulderPitch": 0.30, "rightShoulderRoll": 1.25, "rightShoulderYaw": 0.0, "rightElbowPitch": 0.785,
    "leftShoulderPitch": 0.30, "leftShoulderRoll": -1.25, "leftShoulderYaw": 0.0, "leftElbowPitch": -0.785,
}

# The paper's simulation: foot/ground friction 1.5, hand/box friction 2.0, joint damping 0.1 N·m·s/rad.
FOOT_FRICTION = 1.5
HAND_FRICTION = 2.0
JOINT_DAMPING = 0.1
