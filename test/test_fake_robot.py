"""FakeRobot on pybullet_data's KUKA iiwa: limits, velocity bounds, refusals, rendering."""
import logging
import math
import os

import numpy as np
from PIL import Image
import pybullet as p
import pybullet_data
import pytest

from handshake_ros.core.messages import ArmTrajectory
from handshake_ros.nodes import topics
from handshake_ros.robots.actuator_model import ActuatorModel
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.inprocess import InProcessGraph
from handshake_ros.sim.fake_robot import ArmSpec, CommandRejected, FakeRobot

URDF = os.path.join(pybullet_data.getDataPath(), 'kuka_iiwa', 'model.urdf')
JOINTS = tuple(f'lbr_iiwa_joint_{i}' for i in range(1, 8))
EE_LINK = 'lbr_iiwa_link_7'
REST = np.array([0.3, 0.5, -0.2, -1.0, 0.1, 0.6, 0.0])
RATE = 240.0
LOGGER = 'handshake_ros.sim.fake_robot'


@pytest.fixture(scope='module')
def urdf_limits():
    """Limits straight from the URDF, read independently of FakeRobot."""
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(URDF, useFixedBase=True, physicsClientId=client)
        info = {}
        for index in range(p.getNumJoints(body, physicsClientId=client)):
            row = p.getJointInfo(body, index, physicsClientId=client)
            info[row[1].decode()] = (row[8], row[9], row[11])
    finally:
        p.disconnect(physicsClientId=client)
    lower, upper, velocity = (np.array([info[name][k] for name in JOINTS]) for k in range(3))
    return lower, upper, velocity


@pytest.fixture
def make_spec(urdf_limits):
    lower, upper, velocity = urdf_limits

    def make(**changes):
        fields = dict(urdf=URDF, joint_names=JOINTS, lower=lower, upper=upper,
                      max_velocity=velocity, end_effector_link=EE_LINK, rest=REST)
        fields.update(changes)
        return ArmSpec(**fields)
    return make


@pytest.fixture
def robot(make_spec):
    with FakeRobot(make_spec()) as arm:
        yield arm


def run_sampled(arm, seconds):
    """Step one physics step at a time; return times (k,) and positions (k, n) incl. start."""
    times, positions = [arm.time], [arm.joint_state()[0]]
    for _ in range(int(round(seconds * RATE))):
        arm.step(1.0 / RATE)
        times.append(arm.time)
        positions.append(arm.joint_state()[0])
    return np.array(times), np.array(positions)


def arrival_times(times, positions, target, tol=1e-3):
    """First time after which each joint stays within tol of its target."""
    inside = np.abs(positions - target) < tol
    result = []
    for j in range(positions.shape[1]):
        outside = np.flatnonzero(~inside[:, j])
        assert outside.size == 0 or outside[-1] < len(times) - 1, f'joint {j} never arrived'
        result.append(times[outside[-1] + 1] if outside.size else times[0])
    return np.array(result)


def rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_loads_headless_at_rest_and_holds_it_under_gravity(robot):
    q, dq = robot.joint_state()
    np.testing.assert_allclose(q, REST, atol=1e-12)
    np.testing.assert_allclose(dq, 0.0, atol=1e-12)
    assert robot.time == 0.0
    position, quaternion = robot.end_effector_pose()
    assert position.shape == (3,) and quaternion.shape == (4,)
    assert np.isclose(np.linalg.norm(quaternion), 1.0)
    assert 0.5 < np.linalg.norm(position) < 1.4  # iiwa reach is about 1.3 m

    robot.step(1.0)
    assert robot.time == pytest.approx(1.0)
    np.testing.assert_allclose(robot.joint_state()[0], REST, atol=1e-3)  # no sagging


def test_end_effector_pose_follows_the_arm(robot):
    before, quat_before = robot.end_effector_pose()
    robot.command(['lbr_iiwa_joint_1'], [REST[0] + 0.5])  # base yaw joint, axis = world z
    robot.step(1.0)
    after, quat_after = robot.end_effector_pose()
    np.testing.assert_allclose(after, rot_z(0.5) @ before, atol=2e-3)
    assert abs(abs(np.dot(quat_before, quat_after)) - math.cos(0.25)) < 2e-3

    robot.command(['lbr_iiwa_joint_4'], [REST[3] + 0.8])  # elbow: reach changes
    robot.step(1.0)
    bent, _ = robot.end_effector_pose()
    assert np.linalg.norm(bent - after) > 0.1


