"""Robot profiles: everything a new humanoid arm needs instead of retraining.

A profile (YAML, `config/robots/<name>.yaml`) names the URDF (a path relative to the
package share, an absolute path, or `example-robot-data:<relative path>`), the base and
end-effector frames, the four arm joints that play the canonical human angles (with
sign and offset: robot = sign * canonical + offset), joints held still, limits (never
wider than the URDF's), the rest pose, the control rate, the placement, bridge settings
and the actuator model. It is checked against the URDF at load, so a wrong joint name or
limit fails right away. A profile is a safety file: a key it does not know (a typo such
as `max_velocty`) is an error, never a silent fall-back to the URDF's faster limits.
"""
from dataclasses import dataclass, field
import difflib
import math
from pathlib import Path

import numpy as np
import yaml

from handshake_ros.learning.arm_demos import ANGLE_NAMES
from handshake_ros.robots.actuator_model import ActuatorModel, MAX_DELAY_S, MAX_TIME_CONSTANT_S
from handshake_ros.robots.arm_kinematics import ArmKinematics
from handshake_ros.robots.example_robot_data import example_robot_urdf
from handshake_ros.share_files import available_profiles, share_path

EXAMPLE_ROBOT_DATA = 'example-robot-data:'

#: The keys a profile may have, per section; anything else is refused.
ROBOT_KEYS = ('name', 'urdf', 'base_frame', 'end_effector_frame', 'arm', 'held_joints',
              'limits', 'rest', 'control_rate_hz', 'placement', 'bridge', 'actuator')
ARM_KEYS = ('joint', 'sign', 'offset')
LIMIT_KEYS = ('lower', 'upper', 'max_velocity')
PLACEMENT_KEYS = ('base_xyz',)
BRIDGE_KEYS = ('mode', 'speed_fraction', 'deadband_rad', 'resolution_rad', 'stale_after_s')
ACTUATOR_KEYS = ('delay_s', 'time_constant_s', 'joints')
ACTUATOR_JOINT_KEYS = ('delay_s', 'time_constant_s')
#: The driver interfaces a bridge can speak (pepper_bridge's `mode` parameter).
BRIDGE_MODES = ('joint_angles', 'joint_trajectory')
#: Above this a control rate (Hz) is a typo, not a robot.
MAX_CONTROL_RATE_HZ = 1000.0
#: The bridges' own stale_after_s parameter stops here too (s).
MAX_STALE_AFTER_S = 10.0


class ProfileError(ValueError):
    """A robot profile that does not fit its robot; the message names the file."""


@dataclass(frozen=True, eq=False)
class RobotProfile:
    name: str
    source: str                 # the YAML it came from
    urdf: Path
    base_frame: str
    end_effector_frame: str
    joints: tuple               # the arm joints, in canonical order
    sign: np.ndarray            # (4,)
    offset: np.ndarray          # (4,)
    lower: np.ndarray           # (4,) position limits used for commands
    upper: np.ndarray
    max_velocity: np.ndarray    # (4,) rad/s
    rest: np.ndarray            # (4,)
    held: dict                  # other joints -> fixed position
    control_rate: float
    bridge: dict = field(default_factory=dict)
    #: Robot base in the human responder's body frame (m), where evaluation and replay
    #: put the robot so that human meeting points are in reach.
    placement: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: How the real arm lags its commands (for the fake robot's `actuator: profile`);
    #: None is the ideal servo.
    actuator: ActuatorModel = None

    def to_robot(self, canonical):
        """Canonical human angles (..., 4) -> this robot's arm joints (..., 4)."""
        return np.asarray(canonical, dtype=float) * self.sign + self.offset

    def to_canonical(self, robot):
        return (np.asarray(robot, dtype=float) - self.offset) / self.sign

    def kinematics(self):
        return ArmKinematics(self.urdf, self.joints, self.base_frame, self.end_effector_frame,
                             locked=self.held)


def profile_path(name_or_path):
    """A profile by name (shipped in config/robots) or by path."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.is_file():
        return path
    return share_path('config') / 'robots' / f'{name_or_path}.yaml'


def _urdf_path(value, where):
    if not isinstance(value, str) or not value:
        raise ProfileError(f'{where}: urdf must be a path string')
    if value.startswith(EXAMPLE_ROBOT_DATA):
        try:
            return example_robot_urdf(value[len(EXAMPLE_ROBOT_DATA):])
        except FileNotFoundError as error:
            raise ProfileError(f'{where}: {error}') from error
    path = Path(value)
    if not path.is_absolute():
        path = share_path('urdf').parent / path
    if not path.is_file():
        raise ProfileError(f'{where}: URDF {path} does not exist')
    return path


def _known_keys(mapping, allowed, at):
    """Refuse keys outside `allowed`, suggesting the nearest known one."""
    for key in mapping:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), [str(a) for a in allowed], n=1)
            hint = (f'did you mean {close[0]!r}?' if close
                    else f'known: {", ".join(str(a) for a in allowed)}')
            raise ProfileError(f'{at}: unknown key {key!r}; {hint}')


def _mapping(value, at, allowed=None):
    """A section as a dict (absent or empty: {}); a list or scalar there is an error."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ProfileError(f'{at} must be a mapping (key: value), got {type(value).__name__} '
                           f'{value!r}')
    if allowed is not None:
        _known_keys(value, allowed, at)
    return value


