"""A robot profile derived from a URDF: which arm joint plays which human angle, and why.

The learnt motion lives in the canonical human arm angles (core/arm_chain.py, DESIGN.md
section 6): shoulder pitch about the body's y, shoulder roll about z after the pitch,
the upper-arm twist ("elbow yaw") about the upper arm, the elbow roll across it; at zero
the arm points forward, straight. A profile maps them affinely, robot = sign * canonical
+ offset, onto four joints of the robot's chain. For a serial chain that map is exact
(product of exponentials) when the four joints' axes at one reference posture are the
canonical chain's axes at the posture the reference stands for, in the same order;
link bends and shoulder offsets are left to the task-space IK.

How it is found, from the base link (x forward, y left, z up: REP-103) to the hand link:

1. The chain's 1-DoF revolute joints; every other joint of the chain (wrist, extra
   shoulder DoF, torso) is held at its URDF zero clipped into its limits, which is where
   the fake robot holds every joint it does not drive.
2. For each choice of four joints (twist before elbow, pitch and roll before the twist)
   and each reference posture (pitch and roll joints at 0 or +-pi/2, zeros first; twist
   and elbow at 0): the canonical posture the reference stands for (pitch and roll from
   the twist axis, the upper arm; twist and elbow from the forearm, or from the elbow
   axis when the forearm is straight; forearm and upper arm of comparable length,
   ARM_RATIO), angles within SNAP_DEG of a right angle snapped to it (links are designed
   at right angles; a bend of a few degrees, like Pepper's 9, is the IK's); each joint's
   axis compared with its canonical axis: within MAX_AXIS_DEG, the sign is that of their
   dot product and the offset puts the reference on the canonical posture (shifted by
   whole turns to fit the limits best).
3. Each candidate is scored on postures sampled from the learnt ProMP: the angle between
   the robot's upper arm (shoulder on the twist axis to the elbow joint) and forearm
   (elbow joint to hand) and the human's, plus 100 times the share of postures outside
   the joint limits (1 % counts as a degree), plus SWAP_PENALTY_DEG for
   a shoulder that turns about z before y (TALOS, TIAGo: roll before pitch is exact only
   with the arm level). The lowest score wins; above MAX_MEAN_ERROR_DEG the chain cannot
   realise the four angles and is refused.
4. Limits are the URDF's; the rest posture is the ProMP's start posture (the people's
   arms at their onset) clipped into the limits; the placement is fitted on the training
   split as `handshake evaluate --fit-placement` does.
"""
from dataclasses import dataclass, field
import difflib
import itertools
import math
from pathlib import Path
import tempfile
import textwrap

import numpy as np
import pinocchio as pin

from handshake_ros.core.arm_chain import arm_forward
from handshake_ros.learning.arm_demos import ANGLE_NAMES
from handshake_ros.robots.example_robot_data import example_robot_urdf

EXAMPLE_ROBOT_DATA = 'example-robot-data:'
#: A joint whose axis is further than this from its canonical axis cannot play it (deg);
#: Romeo's shoulder pitch axis is 26.5 degrees off y.
MAX_AXIS_DEG = 35.0
#: Reference angles this close to a multiple of pi/2 are snapped to it (deg).
SNAP_DEG = 15.0
#: A forearm within this angle of the upper arm is straight at the reference (deg).
STRAIGHT_DEG = 10.0
#: Added to the score of a roll-before-pitch shoulder (deg): it must be clearly better.
SWAP_PENALTY_DEG = 5.0
#: Above this mean deviation (deg) from the human arm the mapping is refused.
MAX_MEAN_ERROR_DEG = 30.0
#: Forearm (elbow joint to hand) over upper arm (shoulder to elbow joint): a person's is
#: about 1; a chain far outside is not an arm (a wrist's joints can look like a small one).
ARM_RATIO = (0.5, 2.0)
#: Reference positions tried for the pitch and roll joints.
REFERENCE_VALUES = (0.0, math.pi / 2, -math.pi / 2)
#: The rest posture keeps this far from the limits (rad).
REST_MARGIN = 0.02
#: Postures sampled from the ProMP for the score: trajectories x phases.
SAMPLE_TRAJECTORIES, SAMPLE_PHASES = 40, 11

