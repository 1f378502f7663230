"""Headless pybullet stand-in for a position-controlled humanoid arm.

Tests and the no-ROS demo need a robot that behaves like the real one where the
controller can tell: it holds the last accepted joint command, moves towards it
no faster than the arm's velocity limits and refuses commands a driver would
refuse. It is an idealised servo, not a torque model:

- Every motor (the spec's arm joints and all other revolute/prismatic joints of
  the URDF) runs pybullet POSITION_CONTROL with a large force (MOTOR_FORCE), so
  the arm tracks its target under gravity whatever efforts the URDF declares.
  Torque limits of the real robot are deliberately not modelled.
- Joints not in the spec are held at 0, or at their nearest limit when 0 lies
  outside it, so the robot does not collapse under gravity. Spherical/planar
  joints (rare in arm URDFs) are left to pybullet's defaults.
- Optionally (`actuator`, a handshake_ros.robots.actuator_model.ActuatorModel) the arm
  is not ideal: each accepted command waits its joint's delay in a queue, and a
  discrete first-order filter at the physics rate (exact for a held input: a fraction
  1 - exp(-dt / tau) of the remaining way per step) moves the motor targets towards
  the delayed command. Position control, the speed limits and the guard below act on
  those targets as before; without a model (or with zeros) nothing of this runs.
- The arm joints' speed is limited by pybullet's motor maxVelocity and verified
  after every physics step; a joint measured faster than
  max_velocity * (1 + SPEED_TOLERANCE) is put back onto its speed limit and a
  warning is logged (pybullet's clamp alone overshoots by ~0.1 %).
- Self-collision is off (pybullet's URDF default), as on a driver that only
  follows joint commands.
- For pictures only: markers (set_marker) are visual bodies without mass or
  collision shape, so the physics never sees them; reset_joints teleports joints
  to recorded positions instead of moving them.

Core module: imports neither rclpy nor any ROS message package.
"""
import contextlib
from dataclasses import dataclass
import logging
import math
import os
import sys

import numpy as np

from handshake_ros.sim.pybullet_module import import_pybullet

p = import_pybullet()
_LOG = logging.getLogger(__name__)

LIMIT_TOLERANCE = 1e-9
"""Commanded positions may exceed the limits by this much (rad); they are clipped."""

SPEED_TOLERANCE = 1e-2
"""Relative speed overshoot accepted before the per-step guard intervenes."""

MOTOR_FORCE = 1000.0
"""Motor force/torque bound (N, N*m): an idealised servo, see the module docstring."""

POSITION_GAIN = 1.0
VELOCITY_GAIN = 1.0

NO_MESHES = p.URDF_IGNORE_VISUAL_SHAPES


@dataclass(frozen=True, eq=False)
class ArmSpec:
    """The controlled arm of a URDF: joints in command order with their limits.

    Arrays are converted to read-only float64 so a spec cannot change under a
    running robot. Equality is identity (numpy arrays have no scalar ==).
    """

    urdf: str
    joint_names: tuple
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    end_effector_link: str
    rest: np.ndarray
    base_position: tuple = (0.0, 0.0, 0.0)
    base_yaw: float = 0.0

    def __post_init__(self):
        names = tuple(self.joint_names)
        if not names or not all(isinstance(name, str) and name for name in names):
            raise ValueError(f'joint_names must be non-empty strings, got {names!r}')
        if len(set(names)) != len(names):
            raise ValueError(f'joint_names contain duplicates: {names!r}')
        object.__setattr__(self, 'urdf', os.fspath(self.urdf))
        object.__setattr__(self, 'joint_names', names)
        for field in ('lower', 'upper', 'max_velocity', 'rest'):
            value = np.array(getattr(self, field), dtype=float)
            if value.shape != (len(names),):
                raise ValueError(
                    f'{field} must have shape ({len(names)},), got {value.shape}')
            if not np.all(np.isfinite(value)):
                raise ValueError(f'{field} must be finite, got {value}')
            value.setflags(write=False)
            object.__setattr__(self, field, value)
        if np.any(self.lower > self.upper):
            raise ValueError(f'lower > upper for joints {self._names(self.lower > self.upper)}')
        if np.any(self.max_velocity <= 0.0):
            raise ValueError(
                f'max_velocity must be > 0 for joints {self._names(self.max_velocity <= 0.0)}')
        base = tuple(float(v) for v in self.base_position)
        if len(base) != 3 or not all(math.isfinite(v) for v in base):
            raise ValueError(f'base_position must be 3 finite numbers, got {self.base_position!r}')
        object.__setattr__(self, 'base_position', base)
        object.__setattr__(self, 'base_yaw', float(self.base_yaw))

    def _names(self, mask):
        return [name for name, bad in zip(self.joint_names, mask) if bad]


