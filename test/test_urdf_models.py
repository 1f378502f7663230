"""The shipped robot descriptions: they load, and their arms are what their comments say.

Pepper's right arm is checked against the joint table of urdf/pepper.urdf (SoftBank's
numbers) with forward kinematics written out here in numpy; Elenoide's approximate arm
against the canonical chain of `handshake_ros.core.arm_chain`.
"""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

from handshake_ros.core.arm_chain import arm_forward

URDF_DIR = Path(__file__).resolve().parents[1] / 'urdf'
PEPPER = URDF_DIR / 'pepper.urdf'
ELENOIDE = URDF_DIR / 'elenoide.urdf'

# Pepper's right arm: joint, parent link, child link, origin xyz, origin rpy, axis,
# lower, upper, velocity (the table in urdf/pepper.urdf).
PEPPER_RIGHT_ARM = [
    ('RShoulderPitch', 'base_link', 'RShoulder', (-0.057, -0.14974, 0.08682), (0, 0, 0),
     'y', -2.08567, 2.08567, 7.34),
    ('RShoulderRoll', 'RShoulder', 'RBicep', (0, 0, 0), (0, 0, 0),
     'z', -1.56207, -0.00873, 9.23),
    ('RElbowYaw', 'RBicep', 'RElbow', (0.1812, -0.015, 0.00013), (0, -0.157079, 0),
     'x', -2.08567, 2.08567, 7.34),
    ('RElbowRoll', 'RElbow', 'RForeArm', (0, 0, 0), (0, 0, 0),
     'z', 0.00873, 1.56207, 9.23),
    ('RWristYaw', 'RForeArm', 'r_wrist', (0.15, 0, 0), (0, 0, 0),
     'x', -1.82387, 1.82387, 17.38),
]
PEPPER_WRIST_TO_GRIPPER = 0.025
PEPPER_GRIPPER_TO_PALM = 0.02
PEPPER_TORSO_HEIGHT = 0.820

ELENOIDE_ARM = ('shoulder_pitch', 'shoulder_roll', 'shoulder_yaw', 'elbow_flexion',
                'forearm_twist', 'wrist_flexion', 'wrist_deviation')
# Sign of each Elenoide joint in the mirrored (left) posture: pitch and wrist deviation
# (about y) keep their sign, the joints about x and z change it.
ELENOIDE_MIRROR = np.array([1, -1, -1, -1, -1, -1, 1])
ELENOIDE_SHOULDER_HEIGHT = 1.40
ELENOIDE_SHOULDER_HALF_BREADTH = 0.18
ELENOIDE_UPPER_ARM, ELENOIDE_FOREARM, ELENOIDE_WRIST_TO_PALM = 0.29, 0.24, 0.08

AXES = {'x': np.array([1.0, 0, 0]), 'y': np.array([0, 1.0, 0]), 'z': np.array([0, 0, 1.0])}
SHORTNAME_AXIS = {'JointModelRX': 'x', 'JointModelRY': 'y', 'JointModelRZ': 'z'}
MIRROR = np.diag([1.0, -1.0, 1.0])


# ---------------------------------------------------------------- helpers

def rotation(axis, angle):
    """Rodrigues' formula for a rotation about a unit axis."""
    k = np.asarray(axis, dtype=float)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def transform(xyz=(0, 0, 0), rpy=(0, 0, 0), axis='x', angle=0.0):
    """URDF joint transform: origin (rpy is R_z(yaw) R_y(pitch) R_x(roll)), then the motion."""
    t = np.eye(4)
    t[:3, :3] = (rotation(AXES['z'], rpy[2]) @ rotation(AXES['y'], rpy[1])
                 @ rotation(AXES['x'], rpy[0]) @ rotation(AXES[axis], angle))
    t[:3, 3] = xyz
    return t


def pepper_palm_by_hand(angles):
    """Right palm (4x4) in base_link from the table, for the 5 right-arm angles."""
    t = np.eye(4)
    for (_, _, _, xyz, rpy, axis, *_), angle in zip(PEPPER_RIGHT_ARM, angles):
        t = t @ transform(xyz, rpy, axis, angle)
    return t @ transform((PEPPER_WRIST_TO_GRIPPER + PEPPER_GRIPPER_TO_PALM, 0, 0))


def load(path):
    model = pin.buildModelFromUrdf(str(path))
    return model, model.createData()


def configuration(model, values):
    """Neutral configuration with the named 1-DoF joints set."""
    q = pin.neutral(model)
    for name, value in values.items():
        assert model.existJointName(name), name
        q[model.joints[model.getJointId(name)].idx_q] = value
    return q