_AXES = {'JointModelRX': (1.0, 0.0, 0.0), 'JointModelRY': (0.0, 1.0, 0.0),
         'JointModelRZ': (0.0, 0.0, 1.0)}
_CANONICAL_AXIS = {'shoulder_pitch': 'y', 'shoulder_roll': 'z after the pitch',
                   'elbow_yaw': 'the upper arm', 'elbow_roll': 'across the upper arm'}


class DerivationError(ValueError):
    """A URDF, link or chain a profile cannot be derived from; one line naming it."""


def resolve_urdf(spec):
    """The URDF file of a path or of `example-robot-data:RELATIVE`."""
    if not isinstance(spec, str) or not spec:
        raise DerivationError('--urdf must be a file or example-robot-data:PATH')
    if spec.startswith(EXAMPLE_ROBOT_DATA):
        try:
            return example_robot_urdf(spec[len(EXAMPLE_ROBOT_DATA):])
        except FileNotFoundError as error:
            raise DerivationError(str(error)) from error
    path = Path(spec)
    if not path.is_file():
        raise DerivationError(f'URDF {spec} does not exist')
    return path


def _read_model(path):
    try:
        return pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error)
        raise DerivationError(f'URDF {path}: Pinocchio cannot read it ({first})') from error


def _frame(model, path, name, what):
    if not model.existFrame(name):
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        close = difflib.get_close_matches(name, links, n=3)
        hint = f'; did you mean {", ".join(close)}?' if close else ''
        raise DerivationError(f'URDF {path}: no {what} link {name!r}{hint}')
    return model.getFrameId(name)


def _local_axis(joint):
    short = joint.shortname()
    if short in _AXES:
        return np.array(_AXES[short])
    if short == 'JointModelRevoluteUnaligned':
        return np.array(joint.extract().axis, dtype=float)
    return None


def _path(model, joint):
    """Joint ids from the root down to `joint` (0, the universe, left out)."""
    path = []
    while joint != 0:
        path.append(joint)
        joint = model.parents[joint]
    return path[::-1]


def _hold(model, joint_id):
    """Where the fake robot holds a joint it does not drive: 0, clipped into the limits."""
    joint = model.joints[joint_id]
    if joint.nq != 1:
        return None
    lower, upper = (model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q])
    return float(np.clip(0.0, lower, upper)) if lower <= upper else 0.0


def _snap(angle):
    quarter = round(angle / (math.pi / 2))
    snapped = quarter * math.pi / 2
    return snapped if abs(angle - snapped) <= math.radians(SNAP_DEG) else angle


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)))


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array(((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)))


def canonical_axes(angles):
    """The canonical chain's four joint axes (4, 3) in the body frame at `angles`."""
    pitch, roll, yaw, _ = angles
    shoulder = _ry(pitch) @ _rz(roll)
    return np.array([(0.0, 1.0, 0.0), _ry(pitch) @ (0.0, 0.0, 1.0), shoulder @ (1.0, 0.0, 0.0),
                     shoulder @ _rx(yaw) @ (0.0, 0.0, 1.0)])


def _comment(text, indent='  ', hanging='  '):
    """`text` as YAML comment lines of at most 99 characters."""
    lines = textwrap.wrap(text, 99, initial_indent=f'{indent}# ', break_on_hyphens=False,
                          subsequent_indent=f'{indent}# {hanging}')
    return '\n'.join(lines) + '\n'


def _flow(key, items):
    """`key: {a: 1, b: 2}` as YAML, wrapped under the key when long."""
    lines = textwrap.wrap(f'{key}: {{{", ".join(items)}}}', 99, initial_indent='  ',
                          subsequent_indent='    ', break_on_hyphens=False)
    return '\n'.join(lines) + '\n'


def _degrees(vector):
    return '(' + ', '.join(f'{v:+.2f}' for v in vector) + ')'