def test_step_command_reaches_target_without_exceeding_max_velocity(
        make_spec, urdf_limits, caplog):
    vmax = np.array([1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 10.0])
    target = np.array([-0.7, 1.2, 0.8, 0.4, -1.1, -0.9, 2.0])
    lower, upper, _ = urdf_limits
    assert np.all((target > lower) & (target < upper))
    with caplog.at_level(logging.WARNING, logger=LOGGER), \
            FakeRobot(make_spec(max_velocity=vmax)) as arm:
        arm.command(JOINTS, target)
        times, positions = run_sampled(arm, 1.6)
        speed = np.abs(np.diff(positions, axis=0)) * RATE
        assert np.all(speed <= vmax * (1 + 1e-2)), (speed / vmax).max()
        # pybullet's own maxVelocity clamp did the limiting; the guard never fired.
        assert arm.max_speed_ratio <= 1 + 1e-2
        assert not [r for r in caplog.records if r.name == LOGGER]
        # And the arm really moves at its limit on the long moves, not merely slowly.
        assert np.all(speed.max(axis=0) >= 0.99 * vmax)

        np.testing.assert_allclose(positions[-1], target, atol=1e-3)
        expected = np.abs(target - REST) / vmax
        np.testing.assert_allclose(
            arrival_times(times, positions, target), expected, atol=0.05)