def placements(model, data, values, frames):
    """World (root link) placements of frames, as 4x4 matrices."""
    pin.forwardKinematics(model, data, configuration(model, values))
    pin.updateFramePlacements(model, data)
    return [data.oMf[model.getFrameId(name)].homogeneous.copy() for name in frames]


def in_frame(model, data, values, base, target):
    base_pose, target_pose = placements(model, data, values, [base, target])
    return np.linalg.inv(base_pose) @ target_pose


def pepper_posture(right, left=None):
    names = [row[0] for row in PEPPER_RIGHT_ARM]
    values = dict(zip(names, right))
    if left is not None:
        values.update(zip(['L' + n[1:] for n in names], left))
    return values


def elenoide_posture(side, angles):
    return {f'{side}_{name}': a for name, a in zip(ELENOIDE_ARM, angles)}


def random_within_limits(model, names, rng):
    values = {}
    for name in names:
        idx = model.joints[model.getJointId(name)].idx_q
        values[name] = rng.uniform(model.lowerPositionLimit[idx], model.upperPositionLimit[idx])
    return values


# ---------------------------------------------------------------- both files

@pytest.mark.parametrize('path', [PEPPER, ELENOIDE], ids=lambda path: path.stem)
def test_loads_in_pinocchio_and_pybullet(path):
    model, _ = load(path)
    assert model.nq == model.nv > 0
    assert all(model.frames[model.getFrameId(name)].parentJoint == 0
               for name in ('base_footprint', 'base_link'))
    client = p.connect(p.DIRECT)
    try:
        robot = p.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        revolute = [i for i in range(p.getNumJoints(robot, physicsClientId=client))
                    if p.getJointInfo(robot, i, physicsClientId=client)[2] == p.JOINT_REVOLUTE]
        assert len(revolute) == model.nq
        masses = [p.getDynamicsInfo(robot, i, physicsClientId=client)[0]
                  for i in range(p.getNumJoints(robot, physicsClientId=client))]
    finally:
        p.disconnect(client)
    # Every link has its own (possibly negligible) inertial: none got pybullet's 1 kg default.
    assert all(0 < m < 20 for m in masses)
    assert sum(masses) == pytest.approx(sum(inertia.mass for inertia in model.inertias),
                                        abs=0.01)


def test_total_masses_are_plausible():
    assert sum(i.mass for i in load(PEPPER)[0].inertias) == pytest.approx(28.0, abs=1.0)
    assert 40 < sum(i.mass for i in load(ELENOIDE)[0].inertias) < 70


@pytest.mark.parametrize('path', [PEPPER, ELENOIDE], ids=lambda path: path.stem)
def test_pybullet_and_pinocchio_agree_on_the_palms(path):
    model, data = load(path)
    rng = np.random.default_rng(3)
    values = random_within_limits(model, list(model.names)[1:], rng)
    prefix = ('r', 'l') if path == PEPPER else ('R', 'L')
    palms = [f'{prefix[0]}_palm', f'{prefix[1]}_palm']
    expected = [pose[:3, 3] for pose in placements(model, data, values, palms)]
    client = p.connect(p.DIRECT)
    try:
        robot = p.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        links = {}
        for i in range(p.getNumJoints(robot, physicsClientId=client)):
            info = p.getJointInfo(robot, i, physicsClientId=client)
            links[info[12].decode()] = i
            if info[1].decode() in values:
                p.resetJointState(robot, i, values[info[1].decode()], physicsClientId=client)
        got = [p.getLinkState(robot, links[name], computeForwardKinematics=True,
                              physicsClientId=client)[4] for name in palms]
    finally:
        p.disconnect(client)
    np.testing.assert_allclose(got, expected, atol=1e-6)


# ---------------------------------------------------------------- Pepper

def test_pepper_right_arm_joints_equal_the_table():
    model, data = load(PEPPER)
    for name, parent, child, xyz, rpy, axis, lower, upper, velocity in PEPPER_RIGHT_ARM:
        jid = model.getJointId(name)
        assert jid < model.njoints, name
        joint = model.joints[jid]
        assert joint.nq == 1 and SHORTNAME_AXIS.get(joint.shortname()) == axis, name
        assert model.frames[model.getFrameId(child)].parentJoint == jid
        assert model.frames[model.getFrameId(parent)].parentJoint == model.parents[jid]
        assert model.lowerPositionLimit[joint.idx_q] == pytest.approx(lower, abs=1e-12)
        assert model.upperPositionLimit[joint.idx_q] == pytest.approx(upper, abs=1e-12)
        assert model.velocityLimit[joint.idx_v] == pytest.approx(velocity, abs=1e-12)
        assert model.effortLimit[joint.idx_v] > 0
        # The joint origin in its parent link, at zero.
        pin.forwardKinematics(model, data, pin.neutral(model))
        pin.updateFramePlacements(model, data)
        origin = (data.oMf[model.getFrameId(parent)].inverse() * data.oMi[jid]).homogeneous
        np.testing.assert_allclose(origin, transform(xyz, rpy), atol=1e-12)