class _Chain:
    """The full model posed by chain-joint values, seen from the base frame."""

    def __init__(self, model, path, base, hand):
        self.model, self.path = model, path
        self.data = model.createData()
        self.base = _frame(model, path, base, 'base')
        self.hand = _frame(model, path, hand, 'hand')
        # The joints that move the hand but not the base (the base may hang off another
        # branch, e.g. a foot: the joints up to it are held, so it stays put).
        fixed = set(_path(model, model.frames[self.base].parentJoint))
        self.chain = [j for j in _path(model, model.frames[self.hand].parentJoint)
                      if j not in fixed]
        if not self.chain:
            raise DerivationError(f'URDF {path}: no joint moves hand link {hand!r} relative to '
                                  f'base link {base!r}')
        self.revolute = [j for j in self.chain if _local_axis(model.joints[j]) is not None]
        if len(self.revolute) < len(ANGLE_NAMES):
            names = ', '.join(model.names[j] for j in self.revolute) or 'none'
            raise DerivationError(
                f'URDF {path}: the chain {base} -> {hand} has {len(self.revolute)} revolute '
                f'joints ({names}); the human arm needs {len(ANGLE_NAMES)}')
        # Joints above the base and held chain joints stay where the fake robot holds them.
        self.q0 = pin.neutral(model)
        for j in range(1, model.njoints):
            hold = _hold(model, j)
            if hold is not None:
                self.q0[model.joints[j].idx_q] = hold
        self.axis = {j: _local_axis(model.joints[j]) for j in self.revolute}

    def name(self, joint):
        return self.model.names[joint]

    def limits(self, joint):
        m, index = self.model, self.model.joints[joint].idx_q
        return (float(m.lowerPositionLimit[index]), float(m.upperPositionLimit[index]),
                float(m.velocityLimit[self.model.joints[joint].idx_v]))

    def pose(self, values):
        """Forward kinematics with `values` (joint id -> rad) over the holds."""
        q = self.q0.copy()
        for joint, value in values.items():
            q[self.model.joints[joint].idx_q] = value
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, self.base)
        pin.updateFramePlacement(self.model, self.data, self.hand)
        base = self.data.oMf[self.base]
        self._rotation, self._origin = base.rotation.T, base.translation

    def origin(self, joint):
        return self._rotation @ (self.data.oMi[joint].translation - self._origin)

    def joint_axis(self, joint):
        return self._rotation @ self.data.oMi[joint].rotation @ self.axis[joint]

    def hand_position(self):
        return self._rotation @ (self.data.oMf[self.hand].translation - self._origin)

    def to_joint(self, joint, point):
        """A base-frame point in the frame of `joint` (to follow it to other postures)."""
        world = self._rotation.T @ point + self._origin
        return self.data.oMi[joint].actInv(world)

    def from_joint(self, joint, local):
        return self._rotation @ (self.data.oMi[joint].act(local) - self._origin)


@dataclass
class Candidate:
    joints: tuple             # joint ids in canonical order
    sign: np.ndarray
    offset: np.ndarray
    reference: tuple          # the four joints' reference positions
    canonical: np.ndarray     # the canonical posture the reference stands for
    axes: np.ndarray          # (4, 3) robot axes at the reference, base frame
    axis_error_deg: np.ndarray
    swapped: bool
    shoulder: np.ndarray      # the shoulder point on the twist axis, in the twist's frame
    error_deg: dict = field(default_factory=dict)
    inside_share: float = 0.0
    score: float = math.inf