def _text(mapping, key, where):
    value = mapping.get(key)
    if not isinstance(value, str) or not value:
        raise ProfileError(f'{where}: {key} must be a non-empty string, got {value!r}')
    return value


def _number(mapping, key, where, default=None, minimum=None, maximum=None,
            exclusive_minimum=None):
    """A finite number within the bounds given (`exclusive_minimum` < value)."""
    given = mapping.get(key, default)
    value = math.nan
    if isinstance(given, (int, float)) and not isinstance(given, bool):
        try:
            value = float(given)
        except OverflowError:   # an integer beyond any float
            pass
    if not math.isfinite(value):
        raise ProfileError(f'{where}: {key} must be a finite number, got {given!r}')
    above = ((exclusive_minimum is None or value > exclusive_minimum)
             and (minimum is None or value >= minimum))
    if not above or maximum is not None and value > maximum:
        low = (f'({exclusive_minimum:g}' if exclusive_minimum is not None
               else f'[{minimum:g}' if minimum is not None else '(-inf')
        high = f'{maximum:g}]' if maximum is not None else 'inf)'
        raise ProfileError(f'{where}: {key} must be in {low}, {high}, got {value:g}')
    return value


def _bridge(section, where):
    at = f'{where}: bridge'
    bridge = dict(_mapping(section, at, BRIDGE_KEYS))
    if 'mode' in bridge and bridge['mode'] not in BRIDGE_MODES:
        raise ProfileError(f'{at}: mode must be one of {", ".join(BRIDGE_MODES)}, '
                           f'got {bridge["mode"]!r}')
    if 'stale_after_s' in bridge:
        bridge['stale_after_s'] = _number(bridge, 'stale_after_s', at, exclusive_minimum=0.0,
                                          maximum=MAX_STALE_AFTER_S)
    if 'speed_fraction' in bridge:
        bridge['speed_fraction'] = _number(bridge, 'speed_fraction', at,
                                           exclusive_minimum=0.0, maximum=1.0)
    for key in ('deadband_rad', 'resolution_rad'):
        if key in bridge:
            bridge[key] = _number(bridge, key, at, minimum=0.0, maximum=np.pi)
    return bridge


def _actuator(section, joints, where):
    """The actuator model: values for all joints, then per-joint entries over them."""
    at = f'{where}: actuator'
    section = _mapping(section, at, ACTUATOR_KEYS)
    bounds = {'delay_s': MAX_DELAY_S, 'time_constant_s': MAX_TIME_CONSTANT_S}
    values = {key: np.full(len(joints), _number(section, key, at, 0.0, 0.0, bound))
              for key, bound in bounds.items()}
    per_joint = _mapping(section.get('joints'), f'{at}.joints', joints)
    for joint, entry in per_joint.items():
        joint_at = f'{at}.joints.{joint}'
        entry = _mapping(entry, joint_at, ACTUATOR_JOINT_KEYS)
        for key, bound in bounds.items():
            if key in entry:
                values[key][joints.index(joint)] = _number(entry, key, joint_at, None, 0.0,
                                                           bound)
    return ActuatorModel(values['delay_s'], values['time_constant_s'])


def _yaml(path, where):
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        line = f':{mark.line + 1}' if mark is not None else ''
        problem = getattr(error, 'problem', None) or str(error).splitlines()[0]
        raise ProfileError(f'{where}{line}: not valid YAML ({problem})') from error