def test_lowered_velocity_limit_sets_the_time_of_a_one_radian_step(make_spec):
    vmax = np.full(len(JOINTS), 0.5)
    target = REST + np.array([1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
    with FakeRobot(make_spec(max_velocity=vmax)) as arm:
        arm.command(list(reversed(JOINTS)), target[::-1])  # any order is fine
        times, positions = run_sampled(arm, 2.5)
    speed = np.abs(np.diff(positions, axis=0)) * RATE
    assert speed.max() <= 0.5 * (1 + 1e-2)
    arrive = arrival_times(times, positions, target)
    assert np.all((arrive > 1.98) & (arrive < 2.06)), arrive


def test_partial_command_keeps_other_targets(robot):
    robot.command(['lbr_iiwa_joint_3', 'lbr_iiwa_joint_6'], [0.4, -0.2])
    expected = REST.copy()
    expected[[2, 5]] = [0.4, -0.2]
    np.testing.assert_array_equal(robot.target, expected)
    robot.step(1.0)
    np.testing.assert_allclose(robot.joint_state()[0], expected, atol=1e-3)


BAD_COMMANDS = {
    'unknown': (['lbr_iiwa_joint_1', 'wrist_of_nobody'], [0.0, 0.0], 'wrist_of_nobody'),
    'duplicate': (['lbr_iiwa_joint_2', 'lbr_iiwa_joint_2'], [0.1, 0.2], 'duplicate'),
    'nan': (['lbr_iiwa_joint_1'], [float('nan')], 'non-finite'),
    'inf': (['lbr_iiwa_joint_5'], [float('inf')], 'non-finite'),
    'above': (['lbr_iiwa_joint_1', 'lbr_iiwa_joint_2'], [0.0, 2.2], 'lbr_iiwa_joint_2'),
    'below': (['lbr_iiwa_joint_7'], [-3.06], 'outside the limits'),
    'length': (['lbr_iiwa_joint_1', 'lbr_iiwa_joint_2'], [0.0], 'shape'),
    'empty': ([], [], 'empty'),
    'not numbers': (['lbr_iiwa_joint_1'], ['up'], 'not numbers'),
}


@pytest.mark.parametrize('case', sorted(BAD_COMMANDS))
def test_bad_command_is_refused_logged_and_not_executed(robot, caplog, case):
    names, positions, reason = BAD_COMMANDS[case]
    previous = REST + 0.2
    robot.command(JOINTS, previous)
    robot.step(0.2)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        with pytest.raises(CommandRejected, match=reason):
            robot.command(names, positions)
    assert [r.levelno for r in caplog.records if r.name == LOGGER] == [logging.WARNING]
    assert reason in caplog.text
    np.testing.assert_array_equal(robot.target, previous)
    robot.step(0.8)
    np.testing.assert_allclose(robot.joint_state()[0], previous, atol=1e-3)


def test_limit_tolerance_accepts_and_clips_rounding_noise(robot, urdf_limits):
    upper = urdf_limits[1][1]
    robot.command(['lbr_iiwa_joint_2'], [upper + 5e-10])
    assert robot.target[1] == upper
    with pytest.raises(CommandRejected):
        robot.command(['lbr_iiwa_joint_2'], [upper + 1e-8])
    assert isinstance(CommandRejected('x'), ValueError)


def test_unknown_joint_in_spec_is_named(make_spec):
    names = JOINTS[:6] + ('lbr_iiwa_joint_99',)
    with pytest.raises(ValueError, match='lbr_iiwa_joint_99') as error:
        FakeRobot(make_spec(joint_names=names))
    assert URDF in str(error.value) and 'lbr_iiwa_joint_1' in str(error.value)


def test_rest_outside_limits_is_refused(make_spec, urdf_limits):
    rest = REST.copy()
    rest[3] = urdf_limits[1][3] + 0.01
    with pytest.raises(ValueError, match='rest'):
        FakeRobot(make_spec(rest=rest))


def test_unknown_end_effector_link_is_refused(make_spec):
    with pytest.raises(ValueError, match='no_such_link'):
        FakeRobot(make_spec(end_effector_link='no_such_link'))


def test_step_rounds_to_whole_physics_steps(robot):
    robot.step(0.01)  # 2.4 steps at 240 Hz
    assert robot.time == pytest.approx(2 / RATE)
    robot.step(0.0)
    assert robot.time == pytest.approx(2 / RATE)
    with pytest.raises(ValueError):
        robot.step(-0.1)


def test_render_writes_png_of_requested_size(make_spec, tmp_path):
    path = tmp_path / 'arm.png'
    with FakeRobot(make_spec(), meshes=True) as robot:
        robot.render(path, width=160, height=120)
    assert path.stat().st_size > 0
    with Image.open(path) as image:
        assert image.format == 'PNG' and image.size == (160, 120)
        pixels = np.asarray(image.convert('RGB'), dtype=float)
    assert pixels.std() > 5.0  # the arm is in view, not a blank frame


def test_a_robot_without_meshes_refuses_pictures(robot):
    with pytest.raises(RuntimeError, match='meshes=True'):
        robot.camera_image(32, 24)


@pytest.mark.parametrize('name', ['pepper', 'elenoide', 'romeo', 'g1', 'icub', 'talos', 'tiago'])
def test_the_arm_moves_the_same_without_meshes(name):
    """Meshes are for the camera: leaving them out changes no joint motion."""
    profile = load_profile(name)
    spec = ArmSpec(urdf=str(profile.urdf), joint_names=profile.joints, lower=profile.lower,
                   upper=profile.upper, max_velocity=profile.max_velocity,
                   end_effector_link=profile.end_effector_frame, rest=profile.rest)
    goal = profile.lower + 0.7 * (profile.upper - profile.lower)
    runs = []
    for meshes in (True, False):
        with FakeRobot(spec, meshes=meshes) as arm:
            arm.command(profile.joints, goal)
            runs.append(run_sampled(arm, 0.5)[1])
    assert np.abs(runs[1] - runs[0]).max() < 1e-9
    assert np.abs(runs[0][-1] - runs[0][0]).max() > 0.1     # it did move


def test_a_robot_in_a_reused_world_moves_as_in_a_new_one(make_spec):
    spec = make_spec(base_position=(0.123, -0.456, 0.0))     # a place no other test uses
    goal = REST + 0.4
    runs, clients = [], []
    for _ in range(2):
        with FakeRobot(spec) as arm:
            clients.append(arm._client)
            assert np.array_equal(arm.joint_state()[0], REST) and arm.time == 0.0
            arm.set_marker('hand', (0.5, 0.0, 0.5))
            arm.command(JOINTS, goal)
            runs.append(run_sampled(arm, 0.4)[1])
            arm.reset_joints(REST - 0.2)      # leave the world in another state
    assert clients[0] == clients[1]          # the second robot took the first one's world
    assert np.array_equal(runs[0], runs[1])
    with FakeRobot(spec) as arm:
        with pytest.raises(KeyError):       # markers went with the robot that set them
            arm.marker_position('hand')


def test_two_robots_coexist_without_interfering(make_spec):
    yaw, base = math.pi / 2, (1.0, 0.5, 0.2)
    with FakeRobot(make_spec()) as a, FakeRobot(make_spec(base_position=base,
                                                          base_yaw=yaw)) as b:
        pose_a = a.end_effector_pose()[0]
        np.testing.assert_allclose(
            b.end_effector_pose()[0], rot_z(yaw) @ pose_a + base, atol=1e-9)

        a.command(['lbr_iiwa_joint_1'], [-1.0])
        a.step(2.0)
        assert b.time == 0.0
        np.testing.assert_allclose(b.joint_state()[0], REST, atol=1e-12)
        assert a.joint_state()[0][0] == pytest.approx(-1.0, abs=1e-3)

        b.command(['lbr_iiwa_joint_2'], [-0.5])
        b.step(1.0)
        assert a.time == pytest.approx(2.0) and b.time == pytest.approx(1.0)
        assert a.joint_state()[0][1] == pytest.approx(REST[1], abs=1e-3)
        assert b.joint_state()[0][0] == pytest.approx(REST[0], abs=1e-3)
        a.close()
        b.step(0.5)
        assert b.joint_state()[0][1] == pytest.approx(-0.5, abs=1e-3)


def test_closed_robot_refuses_use(make_spec):
    with FakeRobot(make_spec()) as arm:
        pass
    arm.close()  # idempotent
    with pytest.raises(RuntimeError):
        arm.joint_state()


# -- actuator model: command delay and first-order lag ------------------------------

DISTAL = JOINTS[4:]   # light wrist joints: the dynamics of the heavy ones stay out of it


def step_response(arm, names, step, seconds):
    """Command `names` to REST + step at time 0; sampled times and positions after it."""
    arm.step(0.1)
    start = arm.time
    target = REST.copy()
    columns = [JOINTS.index(name) for name in names]
    target[columns] += step
    arm.command(names, target[columns])
    times, positions = run_sampled(arm, seconds)
    return times - start, positions, target


def first_order(times, start, target, delay, tau):
    """The continuous response of a first-order lag behind a delay, per joint."""
    late = np.maximum(times[:, None] - delay, 0.0)
    decay = np.exp(-late / np.where(tau > 0, tau, 1e-12))
    return target + (start - target) * decay


def test_a_step_follows_its_delay_and_time_constant(make_spec):
    delay = np.array([0.0, 0.0, 0.0, 0.0, 0.1, 0.05, 0.2])
    tau = np.array([0.0, 0.0, 0.0, 0.0, 0.15, 0.05, 0.3])
    with FakeRobot(make_spec(), actuator=ActuatorModel(delay, tau)) as arm:
        times, positions, target = step_response(arm, DISTAL, 0.5, 1.5)
        expected = first_order(times, REST, target, delay, tau)
        np.testing.assert_allclose(positions, expected, atol=1e-3)
        # Nothing moves before its delay; a time constant later 63 % of the way is done.
        for j in range(4, 7):
            before = times < delay[j] - 1e-9
            np.testing.assert_allclose(positions[before, j], positions[0, j], atol=1e-5)
            done = (positions[:, j] - REST[j]) / 0.5
            crossing = times[np.argmax(done >= 1 - math.exp(-1))]
            assert crossing == pytest.approx(delay[j] + tau[j], abs=1.5 / RATE)
        np.testing.assert_array_equal(arm.target, target)   # the command in force


def test_commands_in_flight_arrive_in_order_after_the_delay(make_spec):
    delay = np.full(len(JOINTS), 0.1)
    with FakeRobot(make_spec(), actuator=ActuatorModel(delay, np.zeros(7))) as arm:
        arm.command(['lbr_iiwa_joint_7'], [0.4])
        arm.step(0.05)
        arm.command(['lbr_iiwa_joint_7'], [-0.4])
        arm.step(0.04)     # t = 0.09: neither has arrived
        assert arm.joint_state()[0][6] == pytest.approx(REST[6], abs=1e-6)
        arm.step(0.03)     # t = 0.12: the first one has
        assert arm.drive[6] == pytest.approx(0.4)
        arm.step(0.2)      # t = 0.32: the second one too
        assert arm.drive[6] == pytest.approx(-0.4)
        assert arm.joint_state()[0][6] == pytest.approx(-0.4, abs=1e-3)


def test_a_zero_model_is_the_ideal_servo(make_spec):
    target = REST + np.array([0.3, -0.2, 0.4, 0.5, -0.3, 0.2, 0.6])
    runs = []
    for actuator in (None, ActuatorModel.ideal(len(JOINTS))):
        with FakeRobot(make_spec(), actuator=actuator) as arm:
            arm.command(JOINTS, target)
            runs.append(run_sampled(arm, 0.6)[1])
            np.testing.assert_array_equal(arm.drive, target)
    np.testing.assert_array_equal(runs[0], runs[1])


def test_the_lag_keeps_velocity_and_position_limits(make_spec, urdf_limits):
    lower, upper, _ = urdf_limits
    vmax = np.full(len(JOINTS), 0.8)
    actuator = ActuatorModel(np.full(7, 0.03), np.full(7, 0.02))
    target = np.where(np.arange(7) % 2 == 0, upper, lower)   # every joint to a limit
    with FakeRobot(make_spec(max_velocity=vmax), actuator=actuator) as arm:
        arm.command(JOINTS, target)
        _, positions = run_sampled(arm, 1.0)
        arm.command(JOINTS, REST)
        _, back = run_sampled(arm, 1.0)
    positions = np.vstack([positions, back])
    speed = np.abs(np.diff(positions, axis=0)) * RATE
    assert speed.max() <= 0.8 * (1 + 1e-2)
    assert np.all(positions >= lower - 1e-3) and np.all(positions <= upper + 1e-3)
    assert speed.max() >= 0.79   # the fast lag saturates at the limit, not below it


def test_reset_joints_forgets_commands_in_flight(make_spec):
    actuator = ActuatorModel(np.full(7, 0.2), np.full(7, 0.05))
    with FakeRobot(make_spec(), actuator=actuator) as arm:
        arm.command(JOINTS, REST + 0.3)
        arm.step(0.05)
        arm.reset_joints(REST - 0.1)
        arm.step(0.5)
        np.testing.assert_allclose(arm.joint_state()[0], REST - 0.1, atol=1e-3)


def test_an_actuator_model_for_another_arm_is_refused(make_spec):
    with pytest.raises(ValueError, match='actuator model for 4 joints'):
        FakeRobot(make_spec(), actuator=ActuatorModel.ideal(4))
    with pytest.raises(ValueError, match=r'delay_s must lie in \[0, 1.0\]'):
        ActuatorModel(np.full(7, -0.1), np.zeros(7))


def _node_start_delay(actuator):
    """Seconds from a command to the fake_robot node's Elenoide moving 5 mrad."""
    profile = load_profile('elenoide')
    graph = InProcessGraph()
    graph.add_node('fake_robot', {'robot': 'elenoide', 'actuator': actuator})
    states = []
    graph.subscribe('probe', topics.JOINT_STATES, states.append)
    graph.run_for(0.2)
    sent = graph.now
    target = profile.rest + [-0.15, 0.1, -0.1, 0.1]
    graph.publish(topics.ARM_COMMAND, ArmTrajectory(sent, profile.joints, np.array([0.15]),
                                                    target[None]), 'probe')
    graph.run_for(0.6)
    moved = [s.stamp for s in states
             if s.stamp > sent and np.abs(s.positions - profile.rest).max() > 5e-3]
    graph.close()
    return moved[0] - sent


def test_fake_robot_node_answers_late_with_the_profiles_actuator():
    ideal, real = _node_start_delay('ideal'), _node_start_delay('profile')
    assert ideal <= 2 / 30 + 1e-9    # within two control ticks
    # Elenoide's profile: 0.1 s of delay, then a 0.15 s lag to cover the first 5 mrad.
    assert real - ideal >= 0.1 - 1e-6