def _reference_canonical(chain, roles, reference):
    """The four axes, the shoulder point (on the twist axis, in the twist's frame) and
    the canonical postures (two for a straight elbow) a reference posture stands for."""
    pitch_joint, roll_joint, twist_joint, elbow_joint = roles
    chain.pose(dict(zip(roles, reference)))
    axes = np.array([chain.joint_axis(j) for j in roles])
    first = chain.origin(min(pitch_joint, roll_joint))
    elbow = chain.origin(elbow_joint)
    along = float(axes[2] @ (elbow - first))
    length = float(np.linalg.norm(elbow - first))
    if length < 1e-6 or abs(along) < length * math.cos(math.radians(MAX_AXIS_DEG)):
        return axes, None, []       # the twist does not turn about the upper arm
    direction = math.copysign(1.0, along)
    twist_origin = chain.origin(twist_joint)
    shoulder = twist_origin + float((first - twist_origin) @ axes[2]) * axes[2]
    shoulder_local = chain.to_joint(twist_joint, shoulder)
    upper = direction * axes[2]
    roll = math.asin(float(np.clip(upper[1], -1.0, 1.0)))
    if math.hypot(upper[0], upper[2]) > 1e-3:
        pitch = math.atan2(-upper[2], upper[0])
    else:                           # arm sideways: any pitch, take the roll axis's
        pitch = math.atan2(axes[1][0], axes[1][2])
    pitch, roll = _snap(pitch), _snap(roll)
    into_upper = (_ry(pitch) @ _rz(roll)).T
    forearm = chain.hand_position() - elbow
    ratio = np.linalg.norm(forearm) / max(float(np.linalg.norm(elbow - shoulder)), 1e-9)
    if not ARM_RATIO[0] <= ratio <= ARM_RATIO[1]:
        return axes, shoulder_local, []     # e.g. the wrist's joints, a small arm of its own
    f = into_upper @ (forearm / np.linalg.norm(forearm))
    bend = math.hypot(f[1], f[2])
    elbow_angle = math.atan2(bend, f[0])
    if elbow_angle > math.radians(STRAIGHT_DEG):
        yaws = [math.atan2(f[2], f[1])]
    else:                           # straight: the twist from the elbow axis, both ways
        v = into_upper @ axes[3]
        yaw = math.atan2(-v[1], v[2])
        yaws = [yaw, yaw + math.pi]
        elbow_angle = 0.0
    postures = [np.array([pitch, roll, _snap(math.remainder(y, 2 * math.pi)),
                          _snap(elbow_angle)]) for y in yaws]
    return axes, shoulder_local, postures


class _Samples:
    """Canonical postures from the learnt ProMP and the human arm's directions there."""

    def __init__(self, promp):
        trajectories = promp.sample(np.random.default_rng(0), SAMPLE_TRAJECTORIES,
                                    steps=SAMPLE_PHASES)
        self.angles = trajectories.reshape(-1, trajectories.shape[-1])
        elbow, wrist = arm_forward(self.angles, 1.0, 1.0)
        self.upper, self.forearm = elbow, wrist - elbow
        self.start = promp.marginal(0.0)[0]


def _fit_turns(offset, sign, angles, lower, upper):
    """Offsets shifted by whole turns so that most sampled postures are in the limits."""
    best = offset.copy()
    for i in range(len(offset)):
        options = [offset[i] + 2 * math.pi * k for k in (0, -1, 1)]
        inside = [np.mean((sign[i] * angles[:, i] + o >= lower[i])
                          & (sign[i] * angles[:, i] + o <= upper[i])) for o in options]
        best[i] = options[int(np.argmax(inside))]
    return best


def _unit(vectors):
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def _score(chain, candidate, samples, limits):
    lower, upper = limits[:, 0], limits[:, 1]
    q = samples.angles * candidate.sign + candidate.offset
    inside = np.all((q >= lower) & (q <= upper), axis=1)
    upper_arm, forearm = [], []
    twist, elbow = candidate.joints[2], candidate.joints[3]
    for row in q:
        chain.pose(dict(zip(candidate.joints, row)))
        at_elbow = chain.origin(elbow)
        upper_arm.append(at_elbow - chain.from_joint(twist, candidate.shoulder))
        forearm.append(chain.hand_position() - at_elbow)
    cosines = [np.sum(_unit(np.array(r)) * _unit(h), axis=1)
               for r, h in ((upper_arm, samples.upper), (forearm, samples.forearm))]
    errors = [np.degrees(np.arccos(np.clip(c, -1.0, 1.0))) for c in cosines]
    candidate.error_deg = {'upper_arm_mean': float(errors[0].mean()),
                           'forearm_mean': float(errors[1].mean()),
                           'upper_arm_p95': float(np.percentile(errors[0], 95)),
                           'forearm_p95': float(np.percentile(errors[1], 95))}
    candidate.inside_share = float(inside.mean())
    mean = (errors[0].mean() + errors[1].mean()) / 2
    candidate.score = (mean + 100.0 * (1.0 - candidate.inside_share)
                       + (SWAP_PENALTY_DEG if candidate.swapped else 0.0))


