"""`skeleton_ingest`: camera skeletons in, the partner's 15 upper-body joints in the robot
base frame out (DESIGN.md section 1).

Per frame: stamp checks (order, age), the layout's joints mapped to our 15
(core.k4abt_joints.to_upper_body), body ids (the message's, or by proximity for
PoseArray, which carries none), per-body joint checks, the camera extrinsic,
the sticky partner choice (core.partner_selection), a speed check against the
partner's last accepted frame, then /handshake/skeleton and /handshake/skeleton_markers
with the input's stamp. Any frame that fails is dropped and counted, with at most one
warning per reason and period; nothing escapes the callback.

Extrinsic: the `camera_xyz` / `camera_rpy` parameters, the pose that puts the robot at
the responder of a replayed NTU file (`responder_recording`), or with `use_tf` the TF
tree (port.lookup_transform: tf2 on ROS, static transforms in the in-process runtime).
A caller may also pass its own `extrinsic_provider`.
"""
from contextlib import nullcontext
import math

import numpy as np
import pinocchio

from handshake_ros.core import frame_validation as fv
from handshake_ros.core import partner_selection as ps
from handshake_ros.core.k4abt_joints import KINECT_V2_LEVEL_RPY, to_upper_body
from handshake_ros.core.messages import Skeleton
from handshake_ros.core.throttled_log import DropCounter
from handshake_ros.nodes import shared_parameters as shared
from handshake_ros.nodes import topics
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.runtimes.port import ParameterSpec

WRONG_FRAME = 'wrong_frame'
BAD_LAYOUT = 'bad_layout'
NO_TRANSFORM = 'no_transform'
ERROR = 'error'
#: Every reason this node drops a frame for (the keys of `counters` besides 'published').
DROP_REASONS = fv.REASONS + (ps.NO_BODIES, ps.NO_PARTNER, ps.PARTNER_LOST, WRONG_FRAME,
                             BAD_LAYOUT, NO_TRANSFORM, ERROR)

INPUT_TYPES = {'pose_array': topics.POSE_ARRAY, 'marker_array': topics.MARKER_ARRAY}


