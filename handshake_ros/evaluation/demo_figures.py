"""Figures of `handshake demo`: the paper's Fig. "Hand Location Prediction Example" as
snapshot panels, and the fake robot meeting the partner's hand as a GIF or a frame strip
(the partner's right arm drawn as a chain of beads, a legend from LEGEND_MIN_HEIGHT up).

Every point is in the robot base frame (the profile's base_frame, e.g. Pepper's torso);
the pybullet renderings convert them to the world with the base link's pose, since the
URDF root (Pepper's base_footprint) is not the base frame. The robot is not simulated
again for a rendering: each frame resets the arm to the recorded measured joints, so the
picture is exactly the recorded posture. Rendering uses pybullet's tiny (software)
renderer and needs no display.
"""
import math
import os
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
from matplotlib.lines import Line2D  # noqa: E402  (the backend must be chosen first)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from handshake_ros.core.kinect_joints import UPPER  # noqa: E402

#: The 14 bones between the 15 upper-body joints (a tree rooted at SpineBase).
UPPER_BODY_BONES = tuple((UPPER[a], UPPER[b]) for a, b in (
    ('SpineBase', 'SpineMid'), ('SpineMid', 'SpineShoulder'), ('SpineShoulder', 'Neck'),
    ('Neck', 'Head'), ('SpineBase', 'HipLeft'), ('SpineBase', 'HipRight'),
    ('SpineShoulder', 'ShoulderLeft'), ('ShoulderLeft', 'ElbowLeft'),
    ('ElbowLeft', 'WristLeft'), ('WristLeft', 'HandLeft'),
    ('SpineShoulder', 'ShoulderRight'), ('ShoulderRight', 'ElbowRight'),
    ('ElbowRight', 'WristRight'), ('WristRight', 'HandRight')))
#: The reaching arm's bones, drawn in colour so the reach stands out from the body.
RIGHT_ARM_BONES = frozenset(UPPER_BODY_BONES[-4:])
HAND = UPPER['HandRight']

SNAPSHOT_SIZE_IN = (15.0, 6.2)
SNAPSHOT_DPI = 100
"""plot_prediction_snapshots writes SNAPSHOT_SIZE_IN * SNAPSHOT_DPI pixels (1500 x 620)."""

#: Style of each element: (label, matplotlib plot keywords).
_STYLE = {
    'hand': ('tracked right hand', dict(marker='o', ms=7, color='C0', ls='none')),
    'truth': ('final hand (recorded)', dict(marker='o', ms=11, mfc='none', mec='C0',
                                            mew=1.5, ls='none')),
    'prediction': ('predicted final hand', dict(marker='*', ms=17, color='C1', mec='k',
                                                mew=0.5, ls='none')),
    'target': ('blended target', dict(marker='X', ms=8, color='C2', mec='k', mew=0.5,
                                      ls='none')),
    'robot': ('robot hand', dict(marker='s', ms=8, color='C3', mec='k', mew=0.5, ls='none')),
    'base': ('robot base frame', dict(marker='P', ms=9, color='0.4', ls='none')),
}
_VIEWS = ((0, 2, 'side view', 'x (m)', 'z (m)'), (0, 1, 'top view', 'x (m)', 'y (m)'))


def snapshot_frames(count, fractions, onset_index=0):
    """Frame indices at the given fractions of [onset_index, count - 1]."""
    if count <= onset_index:
        raise ValueError(f'onset_index {onset_index} is not before the end ({count} frames)')
    span = count - 1 - onset_index
    return [onset_index + int(round(float(np.clip(f, 0.0, 1.0)) * span)) for f in fractions]


def _check_points(name, value, count):
    value = np.asarray(value, dtype=float)
    if value.shape != (count, 3):
        raise ValueError(f'{name} must have shape ({count}, 3), got {value.shape}')
    return value


def _limits(points, margin=0.08):
    """Limits per axis: [min, max] of the finite points plus a margin."""
    finite = points[np.all(np.isfinite(points), axis=1)]
    low, high = finite.min(axis=0) - margin, finite.max(axis=0) + margin
    return low, high


