"""Kinect v2 joint order (NTU RGB+D) and the 15-joint upper body we learn from.

One table so every module names joints the same way (DESIGN.md section 4).
"""

KINECT_V2_JOINTS = (
    'SpineBase', 'SpineMid', 'Neck', 'Head',
    'ShoulderLeft', 'ElbowLeft', 'WristLeft', 'HandLeft',
    'ShoulderRight', 'ElbowRight', 'WristRight', 'HandRight',
    'HipLeft', 'KneeLeft', 'AnkleLeft', 'FootLeft',
    'HipRight', 'KneeRight', 'AnkleRight', 'FootRight',
    'SpineShoulder', 'HandTipLeft', 'ThumbLeft', 'HandTipRight', 'ThumbRight',
)
NUM_KINECT_JOINTS = len(KINECT_V2_JOINTS)

#: Indices into the 25 Kinect joints of the upper body, in our fixed order.
UPPER_BODY_INDICES = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 16, 20)
UPPER_BODY_JOINTS = tuple(KINECT_V2_JOINTS[i] for i in UPPER_BODY_INDICES)

KINECT = {name: i for i, name in enumerate(KINECT_V2_JOINTS)}
UPPER = {name: i for i, name in enumerate(UPPER_BODY_JOINTS)}

#: Joints whose orientation Kinect leaves at zero (leaves of the joint tree).
KINECT_LEAF_JOINTS = ('Head', 'HandTipLeft', 'ThumbLeft', 'HandTipRight', 'ThumbRight',
                      'FootLeft', 'FootRight')
