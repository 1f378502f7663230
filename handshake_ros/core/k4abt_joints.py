"""Azure Kinect Body Tracking (K4ABT) joints, and every camera layout to our upper body.

K4ABT SDK 1.x reports 32 joints per body in the order of `k4abt_joint_id_t`
(k4abttypes.h; the table "Joint hierarchy" on Microsoft's "Azure Kinect body tracking
joints" page). The old 0.9.x SDK had 26 joints (no HAND, HANDTIP, THUMB), numbered
differently: we support 1.x only, a 26-joint body is refused by its joint count.

Camera frame. K4ABT joint positions are in the depth camera's 3D coordinate system:
origin at the depth camera's focal point, x right, y down, z forward (out of the
lens), millimetres ("Azure Kinect DK coordinate systems"). The Azure Kinect ROS
driver publishes them unchanged, divided by 1000, on `body_tracking_data` as a
MarkerArray with `header.frame_id = <tf_prefix>depth_camera_link` and marker
`id = body_id * 100 + joint` (its docs/usage.md and getBodyMarker in
k4a_ros_device.cpp). So `depth_camera_link` is an optical frame (REP-103's
"camera_optical" convention), not x-forward: the driver's static TF from the
x-forward `camera_base` to `depth_camera_link` is the usual optical rotation (rpy
(-pi/2, 0, -pi/2), written there as tf2 setEuler(-pi/2, pi, pi/2)) times the depth
camera's 6 degree downward tilt, plus 1.8 mm. An extrinsic measured for camera_base
(e.g. from a URDF) must include that transform.

NTU's Kinect v2 camera frame (DESIGN.md section 4) is x to the sensor's left, y up,
z out of the sensor. Both are right-handed with the same z; the optical frame is the
Kinect v2 frame turned by 180 degrees about z: p_optical = diag(-1, -1, 1) p_kinect_v2.
The camera extrinsic (the camera frame's pose in the robot base frame) moves either
into the base frame; for the same mounted sensor the two extrinsics differ by exactly
that rotation (`extrinsic_for_optical_frame`).
"""
import math

import numpy as np

from handshake_ros.core.kinect_joints import UPPER_BODY_INDICES, UPPER_BODY_JOINTS
from handshake_ros.core.messages import LAYOUTS

K4ABT_JOINTS = (
    'PELVIS', 'SPINE_NAVEL', 'SPINE_CHEST', 'NECK',
    'CLAVICLE_LEFT', 'SHOULDER_LEFT', 'ELBOW_LEFT', 'WRIST_LEFT',
    'HAND_LEFT', 'HANDTIP_LEFT', 'THUMB_LEFT',
    'CLAVICLE_RIGHT', 'SHOULDER_RIGHT', 'ELBOW_RIGHT', 'WRIST_RIGHT',
    'HAND_RIGHT', 'HANDTIP_RIGHT', 'THUMB_RIGHT',
    'HIP_LEFT', 'KNEE_LEFT', 'ANKLE_LEFT', 'FOOT_LEFT',
    'HIP_RIGHT', 'KNEE_RIGHT', 'ANKLE_RIGHT', 'FOOT_RIGHT',
    'HEAD', 'NOSE', 'EYE_LEFT', 'EAR_LEFT', 'EYE_RIGHT', 'EAR_RIGHT',
)
NUM_K4ABT_JOINTS = len(K4ABT_JOINTS)
K4ABT = {name: i for i, name in enumerate(K4ABT_JOINTS)}