def _equal_box(low, high, a, b, aspect):
    """Limits of axes a, b widened so that one metre is as long on both (box aspect)."""
    centre = 0.5 * (low + high)
    width, height = high[a] - low[a], high[b] - low[b]
    width, height = max(width, height / aspect), max(height, width * aspect)
    return ((centre[a] - width / 2, centre[a] + width / 2),
            (centre[b] - height / 2, centre[b] + height / 2))


def plot_prediction_snapshots(path, skeletons, predictions, targets, robot_hand,
                              fractions=(0, .25, .5, .75, 1.0), onset_index=0, title='',
                              period=None):
    """Side and top views of the handshake at fractions of the episode (one column each).

    Shows why the robot can move early: the predicted final hand is near the recorded
    final hand long before the tracked hand gets there, and the blended target slides
    from the prediction to the tracked hand. Inputs are robot base frame arrays over T
    frames from the partner's onset to arrival: skeletons (T, 15, 3), predictions,
    targets and robot_hand (T, 3); NaN (nothing yet) is left out. `period` (s per frame)
    adds the time to each column's title.
    """
    skeletons = np.asarray(skeletons, dtype=float)
    if skeletons.ndim != 3 or skeletons.shape[1:] != (len(UPPER), 3):
        raise ValueError(f'skeletons must have shape (T, {len(UPPER)}, 3), '
                         f'got {skeletons.shape}')
    count = len(skeletons)
    predictions, targets, robot_hand = (
        _check_points(name, value, count) for name, value in (
            ('predictions', predictions), ('targets', targets), ('robot_hand', robot_hand)))
    frames = snapshot_frames(count, fractions, onset_index)
    hands = skeletons[:, HAND]
    truth = hands[-1]
    shown = np.concatenate([skeletons[frames].reshape(-1, 3), predictions[frames],
                            targets[frames], robot_hand[onset_index:], hands[onset_index:],
                            np.zeros((1, 3))])
    if not np.isfinite(shown).all(axis=1).any():
        raise ValueError('nothing finite to plot')
    low, high = _limits(shown)

    # One scale (m per pixel) everywhere and the same limits in every panel of a row,
    # so distances read alike and motion between columns is visible.
    extents = [high[b] - low[b] for _, b, *_ in _VIEWS]
    fig, axes = plt.subplots(len(_VIEWS), len(frames), figsize=SNAPSHOT_SIZE_IN,
                             squeeze=False, gridspec_kw={'height_ratios': extents})
    fig.subplots_adjust(left=0.045, right=0.995, top=0.86 if title else 0.91, bottom=0.15,
                        wspace=0.08, hspace=0.12)
    for row, (a, b, view, xlabel, ylabel) in enumerate(_VIEWS):
        box = axes[row][0].get_position()
        aspect = box.height * fig.get_figheight() / (box.width * fig.get_figwidth())
        xlim, ylim = _equal_box(low, high, a, b, aspect)
        for col, k in enumerate(frames):
            ax = axes[row][col]
            _draw_panel(ax, a, b, skeletons[k], hands[onset_index:k + 1], truth,
                        predictions[k], targets[k], robot_hand[onset_index:k + 1])
            ax.set_xlim(*xlim)
            ax.set_ylim(*ylim)
            ax.set_aspect('equal', adjustable='box')
            ax.grid(True, lw=0.3, color='0.85')
            ax.tick_params(labelsize=7)
            if col == 0:
                ax.set_ylabel(f'{view}\n{ylabel}', fontsize=9)
            else:
                ax.tick_params(labelleft=False)
            if row == len(_VIEWS) - 1:
                ax.set_xlabel(xlabel, fontsize=8)
            if row == 0:
                fraction = (k - onset_index) / max(count - 1 - onset_index, 1)
                when = '' if period is None else f', t = {(k - onset_index) * period:.2f} s'
                ax.set_title(f'{100 * fraction:.0f} % of the reach{when}', fontsize=10)
    handles = [Line2D([], [], color='0.55', lw=1.5, marker='.', label='partner skeleton'),
               Line2D([], [], color='C0', lw=2.2, label='partner right arm')]
    handles += [Line2D([], [], label=label, **style) for label, style in _STYLE.values()]
    fig.legend(handles=handles, loc='lower center', ncol=len(handles), fontsize=9,
               frameon=False)
    fig.text(0.5, 0.065, 'robot base frame: x towards the partner, z up; thin lines: '
             'paths since the onset', ha='center', fontsize=8, color='0.35')
    if title:
        fig.suptitle(title, fontsize=12)
    fig.savefig(os.fspath(path), dpi=SNAPSHOT_DPI)
    plt.close(fig)