def extrinsic_rotation(rpy):
    """Rotation matrix of URDF/TF fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    return pinocchio.rpy.rpyToMatrix(*np.asarray(rpy, dtype=float))


class SkeletonIngest:
    NAME = 'skeleton_ingest'
    PARAMETERS = (
        ParameterSpec('input_topic', '/skeleton/bodies', 'Camera skeletons to read.'),
        ParameterSpec('input_type', 'pose_array',
                      'pose_array: geometry_msgs/PoseArray, 25 Kinect v2 or 15 upper-body '
                      "joints per body; marker_array: the Azure Kinect ROS driver's "
                      'MarkerArray (32 K4ABT joints, id = body * 100 + joint).',
                      choices=tuple(INPUT_TYPES)),
        ParameterSpec('identify_by', 'auto', 'Where body ids come from: message (the '
                      "tracker's ids, as the Azure Kinect driver sends), proximity (nearest "
                      'body of the last frames; PoseArray carries no ids) or auto (proximity '
                      'for pose_array, message for marker_array).',
                      choices=('auto', 'message', 'proximity')),
        ParameterSpec('camera_frame', '', 'Frame the extrinsic below is for; a message in '
                      'another (non-empty) frame is dropped. Empty accepts any frame.'),
        shared.ROBOT,
        ParameterSpec('base_frame', '', 'Robot base frame (REP-103, z up) the skeleton is '
                      "published in; empty takes the robot profile's base_frame."),
        ParameterSpec('camera_xyz', (0.0, 0.0, 0.0), 'Camera frame origin in the base '
                      'frame, m: p_base = R(rpy) p_camera + xyz.'),
        ParameterSpec('camera_rpy', tuple(KINECT_V2_LEVEL_RPY), 'Camera frame orientation '
                      'in the base frame, rad, fixed-axis roll pitch yaw as in URDF/TF. '
                      'The default is a level Kinect v2 frame (x left, y up, z out) looking '
                      'along base +x; an optical frame such as K4ABT depth_camera_link '
                      'looking the same way is [-pi/2, 0, -pi/2].'),
        ParameterSpec('max_partner_distance', 2.5, 'Farthest a partner may stand, m (floor '
                      'plane, SpineBase to the base origin).', minimum=0.1, maximum=20.0),
        ParameterSpec('max_facing_angle', math.radians(45.0), 'Largest angle, rad, between '
                      "a partner's forward axis and the line to the robot.",
                      minimum=0.0, maximum=math.pi),
        ParameterSpec('partner_lost_s', 0.5, 'Seconds without the partner before another '
                      'person may become the partner.', minimum=0.0, maximum=60.0),
        ParameterSpec('max_joint_speed', fv.DEFAULT_MAX_JOINT_SPEED, 'Fastest a joint may '
                      'move between accepted frames, m/s; faster is a tracking jump.',
                      minimum=0.1, maximum=100.0),
        ParameterSpec('max_age_s', 0.5, 'Drop frames whose stamp is this far from the '
                      'clock, s (either way); 0 disables the check.', minimum=0.0,
                      maximum=3600.0),
        ParameterSpec('responder_recording', '', 'An NTU .skeleton file that '
                      'skeleton_replay plays: the camera pose that puts the robot at its '
                      'responder (the person who did not start the reach, shifted by the '
                      "profile's placement) replaces camera_xyz / camera_rpy. Empty: those."),
        ParameterSpec('use_tf', False, 'Take the camera pose from the TF tree (the message '
                      'frame to base_frame, latest transform) instead of camera_xyz / '
                      'camera_rpy; frames without a transform are dropped.'),
        ParameterSpec('warn_period_s', 5.0, 'At most one warning per drop reason this '
                      'often, s.', minimum=0.0, maximum=3600.0),
    )

    def __init__(self, port, extrinsic_provider=None):
        """`extrinsic_provider(camera_frame, base_frame, stamp)` -> (R (3, 3), t (3,)) or
        None (the frame is dropped); default: the camera_xyz / camera_rpy parameters."""
        self.port = port
        parameter = port.parameter
        profile = load_profile(parameter('robot'))
        self.base_frame = parameter('base_frame') or profile.base_frame
        self.camera_frame = parameter('camera_frame')
        xyz, rpy = parameter('camera_xyz'), parameter('camera_rpy')
        if parameter('responder_recording'):
            if parameter('use_tf'):
                raise ValueError('skeleton_ingest: responder_recording gives the camera pose; '
                                 'use_tf must be false with it')
            # Imported here: episode extraction loads scipy.signal, seconds of start-up
            # that a live camera does not need.
            from handshake_ros.nodes.responder_placement import recording_truth
            truth = recording_truth(parameter('responder_recording'), profile)
            xyz, rpy = truth.camera_xyz, truth.camera_rpy
        self.rotation = extrinsic_rotation(rpy)
        self.translation = np.asarray(xyz, dtype=float)
        self.extrinsic_provider = extrinsic_provider or (
            self._tf_extrinsic if parameter('use_tf') else self._parameter_extrinsic)
        self.max_joint_speed = parameter('max_joint_speed')
        self.max_age_s = parameter('max_age_s')
        self.selector = ps.PartnerSelector(ps.SelectionConfig(
            max_distance=parameter('max_partner_distance'),
            max_facing_angle=parameter('max_facing_angle'),
            lost_timeout=parameter('partner_lost_s')))
        input_type = parameter('input_type')
        self.input = topics.camera_topic(parameter('input_topic'), INPUT_TYPES[input_type])
        identify_by = parameter('identify_by')
        if identify_by == 'auto':
            identify_by = 'proximity' if input_type == 'pose_array' else 'message'
        self.identify_by = identify_by
        self._proximity_ids = (ps.ProximityIds(self.max_joint_speed)
                               if identify_by == 'proximity' else None)
        self.drops = DropCounter(port.log, port.now, parameter('warn_period_s'),
                                 topic=self.input.name)
        self.published = 0
        self._last_stamp = None        # last frame that passed the stamp checks
        self._last_partner = None      # (body_id, stamp, joints) of the last publication
        self._publish_skeleton = port.publisher(topics.SKELETON)
        self._publish_markers = port.publisher(topics.SKELETON_MARKERS)
        port.subscribe(self.input, self._on_bodies)

    @property
    def counters(self):
        """Drops per reason (every known reason, 0 if none) and 'published'."""
        counts = dict.fromkeys(DROP_REASONS, 0)
        counts.update(self.drops.counts)
        counts['published'] = self.published
        return counts

    @property
    def partner_id(self):
        return self.selector.partner_id

    def _parameter_extrinsic(self, camera_frame, base_frame, stamp):
        return self.rotation, self.translation

    def _tf_extrinsic(self, camera_frame, base_frame, stamp):
        return self.port.lookup_transform(base_frame, camera_frame)

    def _on_bodies(self, bodies):
        try:
            reason, detail = self._ingest(bodies)
        except Exception as error:  # a bad frame must never stop the node
            reason, detail = ERROR, f'{type(error).__name__}: {error}'
        if reason is not None:
            self.drops.drop(reason, detail)

    def _ingest(self, bodies):
        """Publish the partner of one CameraBodies frame; (reason, detail) if dropped."""
        if len(bodies.body_ids) == 0:
            # Before the stamp checks: the wire gives an empty MarkerArray stamp 0.
            return ps.NO_BODIES, 'nobody tracked'
        stamp = bodies.stamp
        reason = fv.check_stamp(stamp, self._last_stamp, self.port.now(), self.max_age_s)
        if reason == 'out_of_order' and \
                self._last_stamp - stamp > self.selector.config.lost_timeout and \
                fv.check_stamp(stamp, None, self.port.now(), self.max_age_s) is None:
            # The clock went back (a restarted replay or simulation) and the frame is
            # current: start over rather than call every later frame out of order.
            self._last_stamp, self._last_partner, reason = None, None, None
            self.selector.reset()
            if self._proximity_ids is not None:
                self._proximity_ids = ps.ProximityIds(self.max_joint_speed)
        if reason is not None:
            return reason, (f'stamp {stamp!r}, last {self._last_stamp!r}, '
                            f'clock {self.port.now():.3f}')
        stamp = float(stamp)
        self._last_stamp = stamp
        if self.camera_frame and bodies.frame_id and bodies.frame_id != self.camera_frame:
            return WRONG_FRAME, f'frame {bodies.frame_id!r}, expected {self.camera_frame!r}'
        body_ids = [int(b) for b in bodies.body_ids]
        try:
            camera = to_upper_body(bodies.layout, bodies.joints)
        except ValueError as error:
            return BAD_LAYOUT, str(error)
        if camera.ndim != 3 or len(camera) != len(body_ids):
            return BAD_LAYOUT, f'{len(body_ids)} body ids for joints {camera.shape}'
        if self._proximity_ids is not None:
            body_ids = list(self._proximity_ids.assign(stamp, camera))
        extrinsic = self.extrinsic_provider(bodies.frame_id or self.camera_frame,
                                            self.base_frame, stamp)
        if extrinsic is None:
            return NO_TRANSFORM, f'{bodies.frame_id!r} to {self.base_frame!r}'
        rotation, translation = extrinsic
        # Checked in the camera frame: the rotation would smear an inf into NaNs. Every
        # joint finite, the usual frame, is one test for all the bodies.
        if np.logical_and.reduce(np.isfinite(camera), axis=None):
            body_reasons = [None] * len(camera)
        else:
            body_reasons = [fv.check_joints(joints) for joints in camera]
        # An inf times 0 in the product warns; errstate costs microseconds, so only then.
        with np.errstate(invalid='ignore') if any(body_reasons) else nullcontext():
            base = camera @ np.asarray(rotation, float).T + np.asarray(translation, float)
        selection = self.selector.update(stamp, body_ids, base,
                                         [r is None for r in body_reasons])
        if selection.index is None:
            return self._no_partner(selection, body_ids, body_reasons)
        if selection.switched:
            self.port.log('info', f'{self.input.name}: partner is now body '
                                  f'{selection.body_id}')
        joints = base[selection.index]
        last = self._last_partner
        if last is not None and last[0] == selection.body_id:
            reason = fv.check_jump(joints, stamp, last[2], last[1], self.max_joint_speed)
            if reason is not None:
                speed = np.max(fv.joint_speeds(joints, stamp, last[2], last[1]))
                return reason, f'body {selection.body_id}: {speed:.1f} m/s'
        skeleton = Skeleton(stamp=stamp, frame_id=self.base_frame, joints=joints)
        self._publish_skeleton(skeleton)
        self._publish_markers(skeleton)
        self._last_partner = (selection.body_id, stamp, joints.copy())   # safe from subscribers
        self.published += 1
        return None, None

    def _no_partner(self, selection, body_ids, body_reasons):
        """The drop reason of a frame without a partner: a body's own defect if that is
        what stood in the way, else the selector's reason."""
        if selection.reason == ps.PARTNER_INVALID:
            here = body_ids.index(self.selector.partner_id)
            return body_reasons[here], f'partner body {body_ids[here]}'
        if selection.reason == ps.NO_VALID_BODIES:
            first = next(i for i, r in enumerate(body_reasons) if r is not None)
            return body_reasons[first], f'body {body_ids[first]} (no other usable body)'
        return selection.reason, f'{len(body_ids)} bodies in frame'
