"""Two people shaking hands, simulated in a world frame (x, y horizontal, z up, metres).

Modelled: two people facing each other 0.8-1.4 m apart; idle standing with body sway;
the initiator's reach of 0.9-1.5 s and the responder's, which starts 0.1-0.3 s later
and ends at the same contact instant (so it lasts 0.6-1.4 s); curved minimum-jerk
hand paths with an elbow swinging out; a forward lean/step when the meeting point is
beyond comfortable reach; shaking (hands locked, 2-3 Hz vertical pumping); retraction
to rest; idle frames after.
Not modelled: gaze, walking up to each other, the non-reaching arm beyond small drift,
grip forces, anything of the legs except rigid sway with the body.
"""
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from handshake_ros.core.kinect_joints import KINECT
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.synth.anthropometry import Person, pose_joints
from handshake_ros.synth.arm_motion import angles_for_hand, curved_path, swivel_of

FPS = 30.0
_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PersonPlan:
    """What one person does: where it stands, which hand it offers and when."""

    person: Person
    ground: np.ndarray          # (3,) floor point under the pelvis at rest
    yaw: float                  # heading of the body x axis in the world
    side: str                   # reaching arm: 'right' or 'left'
    onset: int                  # first frame of the reach
    retract_start: int
    retract_frames: int
    rest_right: np.ndarray      # (4,) canonical angles of the hanging arms
    rest_left: np.ndarray
    swivel_swing: float         # extra elbow swivel at mid-reach (rad, negative = out)
    swivel_end: float
    bulge: np.ndarray           # (2,) forward and upward bow of the hand path (m)
    hand_offset: np.ndarray     # (3,) own hand from the meeting point at contact
    sway: np.ndarray            # (6,) pitch amp, roll amp, pitch freq, roll freq, phases


@dataclass(frozen=True)
class HandshakeScene:
    initiator: PersonPlan
    responder: PersonPlan
    meeting_point: np.ndarray   # (3,) world
    contact: int                # frame at which both hands arrive
    frames: int
    shake_frequency: float
    shake_amplitude: float

    @property
    def people(self):
        return (self.initiator, self.responder)


def _rest_angles(rng):
    """A relaxed hanging arm: slightly forward, slightly out, elbow a little bent."""
    return np.array([rng.uniform(1.35, 1.5), rng.uniform(-0.16, -0.06),
                     rng.uniform(1.3, 1.7), rng.uniform(0.15, 0.35)])


def sample_scene(rng, initiator, responder, hand='right'):
    """A random handshake between two given people; `hand` is the hand both offer."""
    distance = rng.uniform(0.8, 1.4)
    mean_height = 0.5 * (initiator.height + responder.height)
    meeting = np.array([rng.uniform(-0.06, 0.06), rng.uniform(-0.1, 0.1),
                        mean_height * rng.uniform(0.5, 0.6)])
    idle = int(rng.integers(12, 31))
    reach_a = int(round(rng.uniform(0.9, 1.5) * FPS))
    delay = int(round(rng.uniform(0.1, 0.3) * FPS))
    contact = idle + reach_a
    shake = int(round(rng.uniform(1.0, 2.0) * FPS))
    plans = []
    for k, (person, onset) in enumerate(((initiator, idle), (responder, idle + delay))):
        facing = 1.0 if k == 0 else -1.0
        retract_frames = int(round(rng.uniform(0.6, 1.0) * FPS))
        offset = np.array([-facing * 0.02, rng.uniform(-0.015, 0.015), rng.uniform(-0.01, 0.01)])
        plans.append(PersonPlan(
            person=person,
            ground=np.array([-facing * distance / 2, rng.uniform(-0.05, 0.05), 0.0]),
            yaw=(0.0 if k == 0 else np.pi) + rng.uniform(-0.08, 0.08),
            side=hand, onset=onset,
            retract_start=contact + shake + int(rng.integers(0, 4)),
            retract_frames=retract_frames,
            rest_right=_rest_angles(rng), rest_left=_rest_angles(rng),
            swivel_swing=rng.uniform(-0.45, -0.1), swivel_end=rng.uniform(-0.5, -0.15),
            bulge=np.array([rng.uniform(0.02, 0.08), rng.uniform(0.0, 0.05)]),
            hand_offset=offset,
            sway=np.concatenate([rng.uniform(0.004, 0.015, 2), rng.uniform(0.15, 0.5, 2),
                                 rng.uniform(0, 2 * np.pi, 2)]),
        ))
    end = max(p.retract_start + p.retract_frames for p in plans) + int(rng.integers(5, 16))
    return HandshakeScene(initiator=plans[0], responder=plans[1], meeting_point=meeting,
                          contact=contact, frames=end,
                          shake_frequency=rng.uniform(2.0, 3.0),
                          shake_amplitude=rng.uniform(0.02, 0.05))