def _draw_panel(ax, a, b, skeleton, hand_path, truth, prediction, target, robot_path):
    for i, j in UPPER_BODY_BONES:
        right = (i, j) in RIGHT_ARM_BONES
        ax.plot(skeleton[[i, j], a], skeleton[[i, j], b], color='C0' if right else '0.55',
                lw=2.2 if right else 1.5, solid_capstyle='round', zorder=2)
    ax.plot(skeleton[:, a], skeleton[:, b], '.', color='0.35', ms=4, zorder=3)
    ax.plot(hand_path[:, a], hand_path[:, b], color='C0', lw=0.8, alpha=0.6, zorder=2)
    ax.plot(robot_path[:, a], robot_path[:, b], color='C3', lw=0.8, alpha=0.6, zorder=2)
    for key, point in (('base', np.zeros(3)), ('truth', truth), ('hand', hand_path[-1]),
                       ('prediction', prediction), ('target', target),
                       ('robot', robot_path[-1])):
        ax.plot(point[a], point[b], zorder=4, **_STYLE[key][1])


# -- pybullet renderings --------------------------------------------------------------

#: Joints outside the arm to pose for the picture, by URDF file stem: the other arm
#: hangs down (the arm's rest posture mirrored) instead of pointing forward where
#: FakeRobot holds it (0 or the nearest limit), which would read as the reaching arm.
DEFAULT_POSTURES = {
    'pepper': {'LShoulderPitch': 1.5, 'LShoulderRoll': 0.1, 'LElbowYaw': -1.2,
               'LElbowRoll': -0.3},
    'elenoide': {'L_shoulder_pitch': 1.45, 'L_shoulder_roll': 0.1, 'L_shoulder_yaw': -1.5,
                 'L_elbow_flexion': -0.25},
    'romeo_small': {'LShoulderPitch': 1.4, 'LShoulderYaw': 0.1, 'LElbowRoll': -1.4,
                    'LElbowYaw': -0.3},
}
MARKER_RGBA = (0.9, 0.05, 0.05, 1.0)
MARKER_RADIUS = 0.04
#: The partner's right arm, shoulder to hand (UPPER indices), drawn as a chain of beads.
PARTNER_ARM = tuple(UPPER[name] for name in ('ShoulderRight', 'ElbowRight', 'WristRight',
                                             'HandRight'))
ARM_RGBA = (0.95, 0.6, 0.15, 1.0)
ARM_RADIUS = 0.022
BEADS_PER_BONE = 14
"""Beads of ARM_RADIUS this many per bone overlap into a tube for bones up to 0.6 m (the
software renderer draws no lines)."""
CAMERA_YAW = 55.0
"""Degrees: the camera looks from the front right (+x, -y), so the arm reaching
forward is not hidden behind the torso."""
CAMERA_PITCH = -20.0
BACKGROUND = (205, 215, 228)
LIGHT_DIRECTION = (2.0, -1.5, 2.0)
"""World direction towards the light: front right, above (the camera's side)."""
FRAME_MARGIN = 0.14
"""Metres added around the framed points (link origins, not link surfaces: the head)."""
_FOV = 60.0          # FakeRobot.camera_image's vertical field of view, degrees