def _role_choices(revolute):
    """(pitch, roll, twist, elbow) joint ids: twist before elbow, the shoulder before."""
    for twist, elbow in itertools.combinations(revolute, 2):
        before = [j for j in revolute if j < twist]
        for pitch, roll in itertools.permutations(before, 2):
            yield (pitch, roll, twist, elbow)


def find_mapping(chain, samples):
    """The best Candidate over joint choices and reference postures (see module doc)."""
    seen, candidates = set(), []
    cos_limit = math.cos(math.radians(MAX_AXIS_DEG))
    for roles in _role_choices(chain.revolute):
        limits = np.array([chain.limits(j) for j in roles])
        for shoulder in itertools.product(REFERENCE_VALUES, repeat=2):
            reference = (*shoulder, 0.0, 0.0)
            axes, shoulder_point, postures = _reference_canonical(chain, roles, reference)
            for canonical in postures:
                dots = np.sum(axes * canonical_axes(canonical), axis=1)
                if np.any(np.abs(dots) < cos_limit):
                    continue
                sign = np.sign(dots)
                offset = np.array(reference) - sign * canonical
                offset = _fit_turns(offset, sign, samples.angles, limits[:, 0], limits[:, 1])
                key = (roles, tuple(sign), tuple(np.round(np.mod(offset, 2 * np.pi), 3)))
                if key in seen:
                    continue
                seen.add(key)
                candidate = Candidate(
                    joints=roles, sign=sign, offset=offset, reference=reference,
                    canonical=canonical, axes=axes,
                    axis_error_deg=np.degrees(np.arccos(np.clip(np.abs(dots), 0.0, 1.0))),
                    swapped=roles[1] < roles[0], shoulder=shoulder_point)
                _score(chain, candidate, samples, limits)
                candidates.append(candidate)
    if not candidates:
        chain.pose({})
        axes = '; '.join(f'{chain.name(j)} {_degrees(chain.joint_axis(j))}'
                         for j in chain.revolute)
        raise DerivationError(
            f'URDF {chain.path}: the chain cannot realise the four human arm angles: no four '
            f'of its joints turn about y (pitch), z (roll), the upper arm (twist) and across '
            f'it (elbow), in that order, within {MAX_AXIS_DEG:g} degrees at any reference '
            f'posture (axes at zero: {axes})')
    best = min(candidates, key=lambda c: c.score)
    mean = (best.error_deg['upper_arm_mean'] + best.error_deg['forearm_mean']) / 2
    if mean > MAX_MEAN_ERROR_DEG:
        names = ', '.join(chain.name(j) for j in best.joints)
        raise DerivationError(
            f'URDF {chain.path}: the chain cannot realise the four human arm angles: the best '
            f'four joints ({names}) put the upper arm and forearm {mean:.0f} degrees from the '
            f'human arm on average (at most {MAX_MEAN_ERROR_DEG:g})')
    return best