def test_pepper_left_arm_limits_mirror_the_right():
    model, _ = load(PEPPER)
    for name, *_, axis, lower, upper, velocity in PEPPER_RIGHT_ARM:
        joint = model.joints[model.getJointId('L' + name[1:])]
        # Limits about y are kept, those about x and z are negated (all x ones are symmetric).
        expected = (lower, upper) if axis == 'y' else (-upper, -lower)
        got = (model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q])
        assert got == pytest.approx(expected, abs=1e-12), name
        assert model.velocityLimit[joint.idx_v] == pytest.approx(velocity, abs=1e-12)


def test_hand_computed_chain_at_zero():
    # Shoulder + elbow offset + (forearm 0.15 + hand 0.045) along x turned by -0.157079 rad
    # about y: a check of the numpy chain itself.
    theta = -0.157079
    expected = (np.array([-0.057, -0.14974, 0.08682]) + np.array([0.1812, -0.015, 0.00013])
                + 0.195 * np.array([np.cos(theta), 0.0, -np.sin(theta)]))
    np.testing.assert_allclose(pepper_palm_by_hand(np.zeros(5))[:3, 3], expected, atol=1e-12)


@pytest.mark.parametrize('angles', [
    np.zeros(5),
    np.array([np.pi / 2, 0, 0, 0, 0]),
    np.random.default_rng(7).uniform([-2.08, -1.56, -2.08, 0.01, -1.82],
                                     [2.08, -0.01, 2.08, 1.56, 1.82]),
], ids=['zero', 'shoulder_pitch_pi_2', 'random'])
def test_pepper_palm_follows_the_table(angles):
    model, data = load(PEPPER)
    got = in_frame(model, data, pepper_posture(angles), 'base_link', 'r_palm')
    np.testing.assert_allclose(got, pepper_palm_by_hand(angles), atol=1e-9)
    gripper = in_frame(model, data, pepper_posture(angles), 'base_link', 'r_gripper')
    np.testing.assert_allclose(gripper[:3, 3] + PEPPER_GRIPPER_TO_PALM * gripper[:3, 0],
                               got[:3, 3], atol=1e-12)


def test_pepper_arm_pitched_down_hangs_below_the_shoulder():
    model, data = load(PEPPER)
    palm = in_frame(model, data, pepper_posture([np.pi / 2, 0, 0, 0, 0]), 'base_link',
                    'r_palm')[:3, 3]
    shoulder = np.array(PEPPER_RIGHT_ARM[0][3])
    assert palm[2] < shoulder[2] - 0.3 and abs(palm[0] - shoulder[0]) < 0.05


def test_pepper_left_palm_mirrors_the_right():
    model, data = load(PEPPER)
    rng = np.random.default_rng(11)
    right = rng.uniform(-1.0, 1.0, 5)
    left = right * np.array([1, -1, -1, -1, -1])
    for r, l in ((np.zeros(5), np.zeros(5)), (right, left)):
        right_palm, left_palm = (in_frame(model, data, pepper_posture(r, l), 'base_link', name)
                                 for name in ('r_palm', 'l_palm'))
        np.testing.assert_allclose(left_palm[:3, 3], MIRROR @ right_palm[:3, 3], atol=1e-12)
        np.testing.assert_allclose(left_palm[:3, :3], MIRROR @ right_palm[:3, :3] @ MIRROR,
                                   atol=1e-12)


def test_pepper_torso_is_above_the_floor_frame():
    model, data = load(PEPPER)
    floor, torso = placements(model, data, {}, ['base_footprint', 'base_link'])
    np.testing.assert_allclose(np.linalg.inv(floor) @ torso,
                               transform((0, 0, PEPPER_TORSO_HEIGHT)), atol=1e-12)
    assert model.frames[model.getFrameId('base_footprint')].parentJoint == 0


# ---------------------------------------------------------------- Elenoide