def _body_poses(plan, frames, step):
    """World rotation (T, 3, 3) and SpineBase position (T, 3) of the body per frame."""
    t = np.arange(frames) / FPS
    amp_p, amp_r, f_p, f_r, ph_p, ph_r = plan.sway
    pitch = amp_p * np.sin(2 * np.pi * f_p * t + ph_p)
    roll = amp_r * np.sin(2 * np.pi * f_r * t + ph_r)
    rot = (Rotation.from_euler('z', plan.yaw)
           * Rotation.from_euler('yx', np.stack([pitch, roll], axis=1))).as_matrix()
    forward = np.array([np.cos(plan.yaw), np.sin(plan.yaw), 0.0])
    pelvis = (plan.ground + step[:, None] * forward
              + rot @ np.array([0.0, 0.0, plan.person.spine_base_height]))
    return rot, pelvis


def _step_profile(plan, scene, amount):
    """Forward lean/step: grows over the reach, held while shaking, undone on retraction."""
    k = np.arange(scene.frames)
    grow = min_jerk((k - plan.onset) / max(scene.contact - plan.onset, 1))
    back = min_jerk((k - plan.retract_start) / plan.retract_frames)
    return amount * (grow - back)


def _forward_step(plan, scene):
    """How far the person must lean in for the meeting point to be comfortably reachable."""
    target = scene.meeting_point + plan.hand_offset
    amount = 0.0
    for _ in range(4):
        rot, pelvis = _body_poses(plan, scene.contact + 1, np.full(scene.contact + 1, amount))
        shoulder = pelvis[-1] + rot[-1] @ plan.person.shoulder(plan.side)
        excess = np.linalg.norm(target - shoulder) - 0.9 * plan.person.reach
        if excess <= 1e-3:
            break
        amount += excess
    return amount


def simulate_person(plan, scene):
    """World Kinect joints (T, 25, 3) of one person and its right/left-hand grip state."""
    frames, person, side = scene.frames, plan.person, plan.side
    rot, pelvis = _body_poses(plan, frames, _step_profile(plan, scene, _forward_step(plan, scene)))

    def to_world(points, k):
        return pelvis[k] + points @ rot[k].T

    def to_body(points, k):
        return (points - pelvis[k]) @ rot[k]

    rest = plan.rest_right if side == 'right' else plan.rest_left
    angles = np.repeat(rest[None], frames, axis=0)
    rest_joint = 'Hand' + ('Right' if side == 'right' else 'Left')
    rest_hand_body = pose_joints(person, plan.rest_right[None], plan.rest_left[None])[
        0, KINECT[rest_joint]]
    swivel_rest = float(swivel_of(rest[None], person, side)[0])
    target = scene.meeting_point + plan.hand_offset

    k_reach = np.arange(plan.onset, scene.contact + 1)
    tau = (k_reach - plan.onset) / (scene.contact - plan.onset)
    forward = rot[scene.contact] @ np.array([1.0, 0.0, 0.0])
    bulge = plan.bulge[0] * forward + plan.bulge[1] * _UP
    hand_world = curved_path(to_world(rest_hand_body, plan.onset), target, tau, bulge)
    s = min_jerk(tau)
    swivel = swivel_rest + (plan.swivel_end - swivel_rest) * s + plan.swivel_swing * np.sin(
        np.pi * s)
    hand_body = np.stack([to_body(h, k) for h, k in zip(hand_world, k_reach)])
    angles[k_reach] = angles_for_hand(hand_body, swivel, person, side)

    k_shake = np.arange(scene.contact + 1, plan.retract_start + 1)
    since = (k_shake - scene.contact) / FPS
    ramp = np.minimum(1.0, since / 0.25)
    pump = scene.shake_amplitude * ramp * np.sin(2 * np.pi * scene.shake_frequency * since)
    shake_world = target + pump[:, None] * _UP
    shake_body = np.stack([to_body(h, k) for h, k in zip(shake_world, k_shake)])
    angles[k_shake] = angles_for_hand(shake_body, np.full(len(k_shake), plan.swivel_end),
                                      person, side)

    k_back = np.arange(plan.retract_start, min(plan.retract_start + plan.retract_frames + 1,
                                               frames))
    tau_b = (k_back - plan.retract_start) / plan.retract_frames
    start = to_body(shake_world[-1], plan.retract_start) if len(k_shake) else to_body(
        target, plan.retract_start)
    back_body = curved_path(start, rest_hand_body, tau_b,
                            0.5 * plan.bulge[0] * np.array([1.0, 0.0, 0.0]))
    s_b = min_jerk(tau_b)
    swivel_b = plan.swivel_end + (swivel_rest - plan.swivel_end) * s_b
    angles[k_back] = angles_for_hand(back_body, swivel_b, person, side)
    angles[plan.retract_start + plan.retract_frames + 1:] = rest

    other = plan.rest_left if side == 'right' else plan.rest_right
    other_angles = np.repeat(other[None], frames, axis=0)
    right, left = (angles, other_angles) if side == 'right' else (other_angles, angles)
    body = pose_joints(person, right, left)
    world = pelvis[:, None, :] + body @ np.transpose(rot, (0, 2, 1))
    gripping = (np.arange(frames) > scene.contact) & (np.arange(frames) < plan.retract_start)
    return world, gripping