@dataclass
class Derivation:
    """A derived profile and its explanation; `yaml_text()` is the profile file."""

    name: str
    urdf: str                 # as given (a path or example-robot-data:PATH)
    urdf_path: Path
    base: str
    hand: str
    joints: tuple             # names, canonical order
    candidate: Candidate
    held: dict
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    rest: np.ndarray
    rest_canonical: np.ndarray
    reasons: list
    placement: np.ndarray = None      # None: not fitted

    @property
    def sign(self):
        return self.candidate.sign

    @property
    def offset(self):
        return self.candidate.offset

    def explanation(self):
        c = self.candidate
        e = c.error_deg
        lines = [f'{self.name}: {self.base} -> {self.hand} of {self.urdf}', *self.reasons,
                 'held (the fake robot holds them there too): '
                 + (', '.join(f'{k} {v:g}' for k, v in self.held.items()) or 'none'),
                 f'on {SAMPLE_TRAJECTORIES * SAMPLE_PHASES} postures of the learnt ProMP: '
                 f'upper arm {e["upper_arm_mean"]:.1f} deg from the human one on average '
                 f'(p95 {e["upper_arm_p95"]:.1f}), forearm {e["forearm_mean"]:.1f} '
                 f'(p95 {e["forearm_p95"]:.1f}); {c.inside_share:.0%} within the joint '
                 f'limits']
        if c.swapped:
            lines.append('approximate: this shoulder turns about z (roll) before y (pitch), '
                         'the human one the other way round; the two agree with the arm '
                         'level and drift apart as it points down (the IK corrects the final '
                         'posture)')
        if self.placement is None:
            lines.append('placement: not fitted (no training episodes given)')
        else:
            lines.append(f'placement base_xyz {self.placement.tolist()} (fitted on the '
                         f'training split)')
        return '\n'.join(lines)

    def yaml_text(self):
        c, e = self.candidate, self.candidate.error_deg
        reference = ', '.join(f'{n} {v:+.4f}' for n, v in zip(self.joints, c.reference))
        arm = ''.join(
            f'    {angle}: {{joint: {joint}, sign: {int(s)}, offset: {o:.4f}}}\n'
            for angle, joint, s, o in zip(ANGLE_NAMES, self.joints, c.sign, c.offset))
        limits = '; '.join(f'{n} [{lo:.3f}, {hi:.3f}] rad, {v:g} rad/s' for n, lo, hi, v in
                           zip(self.joints, self.lower, self.upper, self.max_velocity))
        placement = ([0.0, 0.0, 0.0] if self.placement is None
                     else [round(float(v), 2) for v in self.placement])
        text = _comment(f'{self.name}: generated by `handshake profile --urdf {self.urdf} '
                        f'--base {self.base} --hand {self.hand}`; '
                        'handshake_ros/robots/profile_derivation.py explains the method. '
                        'Edit freely: it is checked against the URDF at load like any '
                        'profile.', indent='')
        text += (f'robot:\n  name: {self.name}\n  urdf: {self.urdf}\n'
                 f'  base_frame: {self.base}\n  end_effector_frame: {self.hand}\n')
        text += _comment(f'At the reference posture {reference} (other joints as held) the '
                         f'human arm is at canonical {_degrees(c.canonical)} rad, and:')
        for reason in self.reasons:
            text += _comment(reason, hanging='    ')
        if c.swapped:
            text += _comment('APPROXIMATE: this shoulder turns about z (roll) before y '
                             '(pitch), the human one the other way round; they agree with '
                             'the arm level and drift apart as it points down. The task-space '
                             'IK still puts the final posture on the target.')
        text += _comment(f"On the learnt ProMP's postures the upper arm is "
                         f'{e["upper_arm_mean"]:.1f} deg from the human one on average (p95 '
                         f'{e["upper_arm_p95"]:.1f}), the forearm {e["forearm_mean"]:.1f} deg '
                         f'(p95 {e["forearm_p95"]:.1f}); {c.inside_share:.0%} of them are '
                         'within the limits.')
        text += '  arm:\n' + arm
        text += _comment('Wrist, extra shoulder and torso joints of the chain: the URDF zero '
                         'clipped into the limits, where the fake robot holds every joint it '
                         'does not drive.')
        text += _flow('held_joints', [f'{k}: {v:g}' for k, v in self.held.items()])
        text += _comment(f"The URDF's: {limits}.")
        text += '  limits: {}\n'
        text += _comment("The learnt ProMP's start posture (the people's arms at their "
                         f'onset, canonical {_degrees(self.rest_canonical)}), within the '
                         'limits.')
        text += _flow('rest', [f'{n}: {v:.2f}' for n, v in zip(self.joints, self.rest)])
        text += '  control_rate_hz: 30.0\n'
        text += _comment("Robot base in the human responder's body frame (origin SpineBase, "
                         'x towards the partner), so that the mean human meeting point is '
                         "where this robot's learnt final posture puts its hand; "
                         + ('NOT FITTED: run `handshake profile` with --data, or `handshake '
                            'evaluate --fit-placement`.' if self.placement is None else
                            'fitted on the training split as by `handshake evaluate '
                            '--fit-placement` (rounded to 1 cm).'))
        text += f'  placement: {{base_xyz: {placement}}}\n'
        text += '  bridge:\n    mode: joint_trajectory\n    stale_after_s: 0.2\n'
        text += _comment("No actuator model (the fake robot's `actuator: profile` is then "
                         'ideal): add delay_s and time_constant_s measured on the real arm.')
        return text