def load_profile(name_or_path):
    """Read, check against the URDF and return a RobotProfile."""
    path = profile_path(name_or_path)
    where = str(path)
    if not path.is_file():
        raise ProfileError(f'no robot profile {name_or_path!r} ({path} does not exist); '
                           f'shipped: {", ".join(available_profiles())}')
    data = _yaml(path, where)
    if not isinstance(data, dict) or not isinstance(data.get('robot'), dict):
        raise ProfileError(f'{where}: expected a mapping with a "robot" section')
    _known_keys(data, ('robot',), where)
    robot = data['robot']
    _known_keys(robot, ROBOT_KEYS, f'{where}: robot')
    urdf = _urdf_path(robot.get('urdf'), where)
    arm = _mapping(robot.get('arm'), f'{where}: arm')
    _known_keys(arm, ANGLE_NAMES, f'{where}: arm')
    if set(arm) != set(ANGLE_NAMES):
        raise ProfileError(f'{where}: "arm" must map each of {", ".join(ANGLE_NAMES)} to '
                           f'{{joint, sign, offset}}')
    joints, sign, offset = [], [], []
    for angle in ANGLE_NAMES:
        at = f'{where}: arm.{angle}'
        entry = _mapping(arm[angle], at, ARM_KEYS)
        if not isinstance(entry.get('joint'), str):
            raise ProfileError(f'{at}: needs a joint name')
        joints.append(entry['joint'])
        sign.append(_number(entry, 'sign', at, 1.0))
        offset.append(_number(entry, 'offset', at, 0.0))
        if sign[-1] not in (1.0, -1.0):
            raise ProfileError(f'{at}: sign must be 1 or -1, got {sign[-1]}')
    if len(set(joints)) != len(joints):
        raise ProfileError(f'{where}: an arm joint is used twice: {joints}')
    held = _mapping(robot.get('held_joints'), f'{where}: held_joints')
    held = {str(k): _number(held, k, f'{where}: held_joints') for k in held}
    base_frame = _text(robot, 'base_frame', where)
    end_effector_frame = _text(robot, 'end_effector_frame', where)
    try:
        kinematics = ArmKinematics(urdf, joints, base_frame, end_effector_frame, locked=held)
    except (ValueError, FileNotFoundError) as error:
        raise ProfileError(f'{where}: {error}') from error
    limits = _mapping(robot.get('limits'), f'{where}: limits', joints)
    lower, upper, velocity = (kinematics.lower.copy(), kinematics.upper.copy(),
                              kinematics.max_velocity.copy())
    for i, joint in enumerate(joints):
        at = f'{where}: limits.{joint}'
        given = _mapping(limits.get(joint), at, LIMIT_KEYS)
        lower[i] = _number(given, 'lower', at, lower[i])
        upper[i] = _number(given, 'upper', at, upper[i])
        velocity[i] = _number(given, 'max_velocity', at, velocity[i])
        if (lower[i] < kinematics.lower[i] - 1e-9 or upper[i] > kinematics.upper[i] + 1e-9
                or not lower[i] < upper[i]):
            raise ProfileError(f'{at}: [{lower[i]}, {upper[i]}] does not fit the URDF limits '
                               f'[{kinematics.lower[i]}, {kinematics.upper[i]}]')
        if not 0 < velocity[i] <= kinematics.max_velocity[i] + 1e-9:
            raise ProfileError(f'{at}: max_velocity {velocity[i]} must be in (0, '
                               f'{kinematics.max_velocity[i]}] (the URDF value)')
    rest_map = _mapping(robot.get('rest'), f'{where}: rest', joints)
    if set(rest_map) != set(joints):
        raise ProfileError(f'{where}: rest must give a position for each arm joint {joints}')
    rest = np.array([_number(rest_map, j, f'{where}: rest') for j in joints])
    if np.any(rest < lower) or np.any(rest > upper):
        raise ProfileError(f'{where}: rest {rest.tolist()} is outside the limits')
    placement = _mapping(robot.get('placement'), f'{where}: placement', PLACEMENT_KEYS)
    placement = placement.get('base_xyz', [0.0, 0.0, 0.0])
    try:
        placement = np.array(placement, dtype=float)
    except (TypeError, ValueError):
        placement = np.full(1, np.nan)
    if placement.shape != (3,) or not np.isfinite(placement).all():
        raise ProfileError(f'{where}: placement.base_xyz must be 3 finite numbers (m)')
    name = robot.get('name', path.stem)
    if not isinstance(name, str) or not name:
        raise ProfileError(f'{where}: name must be a non-empty string, got {name!r}')
    return RobotProfile(
        name=name, source=where, urdf=urdf, base_frame=base_frame,
        end_effector_frame=end_effector_frame, joints=tuple(joints), sign=np.array(sign),
        offset=np.array(offset), lower=lower, upper=upper, max_velocity=velocity, rest=rest,
        held=held,
        control_rate=_number(robot, 'control_rate_hz', where, 30.0, exclusive_minimum=0.0,
                             maximum=MAX_CONTROL_RATE_HZ),
        bridge=_bridge(robot.get('bridge'), where),
        placement=placement,
        actuator=_actuator(robot.get('actuator'), joints, where))