#: Our 15 upper-body joints (UPPER_BODY_JOINTS order) taken from K4ABT joints.
#: Left/right are the person's anatomical sides in both SDKs.
UPPER_BODY_FROM_K4ABT = {
    # Both are the root of the skeleton at the centre of the pelvis.
    'SpineBase': 'PELVIS',
    # Kinect v2 SpineMid sits halfway up the spine; SPINE_NAVEL is the one K4ABT joint
    # between PELVIS and SPINE_CHEST (navel height), a few cm lower. Averaging PELVIS
    # and SPINE_CHEST would invent a point no tracker reports; the offset is systematic
    # and small next to the arm motion the predictor watches.
    'SpineMid': 'SPINE_NAVEL',
    # Same anatomical name and role: the joint between the trunk and the head.
    'Neck': 'NECK',
    'Head': 'HEAD',
    'ShoulderLeft': 'SHOULDER_LEFT',
    'ElbowLeft': 'ELBOW_LEFT',
    'WristLeft': 'WRIST_LEFT',
    # K4ABT HAND (child of the wrist, parent of the hand tip) is the Kinect v2 Hand joint.
    'HandLeft': 'HAND_LEFT',
    'ShoulderRight': 'SHOULDER_RIGHT',
    'ElbowRight': 'ELBOW_RIGHT',
    'WristRight': 'WRIST_RIGHT',
    'HandRight': 'HAND_RIGHT',
    'HipLeft': 'HIP_LEFT',
    'HipRight': 'HIP_RIGHT',
    # Kinect v2 SpineShoulder is the branch point of the neck and both arms; in K4ABT
    # that branch point is SPINE_CHEST (parent of NECK and both CLAVICLEs). Positionally
    # SPINE_CHEST lies lower (on the sternum) than SpineShoulder (shoulder line), but it
    # stays on the spine, so the spine direction of the body frame (SpineBase to
    # SpineShoulder) is unchanged; NECK would match the height better but is already
    # our Neck, and duplicating a joint would hide a tracking loss of either.
    'SpineShoulder': 'SPINE_CHEST',
}
K4ABT_UPPER_BODY_INDICES = tuple(K4ABT[UPPER_BODY_FROM_K4ABT[name]]
                                 for name in UPPER_BODY_JOINTS)

#: Indices into each layout's joints of our 15 upper-body joints.
UPPER_BODY_INDICES_OF = {
    'kinect_v2': tuple(UPPER_BODY_INDICES),
    'upper_body': tuple(range(len(UPPER_BODY_JOINTS))),
    'k4abt': K4ABT_UPPER_BODY_INDICES,
}
#: The same as index arrays: numpy converts a tuple index on every call (each frame).
_INDEX_ARRAYS = {layout: np.array(indices, dtype=np.intp)
                 for layout, indices in UPPER_BODY_INDICES_OF.items()}

#: p_optical = OPTICAL_FROM_KINECT_V2 @ p_kinect_v2 (a half turn about the shared z axis).
OPTICAL_FROM_KINECT_V2 = np.diag([-1.0, -1.0, 1.0])

#: Camera rpy (URDF fixed-axis roll, pitch, yaw) of a level camera whose lens looks
#: along the base frame's +x, for each camera convention.
KINECT_V2_LEVEL_RPY = (math.pi / 2, 0.0, math.pi / 2)
OPTICAL_LEVEL_RPY = (-math.pi / 2, 0.0, -math.pi / 2)


def to_upper_body(layout, joints):
    """Our 15 upper-body joints (..., 15, 3) from (..., J, 3) joints of a camera layout.

    `layout` is a key of messages.LAYOUTS ('kinect_v2' 25, 'upper_body' 15, 'k4abt' 32).
    The result is a new float64 array; joints missing in the input stay NaN.
    """
    if layout not in UPPER_BODY_INDICES_OF:
        raise ValueError(f'unknown joint layout {layout!r}; known: '
                         f'{", ".join(sorted(UPPER_BODY_INDICES_OF))}')
    joints = np.asarray(joints, dtype=float)
    if joints.ndim < 2 or joints.shape[-2:] != (LAYOUTS[layout], 3):
        raise ValueError(f'layout {layout!r} needs (..., {LAYOUTS[layout]}, 3) joints, '
                         f'got {joints.shape}')
    return np.take(joints, _INDEX_ARRAYS[layout], axis=-2)     # a new array


def extrinsic_for_optical_frame(rotation_kinect_v2):
    """Rotation of an optical camera frame in the base frame, given the rotation of the
    Kinect v2 frame of the same sensor: R_optical = R_kinect_v2 @ OPTICAL_FROM_KINECT_V2.T."""
    return np.asarray(rotation_kinect_v2, dtype=float) @ OPTICAL_FROM_KINECT_V2.T