def arm_spec(profile):
    """The arm of a robot profile (handshake_ros.robots.robot_profile.RobotProfile)."""
    return ArmSpec(urdf=str(profile.urdf), joint_names=profile.joints, lower=profile.lower,
                   upper=profile.upper, max_velocity=profile.max_velocity,
                   end_effector_link=profile.end_effector_frame, rest=profile.rest)


@contextlib.contextmanager
def _quiet_stdout():
    """Silence the process's stdout file descriptor (C-level prints) for a moment."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, 'wb') as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class _WorldPool:
    """Physics worlds of closed robots, by arm and place, each with the state saved right
    after its URDF was loaded: a new robot restores that state and sets itself up as in
    a new world (test_fake_robot.py checks that it then moves exactly as in one)."""

    MAX_IDLE = 4

    def __init__(self):
        self._idle = {}     # key -> [(client, body, state id)], oldest first

    def take(self, key):
        """(client, body, state id) of an idle world for `key`, or three Nones."""
        worlds = self._idle.get(key)
        if not worlds:
            return None, None, None
        world = worlds.pop()
        if not worlds:
            del self._idle[key]
        return world

    def give(self, key, world):
        """Keep `world` for `key` if there is room; False: the caller disconnects it."""
        if sum(len(w) for w in self._idle.values()) >= self.MAX_IDLE:
            return False
        self._idle.setdefault(key, []).append(world)
        return True


_WORLDS = _WorldPool()


class CommandRejected(ValueError):
    """A joint command the robot refused; the previous target stays in force."""


class FakeRobot:
    """A headless pybullet arm that follows joint commands within its velocity limits,
    at once or (`actuator`) late and lagging like a real one."""

    def __init__(self, spec, physics_rate=240.0, gravity=True, actuator=None, meshes=False):
        """`meshes`: load the URDF's visual meshes, which only the camera (camera_image,
        render) needs (the motion is the same without them: the collision shapes stay).
        A closed robot's world is kept for the next robot of the same arm and place
        (_WorldPool): an evaluation makes one robot per episode, and a mesh-heavy URDF
        (Romeo's) takes most of a second to load."""
        if not (math.isfinite(physics_rate) and physics_rate > 0.0):
            raise ValueError(f'physics_rate must be > 0, got {physics_rate!r}')
        if not os.path.isfile(spec.urdf):
            raise FileNotFoundError(f'URDF not found: {spec.urdf}')
        count = len(spec.joint_names)
        if actuator is not None and actuator.delay_s.shape != (count,):
            raise ValueError(f'actuator model for {actuator.delay_s.shape[0]} joints, the arm '
                             f'has {count}: {list(spec.joint_names)}')
        self.spec = spec
        self.meshes = bool(meshes)
        self._rate = float(physics_rate)
        self._dt = 1.0 / self._rate
        self.actuator = actuator
        self._lagged = actuator is not None and not actuator.is_ideal
        if self._lagged:
            self._delay_steps = np.round(actuator.delay_s * self._rate).astype(int)
            tau = actuator.time_constant_s
            self._blend = np.where(tau > 0.0, -np.expm1(-self._dt / np.maximum(tau, 1e-12)),
                                   1.0)
        self._steps = 0
        self._max_speed_ratio = 0.0
        self.speed_corrections = 0   # physics steps where the speed guard had to act
        self._markers = {}           # name -> (body id, radius, rgba), see set_marker
        self._world_key = (spec.urdf, spec.base_position, spec.base_yaw, self._rate,
                           bool(gravity), self.meshes)
        self._client, self._body, self._loaded_state = _WORLDS.take(self._world_key)
        try:
            if self._client is None:
                self._client = p.connect(p.DIRECT)
                self._load_world(gravity)
            else:
                self._call(p.restoreState, stateId=self._loaded_state)
            self._load()
        except BaseException:
            self._loaded_state = None      # a half-made world is not kept
            self.close()
            raise

    # -- setup ---------------------------------------------------------------

    def _call(self, fn, *args, **kwargs):
        return fn(*args, physicsClientId=self._client, **kwargs)

    def _load_world(self, gravity):
        spec = self.spec
        self._call(p.setTimeStep, self._dt)
        self._call(p.setGravity, 0.0, 0.0, -9.81 if gravity else 0.0)
        orientation = p.getQuaternionFromEuler((0.0, 0.0, spec.base_yaw))
        with _quiet_stdout():   # pybullet prints URDF importer warnings from C
            self._body = self._call(
                p.loadURDF, spec.urdf, basePosition=spec.base_position,
                baseOrientation=orientation, useFixedBase=True,
                flags=0 if self.meshes else NO_MESHES)
        self._loaded_state = self._call(p.saveState)

    def _load(self):
        """Check the arm against the URDF and put it at rest, the motors holding it."""
        spec = self.spec
        joints = {}
        links = {self._call(p.getBodyInfo, self._body)[0].decode(): -1}
        for index in range(self._call(p.getNumJoints, self._body)):
            info = self._call(p.getJointInfo, self._body, index)
            joints[info[1].decode()] = (index, info[2], info[8], info[9])
            links[info[12].decode()] = index
        revolute = [name for name, j in joints.items() if j[1] == p.JOINT_REVOLUTE]
        for name in spec.joint_names:
            if name not in joints:
                raise ValueError(
                    f'joint {name!r} not found in {spec.urdf}; '
                    f'revolute joints there: {revolute}')
            if joints[name][1] != p.JOINT_REVOLUTE:
                raise ValueError(
                    f'joint {name!r} in {spec.urdf} is not revolute; '
                    f'revolute joints there: {revolute}')
        if spec.end_effector_link not in links:
            raise ValueError(
                f'end-effector link {spec.end_effector_link!r} not found in {spec.urdf}; '
                f'links there: {list(links)}')
        outside = (spec.rest < spec.lower - LIMIT_TOLERANCE) | (
            spec.rest > spec.upper + LIMIT_TOLERANCE)
        if np.any(outside):
            raise ValueError(
                f'rest posture outside the limits for joints {spec._names(outside)}: '
                f'rest {spec.rest}, lower {spec.lower}, upper {spec.upper}')
        for name, lo, hi in zip(spec.joint_names, spec.lower, spec.upper):
            _, _, urdf_lo, urdf_hi = joints[name]
            if urdf_lo <= urdf_hi and (lo < urdf_lo - 1e-6 or hi > urdf_hi + 1e-6):
                _LOG.warning(
                    'spec limits [%g, %g] of %s exceed the URDF limits [%g, %g]; '
                    'pybullet stops the joint at the URDF limits', lo, hi, name,
                    urdf_lo, urdf_hi)

        self._ee_link = links[spec.end_effector_link]
        self._links = links
        self._joints = joints   # name -> (index, type, lower, upper)
        self._indices = [joints[name][0] for name in spec.joint_names]
        self._column = {name: i for i, name in enumerate(spec.joint_names)}
        self._target = np.clip(spec.rest, spec.lower, spec.upper)
        self._restart_actuator()

        arm = set(spec.joint_names)
        for name, (index, kind, lo, hi) in joints.items():
            if name in arm or kind not in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC):
                continue
            hold = float(np.clip(0.0, lo, hi)) if lo <= hi else 0.0
            self._call(p.resetJointState, self._body, index, hold, 0.0)
            self._call(
                p.setJointMotorControl2, self._body, index, p.POSITION_CONTROL,
                targetPosition=hold, force=MOTOR_FORCE, positionGain=POSITION_GAIN,
                velocityGain=VELOCITY_GAIN)
        for index, q in zip(self._indices, self._target):
            self._call(p.resetJointState, self._body, index, float(q), 0.0)
        self._apply_drive()
        self._last_q = self.joint_state()[0]

    def _restart_actuator(self):
        """Forget queued commands: the motors hold the target in force from now on."""
        self._drive = self._target.copy()       # the motors' position targets
        self._queue = [(-math.inf, self._target.copy())]   # (physics step, target)

    def _apply_drive(self):
        # setJointMotorControlArray has no maxVelocity argument, so per joint.
        for index, q, vmax in zip(self._indices, self._drive, self.spec.max_velocity):
            self._call(
                p.setJointMotorControl2, self._body, index, p.POSITION_CONTROL,
                targetPosition=float(q), force=MOTOR_FORCE, positionGain=POSITION_GAIN,
                velocityGain=VELOCITY_GAIN, maxVelocity=float(vmax))

    def _require_open(self):
        if self._client is None:
            raise RuntimeError('FakeRobot is closed')

    # -- interface -----------------------------------------------------------

    @property
    def time(self):
        """Simulated seconds since construction (whole physics steps)."""
        return self._steps / self._rate

    @property
    def max_speed_ratio(self):
        """Largest |dq/dt| / max_velocity pybullet produced on any arm joint so far.

        Measured before the guard; above 1 + SPEED_TOLERANCE means the guard had
        to put a joint back on its limit (and logged it).
        """
        return self._max_speed_ratio

    @property
    def target(self):
        """The joint target in force (spec.joint_names order), a copy."""
        return self._target.copy()

    @property
    def drive(self):
        """What the motors are told now: the target after the actuator's delay and lag."""
        return self._drive.copy()

    def command(self, names, positions):
        """Accept a joint target for some or all arm joints, or refuse it whole.

        Refused commands raise CommandRejected, are logged, and leave the
        previous target in force - a half-applied command would be worse.
        """
        self._require_open()
        if not isinstance(names, str):
            names = list(names)
        reason, values = self._check(names, positions)
        if reason is not None:
            _LOG.warning('command rejected: %s', reason)
            raise CommandRejected(reason)
        target = self._target.copy()
        for name, q in zip(names, values):
            i = self._column[name]
            target[i] = min(max(q, self.spec.lower[i]), self.spec.upper[i])
        self._target = target
        if self._lagged:   # the motors get it after its delay, see _advance_actuator
            self._queue.append((self._steps, target.copy()))
        else:
            self._drive = target.copy()
            self._apply_drive()

    def _check(self, names, positions):
        """Return (why the command must be refused or None, positions as floats)."""
        if isinstance(names, str):
            return f'names must be a sequence of joint names, got the string {names!r}', None
        if not all(isinstance(name, str) for name in names):
            return f'joint names must be strings, got {names!r}', None
        try:
            if not isinstance(positions, np.ndarray):
                positions = list(positions)  # also takes generators; a scalar fails here
            values = np.asarray(positions, dtype=float)
        except (TypeError, ValueError):
            return f'positions are not numbers: {positions!r}', None
        if values.ndim != 1 or len(values) != len(names):
            return f'{len(names)} names but positions of shape {values.shape}', None
        if not names:
            return 'empty command', None
        unknown = [name for name in names if name not in self._column]
        if unknown:
            return f'unknown joints {unknown}; arm joints are {list(self.spec.joint_names)}', None
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            return f'duplicate joint names {duplicates}', None
        bad = [name for name, q in zip(names, values) if not math.isfinite(q)]
        if bad:
            return f'non-finite positions for {bad}: {values.tolist()}', None
        outside = []
        for name, q in zip(names, values):
            i = self._column[name]
            lo, hi = self.spec.lower[i], self.spec.upper[i]
            if q < lo - LIMIT_TOLERANCE or q > hi + LIMIT_TOLERANCE:
                outside.append(f'{name}={q:.6g} not in [{lo:.6g}, {hi:.6g}]')
        if outside:
            return 'positions outside the limits: ' + ', '.join(outside), None
        return None, values

    def step(self, duration):
        """Advance the physics by duration seconds, rounded to whole physics steps."""
        self._require_open()
        if not (math.isfinite(duration) and duration >= 0.0):
            raise ValueError(f'duration must be finite and >= 0, got {duration!r}')
        for _ in range(int(round(duration * self._rate))):
            if self._lagged:
                self._advance_actuator()
            self._call(p.stepSimulation)
            self._steps += 1
            self._verify_speed()

    def _advance_actuator(self):
        """One physics step of the actuator: each joint's delayed command, then the lag."""
        now = self._steps
        delayed = np.empty_like(self._drive)
        for j, delay in enumerate(self._delay_steps):
            delayed[j] = next(target[j] for step, target in reversed(self._queue)
                              if step <= now - delay)
        self._drive += self._blend * (delayed - self._drive)
        # The oldest command still needed is the last one every joint has reached.
        reached = [i for i, (step, _) in enumerate(self._queue)
                   if step <= now - self._delay_steps.max()]
        del self._queue[:reached[-1]]
        self._apply_drive()

    def _verify_speed(self):
        """Check the last step against max_velocity; put offenders back on the limit."""
        q, _ = self.joint_state()
        vmax = self.spec.max_velocity
        speed = np.abs(q - self._last_q) * self._rate
        ratio = speed / vmax
        self._max_speed_ratio = max(self._max_speed_ratio, float(ratio.max()))
        fast = ratio > 1.0 + SPEED_TOLERANCE
        if np.any(fast):
            # Warn once per robot; later corrections are counted (speed_corrections).
            log = _LOG.debug if self.speed_corrections else _LOG.warning
            log('joints %s moved at %s rad/s, above max_velocity %s; limiting (further '
                'corrections are logged at debug level)', self.spec._names(fast), speed[fast],
                vmax[fast])
            self.speed_corrections += 1
            for i in np.flatnonzero(fast):
                direction = math.copysign(1.0, q[i] - self._last_q[i])
                q[i] = self._last_q[i] + direction * vmax[i] * self._dt
                self._call(
                    p.resetJointState, self._body, self._indices[i], float(q[i]),
                    direction * float(vmax[i]))
        self._last_q = q

    def joint_state(self):
        """Arm joint positions and velocities in spec.joint_names order."""
        self._require_open()
        states = self._call(p.getJointStates, self._body, self._indices)
        positions = np.array([s[0] for s in states], dtype=float)
        velocities = np.array([s[1] for s in states], dtype=float)
        return positions, velocities

    def end_effector_pose(self):
        """World position (3,) and quaternion xyzw (4,) of the end-effector link frame."""
        self._require_open()
        if self._ee_link == -1:
            position, orientation = self._call(p.getBasePositionAndOrientation, self._body)
        else:
            state = self._call(
                p.getLinkState, self._body, self._ee_link, computeForwardKinematics=True)
            position, orientation = state[4], state[5]
        return np.array(position, dtype=float), np.array(orientation, dtype=float)

    @property
    def links(self):
        """Names of the URDF's links, the root first."""
        return tuple(self._links)

    @property
    def root_link(self):
        """Name of the URDF's root link (pybullet's base; its pose is the world pose)."""
        return next(name for name, index in self._links.items() if index == -1)

    def link_pose(self, link):
        """World position (3,) and quaternion xyzw (4,) of a URDF link frame, by name.

        Lets callers convert points from a frame other than the URDF root (e.g. a
        profile's base link) into pybullet's world.
        """
        self._require_open()
        if link not in self._links:
            raise ValueError(f'link {link!r} not found in {self.spec.urdf}; '
                             f'links there: {list(self._links)}')
        index = self._links[link]
        if index == -1:
            # pybullet's base pose is the root's inertial frame, not its URDF frame.
            position, orientation = self._call(p.getBasePositionAndOrientation, self._body)
            inertial = self._call(p.getDynamicsInfo, self._body, -1)[3:5]
            position, orientation = p.multiplyTransforms(
                position, orientation, *p.invertTransform(*inertial))
        else:
            state = self._call(p.getLinkState, self._body, index, computeForwardKinematics=True)
            position, orientation = state[4], state[5]
        return np.array(position, dtype=float), np.array(orientation, dtype=float)

    def reset_joints(self, positions, names=None):
        """Teleport joints to positions (clipped to their limits), at rest.

        Not a motion: for showing recorded postures exactly (rendering). `names`
        defaults to the arm (spec.joint_names order) and may name any other
        revolute/prismatic joint of the URDF (e.g. the other arm, for a picture).
        The targets become the new positions, so a later step() holds them.
        """
        self._require_open()
        names = list(self.spec.joint_names if names is None else names)
        q = np.asarray(positions, dtype=float)
        if q.shape != (len(names),) or not np.all(np.isfinite(q)):
            raise ValueError(f'expected {len(names)} finite joint positions, got {positions!r}')
        if len(set(names)) != len(names):
            raise ValueError(f'duplicate joint names {names!r}')
        movable = [n for n, j in self._joints.items()
                   if j[1] in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC)]
        unknown = [n for n in names if n not in movable]
        if unknown:
            raise ValueError(f'cannot reset {unknown}: not revolute/prismatic joints of '
                             f'{self.spec.urdf} ({movable})')
        target = self._target.copy()
        for name, value in zip(names, q):
            index, _, lo, hi = self._joints[name]
            if name in self._column:
                i = self._column[name]
                value = min(max(value, self.spec.lower[i]), self.spec.upper[i])
                target[i] = value
            else:
                value = min(max(value, lo), hi) if lo <= hi else value
                self._call(
                    p.setJointMotorControl2, self._body, index, p.POSITION_CONTROL,
                    targetPosition=float(value), force=MOTOR_FORCE,
                    positionGain=POSITION_GAIN, velocityGain=VELOCITY_GAIN)
            self._call(p.resetJointState, self._body, index, float(value), 0.0)
        self._target = target
        self._restart_actuator()
        self._apply_drive()
        self._last_q = self.joint_state()[0]

    # -- markers (visual only: no mass, no collision, invisible to the physics) --

    def set_marker(self, name, position, radius=0.03, rgba=(1.0, 0.0, 0.0, 1.0)):
        """Show a sphere at a world position; created on first use, moved afterwards."""
        self._require_open()
        position = [float(v) for v in position]
        if len(position) != 3 or not all(math.isfinite(v) for v in position):
            raise ValueError(f'marker position must be 3 finite numbers, got {position!r}')
        radius = float(radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f'marker radius must be > 0, got {radius!r}')
        rgba = tuple(float(v) for v in rgba)
        if len(rgba) != 4:
            raise ValueError(f'rgba must be 4 numbers, got {rgba!r}')
        marker = self._markers.get(name)
        if marker is not None and marker[1] != radius:
            self.remove_marker(name)
            marker = None
        if marker is None:
            shape = self._call(p.createVisualShape, p.GEOM_SPHERE, radius=radius,
                               rgbaColor=rgba)
            body = self._call(p.createMultiBody, baseMass=0.0, baseCollisionShapeIndex=-1,
                              baseVisualShapeIndex=shape, basePosition=position)
            self._markers[name] = (body, radius, rgba)
            return
        body, _, old_rgba = marker
        self._call(p.resetBasePositionAndOrientation, body, position, (0.0, 0.0, 0.0, 1.0))
        if rgba != old_rgba:
            self._call(p.changeVisualShape, body, -1, rgbaColor=rgba)
            self._markers[name] = (body, radius, rgba)

    def remove_marker(self, name):
        """Delete a marker; a name that is not shown is ignored."""
        self._require_open()
        marker = self._markers.pop(name, None)
        if marker is not None:
            self._call(p.removeBody, marker[0])

    def marker_position(self, name):
        """World position (3,) of a shown marker, as pybullet has it."""
        self._require_open()
        if name not in self._markers:
            raise KeyError(f'no marker {name!r}; shown: {sorted(self._markers)}')
        position, _ = self._call(p.getBasePositionAndOrientation, self._markers[name][0])
        return np.array(position, dtype=float)

    # -- rendering -------------------------------------------------------------

    def camera_image(self, width=320, height=240, target=None, distance=1.5, yaw=50,
                     pitch=-20, background=None, light_direction=None):
        """An RGB image (height, width, 3) uint8 from the software renderer.

        The camera orbits `target` (default: midway between the robot base and
        the end effector) at `distance`, with yaw/pitch in degrees. `background`
        (RGB 0..255) replaces the renderer's white where no body is drawn, so a
        white robot stands out; `light_direction` (world xyz, towards the light)
        overrides pybullet's default light.
        """
        self._require_open()
        if not self.meshes:
            raise RuntimeError('this FakeRobot was made without meshes; '
                               'FakeRobot(..., meshes=True) to take pictures')
        width, height = int(width), int(height)
        if width <= 0 or height <= 0:
            raise ValueError(f'image size must be positive, got {width}x{height}')
        if target is None:
            target = 0.5 * (np.asarray(self.spec.base_position) + self.end_effector_pose()[0])
        view = p.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[float(v) for v in target], distance=float(distance),
            yaw=float(yaw), pitch=float(pitch), roll=0.0, upAxisIndex=2)
        projection = p.computeProjectionMatrixFOV(
            fov=60.0, aspect=width / height, nearVal=0.01, farVal=100.0)
        light = {} if light_direction is None else {
            'lightDirection': [float(v) for v in light_direction]}
        image = self._call(
            p.getCameraImage, width, height, viewMatrix=view, projectionMatrix=projection,
            renderer=p.ER_TINY_RENDERER, **light)
        rgba = np.reshape(np.asarray(image[2], dtype=np.uint8), (height, width, 4))
        rgb = np.ascontiguousarray(rgba[:, :, :3])
        if background is not None:
            empty = np.reshape(np.asarray(image[4]), (height, width)) < 0
            rgb[empty] = np.asarray(background, dtype=np.uint8)
        return rgb

    def render(self, path, width=320, height=240, target=None, distance=1.5, yaw=50,
               pitch=-20):
        """Write a PNG snapshot with the software renderer (works without a display).

        The camera is camera_image()'s.
        """
        from PIL import Image  # only rendering needs pillow

        image = self.camera_image(width, height, target, distance, yaw, pitch)
        Image.fromarray(image).save(os.fspath(path), format='PNG')

    def close(self):
        """Hand the world back for the next robot of this arm (markers removed), or
        disconnect from the physics server; safe to call twice."""
        if self._client is None:
            return
        client, self._client = self._client, None
        try:
            for body, _, _ in self._markers.values():
                p.removeBody(body, physicsClientId=client)
            self._markers = {}
            if self._loaded_state is not None and _WORLDS.give(
                    self._world_key, (client, self._body, self._loaded_state)):
                return
        except BaseException:
            p.disconnect(physicsClientId=client)
            raise
        p.disconnect(physicsClientId=client)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