def _reasons(chain, candidate):
    out = []
    for angle, joint, axis, err, s, o in zip(ANGLE_NAMES, candidate.joints, candidate.axes,
                                             candidate.axis_error_deg, candidate.sign,
                                             candidate.offset):
        out.append(f'{angle} <- {chain.name(joint)}: axis {_degrees(axis)} at the '
                   f'reference, {err:.0f} deg from the human {angle} axis '
                   f'({_CANONICAL_AXIS[angle]}); {chain.name(joint)} = {int(s):+d} * {angle} '
                   f'{o:+.4f}')
    return out


def derive_profile(urdf, base, hand, promp, name=None, training_episodes=None):
    """A Derivation of the profile of the arm `base` -> `hand` of `urdf` (a path or
    example-robot-data:PATH); `promp` the learnt canonical ProMP; with
    `training_episodes` the placement is fitted on them."""
    path = resolve_urdf(urdf)
    model = _read_model(path)
    chain = _Chain(model, path, base, hand)
    chain.pose({})
    at_zero = chain.hand_position()
    if at_zero[1] > 0.0:
        raise DerivationError(
            f'URDF {path}: base link {base!r} has hand link {hand!r} at y = {at_zero[1]:+.3f} '
            f'm (left) at the URDF zero: the base must be x forward, y left, z up (REP-103) '
            f'and the arm a right arm')
    samples = _Samples(promp)
    candidate = find_mapping(chain, samples)
    names = tuple(chain.name(j) for j in candidate.joints)
    held = {chain.name(j): _hold(model, j) for j in chain.chain
            if j not in candidate.joints and _hold(model, j) is not None}
    limits = np.array([chain.limits(j) for j in candidate.joints])
    lower, upper, velocity = limits[:, 0], limits[:, 1], limits[:, 2]
    rest = candidate.sign * samples.start + candidate.offset
    rest = np.round(np.clip(rest, lower + REST_MARGIN, upper - REST_MARGIN), 2)
    rest = np.clip(rest, lower, upper)
    derivation = Derivation(
        name=name or path.stem,
        urdf=urdf if urdf.startswith(EXAMPLE_ROBOT_DATA) else str(path.resolve()),
        urdf_path=path, base=base, hand=hand,
        joints=names, candidate=candidate, held=held, lower=lower, upper=upper,
        max_velocity=velocity, rest=rest, rest_canonical=samples.start,
        reasons=_reasons(chain, candidate))
    if training_episodes is not None:
        derivation.placement = fit_placement(derivation, promp, training_episodes)
    return derivation


def load_derived(derivation):
    """The RobotProfile of a Derivation, checked by the profile loader like any file."""
    from handshake_ros.robots.robot_profile import load_profile
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f'{derivation.name}.yaml'
        path.write_text(derivation.yaml_text())
        return load_profile(path)


def fit_placement(derivation, promp, episodes):
    """`handshake evaluate --fit-placement` for the derived profile, rounded to 1 cm."""
    from handshake_ros.evaluation.closed_loop import robot_placement
    profile = load_derived(derivation)
    placement = robot_placement(profile, profile.kinematics(), promp, episodes)
    return np.round(placement, 2) + 0.0
