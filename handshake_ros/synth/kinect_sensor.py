"""What a Kinect v2 makes of a moving person: noisy joints, inferred joints, NTU bodies.

Modelled: temporally correlated joint noise of 5 mm (trunk) to 10 mm (hands, AR(1)
with rho 0.6); runs of inferred joints (tracking state 1, extra 2 cm error) at the
extremities and at the hands while they are locked in the grip; grip shown as a
closed hand state; joint orientations as bone frames (y along the bone, as Kinect
does), zero for leaf joints; lean from the body's tilt.
Not modelled: depth-dependent noise, bone-length jitter, self-occlusion geometry,
Kinect's smoothing filter.
"""
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from handshake_ros.core.kinect_joints import KINECT, KINECT_LEAF_JOINTS, NUM_KINECT_JOINTS
from handshake_ros.ntu.skeleton_file import NtuBody, NtuFrame
from handshake_ros.synth.kinect_camera import COLOR_INTRINSICS, DEPTH_INTRINSICS, project

TRACKED, INFERRED, NOT_TRACKED = 2, 1, 0
KINECT_BODY_ID_BASE = 72057594037927936  # 2**56: Kinect tracking ids count up from here

_HAND_JOINTS = ('WristLeft', 'HandLeft', 'HandTipLeft', 'ThumbLeft',
                'WristRight', 'HandRight', 'HandTipRight', 'ThumbRight')
_ARM_JOINTS = ('ShoulderLeft', 'ElbowLeft', 'ShoulderRight', 'ElbowRight')
_EXTREMITIES = ('HandTipLeft', 'ThumbLeft', 'HandTipRight', 'ThumbRight', 'AnkleLeft',
                'FootLeft', 'AnkleRight', 'FootRight')
#: Child joint whose direction gives each joint's bone (Kinect's joint hierarchy).
_BONE_CHILD = {
    'SpineBase': 'SpineMid', 'SpineMid': 'SpineShoulder', 'SpineShoulder': 'Neck',
    'Neck': 'Head', 'ShoulderLeft': 'ElbowLeft', 'ElbowLeft': 'WristLeft',
    'WristLeft': 'HandLeft', 'HandLeft': 'HandTipLeft', 'ShoulderRight': 'ElbowRight',
    'ElbowRight': 'WristRight', 'WristRight': 'HandRight', 'HandRight': 'HandTipRight',
    'HipLeft': 'KneeLeft', 'KneeLeft': 'AnkleLeft', 'AnkleLeft': 'FootLeft',
    'HipRight': 'KneeRight', 'KneeRight': 'AnkleRight', 'AnkleRight': 'FootRight',
}


@dataclass
class SensedBody:
    """One tracked body over a whole recording, in the camera frame."""

    body_id: int
    xyz: np.ndarray         # (T, 25, 3)
    tracking: np.ndarray    # (T, 25) int8
    present: np.ndarray     # (T,) bool: the body is listed in that frame
    gripping: np.ndarray    # (T,) bool: right or left hand closed in the grip


def joint_noise_sigma():
    sigma = np.full(NUM_KINECT_JOINTS, 0.005)
    for name in _ARM_JOINTS:
        sigma[KINECT[name]] = 0.007
    for name in _HAND_JOINTS:
        sigma[KINECT[name]] = 0.010
    return sigma


def sense(rng, xyz_camera, gripping, body_id, hand='right'):
    """Noisy Kinect view of exact camera-frame joints (T, 25, 3)."""
    frames = len(xyz_camera)
    sigma = joint_noise_sigma()[None, :, None]
    rho = 0.6
    white = rng.standard_normal(xyz_camera.shape)
    noise = np.empty_like(white)
    noise[0] = white[0]
    for k in range(1, frames):
        noise[k] = rho * noise[k - 1] + np.sqrt(1 - rho ** 2) * white[k]
    xyz = xyz_camera + sigma * noise
    tracking = np.full((frames, NUM_KINECT_JOINTS), TRACKED, dtype=np.int8)
    runs = [(rng.choice([KINECT[n] for n in _EXTREMITIES], size=2, replace=False),
             int(rng.integers(0, max(frames - 8, 1))), int(rng.integers(2, 9)))
            for _ in range(int(rng.poisson(3)))]
    suffix = 'Right' if hand == 'right' else 'Left'
    grip_frames = np.flatnonzero(gripping)
    if len(grip_frames) and rng.random() < 0.7:
        start = int(rng.choice(grip_frames))
        runs.append((np.array([KINECT['Hand' + suffix], KINECT['HandTip' + suffix],
                               KINECT['Thumb' + suffix]]), start, int(rng.integers(3, 12))))
    for joints, start, length in runs:
        sl = slice(start, min(start + length, frames))
        tracking[sl, joints] = INFERRED
        xyz[sl, joints] += rng.normal(0.0, 0.02, size=3)
    return SensedBody(body_id=int(body_id), xyz=xyz, tracking=tracking,
                      present=np.ones(frames, dtype=bool), gripping=np.asarray(gripping))


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def bone_orientations(xyz, forward):
    """Kinect-style joint orientations (T, 25, 4) w, x, y, z; zero at leaf joints."""
    frames = len(xyz)
    quats = np.zeros((frames, NUM_KINECT_JOINTS, 4))
    for joint, child in _BONE_CHILD.items():
        y = _unit(xyz[:, KINECT[child]] - xyz[:, KINECT[joint]])
        z = _unit(forward - y * np.sum(forward * y, axis=1, keepdims=True))
        x = np.cross(y, z)
        quats[:, KINECT[joint]] = Rotation.from_matrix(np.stack([x, y, z], axis=2)).as_quat(
            scalar_first=True)
    for name in KINECT_LEAF_JOINTS:
        quats[:, KINECT[name]] = 0.0
    return quats


def to_ntu_frames(bodies, order):
    """NTU frames listing the present bodies; `order[k]` is the body order in frame k."""
    prepared = []
    for body in bodies:
        spine = body.xyz[:, KINECT['SpineShoulder']] - body.xyz[:, KINECT['SpineBase']]
        shoulders = body.xyz[:, KINECT['ShoulderLeft']] - body.xyz[:, KINECT['ShoulderRight']]
        forward = _unit(np.cross(shoulders, spine))
        # Lean: tilt of the spine from the camera's vertical, towards body front/right.
        up = _unit(spine)
        tilt = up - np.array([0.0, 1.0, 0.0]) * up[:, 1:2]
        lean = np.clip(np.stack([-np.sum(tilt * _unit(shoulders), axis=1),
                                 np.sum(tilt * forward, axis=1)], axis=1) / 0.7, -1.0, 1.0)
        prepared.append((bone_orientations(body.xyz, forward), lean,
                         project(body.xyz, DEPTH_INTRINSICS), project(body.xyz, COLOR_INTRINSICS)))
    frames = []
    for k, indices in enumerate(order):
        listed = []
        for i in indices:
            body = bodies[i]
            if not body.present[k]:
                continue
            quats, lean, depth, color = prepared[i]
            closed = bool(body.gripping[k])
            listed.append(NtuBody(
                body_id=body.body_id, clipped_edges=0,
                hand_left_confidence=1, hand_left_state=2,
                hand_right_confidence=1, hand_right_state=3 if closed else 2,
                is_restricted=0, lean=lean[k], tracking_state=TRACKED,
                xyz=body.xyz[k], depth_xy=depth[k], color_xy=color[k],
                orientation_wxyz=quats[k], joint_tracking=body.tracking[k]))
        frames.append(NtuFrame(bodies=listed))
    return frames