def shipped_base_frame(spec):
    """The base_frame of the shipped robot profile this ArmSpec was made from.

    An ArmSpec does not name the base frame; guessing the URDF root would put Pepper's
    points 0.82 m too low, so an arm no shipped profile matches is refused.
    """
    from handshake_ros.robots.robot_profile import (available_profiles, load_profile,
                                                    ProfileError)

    frames = set()
    for name in available_profiles():
        try:
            profile = load_profile(name)
        except ProfileError:        # e.g. a robot whose URDF package is not installed
            continue
        if (Path(profile.urdf).resolve() == Path(spec.urdf).resolve()
                and tuple(profile.joints) == spec.joint_names
                and profile.end_effector_frame == spec.end_effector_link):
            frames.add(profile.base_frame)
    if len(frames) != 1:
        raise ValueError(
            f'which link of {spec.urdf} is the robot base frame? no single shipped profile '
            f'has this arm (found {sorted(frames)}); pass base_frame= or a RobotProfile')
    return frames.pop()


class MeetingScene:
    """A FakeRobot posed frame by frame at recorded joints, with the partner hand shown.

    `spec` is an ArmSpec or a RobotProfile. Points come in the robot base frame, which is
    the link `base_frame` (default: the profile's base_frame; for an ArmSpec that of the
    shipped profile with the same URDF and arm, see shipped_base_frame), or, with
    `base_position`, the point of the pybullet world given there (axes as the URDF root's
    unless base_frame names a link).
    """

    def __init__(self, spec, base_frame=None, base_position=None, posture=None):
        from handshake_ros.sim.fake_robot import ArmSpec, FakeRobot
        from handshake_ros.sim.pybullet_module import import_pybullet
        p = import_pybullet()

        if not isinstance(spec, ArmSpec):      # a RobotProfile
            base_frame = base_frame or spec.base_frame
            spec = ArmSpec(urdf=str(spec.urdf), joint_names=spec.joints, lower=spec.lower,
                           upper=spec.upper, max_velocity=spec.max_velocity,
                           end_effector_link=spec.end_effector_frame, rest=spec.rest)
        if base_frame is None and base_position is None:
            base_frame = shipped_base_frame(spec)
        self.spec = spec
        self.robot = FakeRobot(spec, gravity=False, meshes=True)
        try:
            if posture is None:
                posture = DEFAULT_POSTURES.get(Path(spec.urdf).stem, {})
            if posture:
                self.robot.reset_joints(list(posture.values()), names=list(posture))
            if base_frame is not None:
                origin, quaternion = self.robot.link_pose(base_frame)
            else:
                _, quaternion = self.robot.link_pose(self.robot.root_link)
            if base_position is not None:
                origin = np.asarray(base_position, dtype=float).reshape(3)
        except BaseException:
            self.robot.close()
            raise
        self.base_origin = np.asarray(origin, dtype=float)
        self.base_rotation = np.reshape(p.getMatrixFromQuaternion(quaternion), (3, 3))

    def to_world(self, points):
        """Robot base frame points (..., 3) -> pybullet world."""
        return np.asarray(points, dtype=float) @ self.base_rotation.T + self.base_origin

    def to_base(self, points):
        """pybullet world points (..., 3) -> robot base frame."""
        return (np.asarray(points, dtype=float) - self.base_origin) @ self.base_rotation

    def pose(self, joints, hand=None, arm=None):
        """Arm at `joints`; the marker at `hand` (base frame), hidden when None or NaN;
        `arm` (k, 3): the partner's arm from shoulder to hand as beads (a bone with a NaN
        end hidden)."""
        self.robot.reset_joints(joints)
        if hand is None or not np.all(np.isfinite(hand)):
            self.robot.remove_marker('hand')
        else:
            self.robot.set_marker('hand', self.to_world(hand), MARKER_RADIUS, MARKER_RGBA)
        if arm is None:
            return
        arm = self.to_world(arm)
        steps = np.linspace(0.0, 1.0, BEADS_PER_BONE, endpoint=False)
        for bone in range(len(arm) - 1):
            start, end = arm[bone], arm[bone + 1]
            shown = np.all(np.isfinite(start)) and np.all(np.isfinite(end))
            for k, s in enumerate(steps):
                name = f'arm{bone}_{k}'
                if shown:
                    self.robot.set_marker(name, start + s * (end - start), ARM_RADIUS,
                                          ARM_RGBA)
                else:
                    self.robot.remove_marker(name)

    def camera(self, joint_trajectory, partner_hands, size, yaw=CAMERA_YAW,
               pitch=CAMERA_PITCH):
        """A fixed camera (target, distance) that keeps the robot's upper body (links
        not below the base frame), its hand and the partner's hand in view."""
        self.robot.reset_joints(joint_trajectory[0])
        points = [self.base_origin]
        for link in self.robot.links:
            position = self.robot.link_pose(link)[0]
            if self.to_base(position)[2] >= 0.0:
                points.append(position)
        for q in joint_trajectory:
            self.robot.reset_joints(q)
            points.append(self.robot.end_effector_pose()[0])
        hands = np.asarray(partner_hands, dtype=float).reshape(-1, 3)
        hands = hands[np.all(np.isfinite(hands), axis=1)]
        points = np.concatenate([np.array(points), self.to_world(hands)])
        low, high = points.min(axis=0), points.max(axis=0)
        radius = max(0.5 * float(np.linalg.norm(high - low)), 0.2) + FRAME_MARGIN
        half = math.radians(_FOV / 2)
        half = min(half, math.atan(math.tan(half) * size[0] / size[1]))
        return dict(target=0.5 * (low + high), distance=radius / math.tan(half), yaw=yaw,
                    pitch=pitch, background=BACKGROUND, light_direction=LIGHT_DIRECTION)

    def close(self):
        self.robot.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _render_frames(spec, joint_trajectory, partner_hands, indices, size, base_position,
                   base_frame, posture, captions, partner_arms=None, legend=False):
    joint_trajectory = np.asarray(joint_trajectory, dtype=float)
    partner_hands = np.asarray(partner_hands, dtype=float)
    if joint_trajectory.ndim != 2 or len(partner_hands) != len(joint_trajectory):
        raise ValueError(f'joint_trajectory (T, n) and partner_hands (T, 3) must have the '
                         f'same T, got {joint_trajectory.shape} and {partner_hands.shape}')
    if partner_hands.shape[1:] != (3,):
        raise ValueError(f'partner_hands must have shape (T, 3), got {partner_hands.shape}')
    if partner_arms is not None:
        partner_arms = np.asarray(partner_arms, dtype=float)
        if partner_arms.ndim != 3 or partner_arms.shape[0] != len(joint_trajectory) or \
                partner_arms.shape[2] != 3 or partner_arms.shape[1] < 2:
            raise ValueError(f'partner_arms must have shape (T, k >= 2, 3) with T = '
                             f'{len(joint_trajectory)}, got {partner_arms.shape}')
    width, height = (int(v) for v in size)
    with MeetingScene(spec, base_frame, base_position, posture) as scene:
        shown = partner_hands[indices] if partner_arms is None else np.concatenate(
            [partner_hands[indices], partner_arms[indices].reshape(-1, 3)])
        camera = scene.camera(joint_trajectory[indices], shown, (width, height))
        entries = _legend_entries(Path(scene.spec.urdf).stem, partner_arms is not None) \
            if legend else ()
        images = []
        for n, k in enumerate(indices):
            scene.pose(joint_trajectory[k], partner_hands[k],
                       None if partner_arms is None else partner_arms[k])
            image = scene.robot.camera_image(width, height, **camera)
            caption = None if captions is None else captions[n]
            images.append(image if caption is None and not entries
                          else _annotate(image, caption, entries))
    return images