def test_elenoide_palm_is_in_front_of_the_shoulder_at_zero():
    model, data = load(ELENOIDE)
    reach = ELENOIDE_UPPER_ARM + ELENOIDE_FOREARM + ELENOIDE_WRIST_TO_PALM
    for side, y in (('R', -1), ('L', 1)):
        floor, pelvis, shoulder, elbow, wrist, palm = placements(
            model, data, {}, ['base_footprint', 'base_link', f'{side}_shoulder',
                              f'{side}_elbow', f'{side}_wrist', f'{side}_palm'])
        np.testing.assert_allclose(
            shoulder[:3, 3],
            [0, y * ELENOIDE_SHOULDER_HALF_BREADTH, ELENOIDE_SHOULDER_HEIGHT], atol=1e-12)
        assert pelvis[2, 3] == pytest.approx(0.90) and floor[2, 3] == 0
        np.testing.assert_allclose(palm[:3, 3] - shoulder[:3, 3], [reach, 0, 0], atol=1e-12)
        assert np.linalg.norm(elbow[:3, 3] - shoulder[:3, 3]) == pytest.approx(
            ELENOIDE_UPPER_ARM)
        assert np.linalg.norm(wrist[:3, 3] - elbow[:3, 3]) == pytest.approx(ELENOIDE_FOREARM)
        np.testing.assert_allclose(palm[:3, :3], np.eye(3), atol=1e-12)


@pytest.mark.parametrize('side', ['R', 'L'])
def test_elenoide_arm_is_the_canonical_chain(side):
    """Shoulder pitch, roll, twist and elbow put elbow and wrist where arm_forward does."""
    model, data = load(ELENOIDE)
    rng = np.random.default_rng(5)
    canonical = 'right' if side == 'R' else 'left'
    for _ in range(20):
        angles = rng.uniform([-1.5, -1.5, -0.3, 0.05], [2.4, 0.6, 2.7, 2.4])
        urdf_angles = angles * (ELENOIDE_MIRROR[:4] if side == 'L' else 1)
        # The joints after the elbow do not move the elbow or the wrist.
        posture = elenoide_posture(side, [*urdf_angles, *rng.uniform(-0.3, 0.3, 3)])
        shoulder, elbow, wrist = placements(model, data, posture, [
            f'{side}_shoulder', f'{side}_elbow', f'{side}_wrist'])
        want_elbow, want_wrist = arm_forward(angles, ELENOIDE_UPPER_ARM, ELENOIDE_FOREARM,
                                             canonical)
        np.testing.assert_allclose(elbow[:3, 3] - shoulder[:3, 3], want_elbow, atol=1e-12)
        np.testing.assert_allclose(wrist[:3, 3] - shoulder[:3, 3], want_wrist, atol=1e-12)


def test_elenoide_limits_are_human_and_slow():
    model, _ = load(ELENOIDE)
    assert model.nq == 2 * len(ELENOIDE_ARM) + 2
    assert np.all(np.isfinite(model.lowerPositionLimit))
    assert np.all(np.isfinite(model.upperPositionLimit))
    assert np.all(model.lowerPositionLimit < model.upperPositionLimit)
    assert np.all(model.upperPositionLimit - model.lowerPositionLimit <= 2 * np.pi)
    assert np.all((model.velocityLimit > 0) & (model.velocityLimit <= 2.5))
    for name in ELENOIDE_ARM:
        right = model.joints[model.getJointId(f'R_{name}')]
        left = model.joints[model.getJointId(f'L_{name}')]
        assert right.shortname() == left.shortname()
        sign = ELENOIDE_MIRROR[ELENOIDE_ARM.index(name)]
        right_limits = sorted([sign * model.lowerPositionLimit[right.idx_q],
                               sign * model.upperPositionLimit[right.idx_q]])
        assert sorted([model.lowerPositionLimit[left.idx_q],
                       model.upperPositionLimit[left.idx_q]]) == pytest.approx(right_limits)
        assert model.velocityLimit[left.idx_v] == model.velocityLimit[right.idx_v]
    elbow = model.joints[model.getJointId('R_elbow_flexion')].idx_q
    assert model.lowerPositionLimit[elbow] == 0 and model.upperPositionLimit[elbow] > 2.0


def test_elenoide_left_arm_mirrors_the_right():
    model, data = load(ELENOIDE)
    rng = np.random.default_rng(9)
    zero = np.zeros(len(ELENOIDE_ARM))
    right = rng.uniform(-0.3, 0.3, len(ELENOIDE_ARM)) + np.array([0.5, -0.5, 1.2, 1.0,
                                                                  0, 0, 0])
    for r in (zero, right):
        posture = elenoide_posture('R', r)
        posture.update(elenoide_posture('L', r * ELENOIDE_MIRROR))
        right_palm, left_palm = placements(model, data, posture, ['R_palm', 'L_palm'])
        assert left_palm[1, 3] == pytest.approx(-right_palm[1, 3], abs=1e-12)
        np.testing.assert_allclose(left_palm[:3, 3], MIRROR @ right_palm[:3, 3], atol=1e-12)
        np.testing.assert_allclose(left_palm[:3, :3], MIRROR @ right_palm[:3, :3] @ MIRROR,
                                   atol=1e-12)