#: Below this height a legend would cover the picture: none is drawn.
LEGEND_MIN_HEIGHT = 200


def _legend_entries(robot, with_arm):
    """(RGB or None, text) lines of the rendering's legend."""
    def rgb(rgba):
        return tuple(int(round(255 * v)) for v in rgba[:3])
    entries = [(rgb(MARKER_RGBA), "partner's right hand (tracked)")]
    if with_arm:
        entries.append((rgb(ARM_RGBA), "partner's right arm"))
    entries.append(((235, 235, 235), f'robot: {robot} (its measured joints)'))
    return entries


def _annotate(image, caption, entries):
    """The time at the top left and a legend at the bottom right, on a light panel."""
    from PIL import Image, ImageDraw, ImageFont

    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    height = picture.height
    size = max(10, height // 34)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:           # Pillow < 10.1: the fixed bitmap font
        font = ImageFont.load_default()
    if caption is not None:
        draw.text((6, 4), caption, fill=(40, 40, 40), font=font)
    if entries and height >= LEGEND_MIN_HEIGHT:
        line = int(size * 1.5)
        top = height - 8 - line * len(entries)
        width = max(draw.textlength(text, font=font) for _, text in entries)
        left = picture.width - 18 - line - width      # bottom right, beside the robot
        draw.rectangle((left - 6, top - 4, picture.width - 4, height - 4),
                       fill=(250, 250, 250), outline=(150, 150, 150))
        for n, (colour, text) in enumerate(entries):
            y = top + n * line
            draw.ellipse((left, y + 2, left + size, y + 2 + size), fill=colour,
                         outline=(60, 60, 60))
            draw.text((left + line, y), text, fill=(30, 30, 30), font=font)
    return np.asarray(picture)


def render_meeting_gif(path, spec, joint_trajectory, partner_hands, period, every=2,
                       size=(640, 480), base_position=None, base_frame=None, posture=None,
                       caption=True, partner_arms=None, legend=True):
    """An endless animated GIF of the robot arm meeting the partner's (red) hand.

    joint_trajectory (T, n): the measured arm joints (the spec's order) per frame;
    partner_hands (T, 3): the tracked hand in the robot base frame (NaN: not shown);
    partner_arms (T, k, 3), optional: the partner's arm from the shoulder to the hand
    (e.g. the skeletons' PARTNER_ARM joints), drawn in orange; period: seconds per frame.
    Every `every`-th frame is drawn and shown for period * every. See MeetingScene for
    spec, base_frame, base_position, posture. `caption` writes the time on each frame,
    `legend` says what is what (from LEGEND_MIN_HEIGHT pixels up). Returns the number of
    frames rendered (Pillow merges identical consecutive frames, possible only without
    captions).
    """
    from PIL import Image

    every = int(every)
    if every < 1 or not (math.isfinite(period) and period > 0):
        raise ValueError(f'need every >= 1 and period > 0, got {every}, {period}')
    indices = list(range(0, len(joint_trajectory), every))
    if not indices:
        raise ValueError('no frames to render')
    captions = [f't = {k * period:.2f} s' for k in indices] if caption else None
    images = _render_frames(spec, joint_trajectory, partner_hands, indices, size,
                            base_position, base_frame, posture, captions, partner_arms,
                            legend)
    frames = [Image.fromarray(image) for image in images]
    frames[0].save(os.fspath(path), format='GIF', save_all=True, append_images=frames[1:],
                   duration=max(int(round(period * every * 1000)), 20), loop=0)
    return len(frames)


def render_meeting_strip(path, spec, joint_trajectory, partner_hands, period=None,
                         frames=5, size=(320, 240), base_position=None, base_frame=None,
                         posture=None):
    """A PNG of `frames` evenly spaced renderings side by side (a GIF for paper or README).

    Arguments as render_meeting_gif; with `period` each picture carries its time.
    """
    from PIL import Image

    count = len(joint_trajectory)
    if count == 0 or int(frames) < 1:
        raise ValueError(f'need frames >= 1 and a trajectory, got {frames}, {count} frames')
    indices = sorted(set(snapshot_frames(count, np.linspace(0.0, 1.0, int(frames)))))
    captions = None if period is None else [f't = {k * period:.2f} s' for k in indices]
    images = _render_frames(spec, joint_trajectory, partner_hands, indices, size,
                            base_position, base_frame, posture, captions)
    gap = np.full((images[0].shape[0], 4, 3), 255, dtype=np.uint8)
    strip = [images[0]]
    for image in images[1:]:
        strip += [gap, image]
    Image.fromarray(np.concatenate(strip, axis=1)).save(os.fspath(path), format='PNG')
    return len(images)
