"""Partner choice: nearest facing person, sticky by body id, hysteresis, lost timeout."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from handshake_ros.core import partner_selection as ps
from handshake_ros.core.k4abt_joints import to_upper_body
from handshake_ros.synth.anthropometry import pose_joints, sample_person

PERSON = sample_person(np.random.default_rng(0), 1.75)
STANDING = pose_joints(PERSON, np.zeros((1, 4)), np.zeros((1, 4)))[0]
CONFIG = ps.SelectionConfig(max_distance=2.5, max_facing_angle=math.radians(45),
                            lost_timeout=0.5, distance_margin=0.25,
                            angle_margin=math.radians(20))


def person(x, y, turned=0.0):
    """Upper body (15, 3) in the base frame above (x, y), facing the origin when
    `turned` is 0 (rad, positive turns the person to its left)."""
    yaw = math.atan2(-y, -x) + turned
    joints = STANDING @ Rotation.from_euler('z', yaw).as_matrix().T
    return to_upper_body('kinect_v2', joints + [x, y, PERSON.spine_base_height])


def frame(*people):
    return np.stack(people) if people else np.zeros((0, 15, 3))


def test_distance_and_facing_of_a_person_facing_the_robot():
    distance, angle = ps.distance_and_facing(frame(person(1.2, 0.5), person(2.0, 0.0, 1.0)))
    assert distance == pytest.approx([1.3, 2.0])
    assert angle == pytest.approx([0.0, 1.0], abs=1e-9)


def test_a_person_facing_away_is_at_pi_and_degenerate_bodies_never_face():
    broken = person(1.0, 0.0)
    broken[:] = np.nan
    _, angle = ps.distance_and_facing(frame(person(1.0, 0.0, math.pi), broken))
    assert angle == pytest.approx([math.pi, math.pi])


def test_the_nearest_facing_person_is_chosen():
    selector = ps.PartnerSelector(CONFIG)
    result = selector.update(0.0, [7, 9, 4], frame(person(2.0, 0.3), person(1.2, -0.4),
                                                   person(0.8, 0.0, math.radians(90))))
    assert (result.body_id, result.index, result.switched) == (9, 1, True)
    assert selector.partner_id == 9


def test_nobody_near_and_facing_is_no_partner():
    selector = ps.PartnerSelector(CONFIG)
    result = selector.update(0.0, [1, 2], frame(person(3.0, 0.0),
                                                person(1.0, 0.0, math.radians(60))))
    assert result.index is None and result.reason == ps.NO_PARTNER
    assert selector.partner_id is None


def test_empty_and_all_invalid_frames_have_their_own_reasons():
    selector = ps.PartnerSelector(CONFIG)
    assert selector.update(0.0, [], frame()).reason == ps.NO_BODIES
    result = selector.update(0.1, [3], frame(person(1.0, 0.0)), valid=[False])
    assert result.reason == ps.NO_VALID_BODIES


def test_partner_stays_chosen_when_someone_else_comes_nearer():
    selector = ps.PartnerSelector(CONFIG)
    selector.update(0.0, [1, 2], frame(person(1.5, 0.0), person(2.2, 0.5)))
    for k in range(1, 10):
        result = selector.update(k / 30, [1, 2], frame(person(1.5, 0.0), person(0.7, 0.3)))
        assert (result.body_id, result.index, result.switched) == (1, 0, False)


def test_partner_lost_briefly_is_waited_for_then_replaced():
    selector = ps.PartnerSelector(CONFIG)
    selector.update(0.0, [1, 2], frame(person(1.5, 0.0), person(2.0, 0.5)))
    result = selector.update(0.4, [2], frame(person(2.0, 0.5)))
    assert result.reason == ps.PARTNER_LOST and selector.partner_id == 1
    # Back within the timeout: still the partner, at its new index.
    result = selector.update(0.45, [2, 1], frame(person(2.0, 0.5), person(1.5, 0.0)))
    assert (result.body_id, result.index, result.switched) == (1, 1, False)
    # Gone longer than lost_timeout since it was last seen (0.45): the other one.
    assert selector.update(0.9, [2], frame(person(2.0, 0.5))).reason == ps.PARTNER_LOST
    result = selector.update(0.96, [2], frame(person(2.0, 0.5)))
    assert (result.body_id, result.switched) == (2, True)


def test_invalid_partner_is_not_replaced_within_the_timeout():
    selector = ps.PartnerSelector(CONFIG)
    selector.update(0.0, [1, 2], frame(person(1.5, 0.0), person(1.8, 0.5)))
    both = frame(person(1.5, 0.0), person(1.0, 0.5))
    assert selector.update(0.3, [1, 2], both, valid=[False, True]).reason == ps.PARTNER_INVALID
    result = selector.update(0.6, [1, 2], both, valid=[False, True])
    assert (result.body_id, result.switched) == (2, True)


def test_hysteresis_keeps_a_partner_just_beyond_the_acquire_limits():
    selector = ps.PartnerSelector(CONFIG)
    selector.update(0.0, [5], frame(person(2.4, 0.0)))
    # 2.6 m and 55 degrees would not be acquired, but are within the release margins.
    assert ps.PartnerSelector(CONFIG).update(0.0, [5], frame(person(2.6, 0.0))).index is None
    assert selector.update(0.1, [5], frame(person(2.6, 0.0))).body_id == 5
    assert selector.update(0.2, [5], frame(person(2.4, 0.0, math.radians(55)))).body_id == 5


def test_a_partner_clearly_walking_off_or_turning_away_is_released_at_once():
    selector = ps.PartnerSelector(CONFIG)
    selector.update(0.0, [5, 6], frame(person(1.0, 0.0), person(2.0, 0.4)))
    result = selector.update(0.1, [5, 6], frame(person(1.0, 0.0, math.radians(80)),
                                                person(2.0, 0.4)))
    assert (result.body_id, result.switched) == (6, True)
    result = selector.update(0.2, [5, 6], frame(person(1.0, 0.0), person(2.9, 0.4)))
    assert (result.body_id, result.switched) == (5, True)


def test_ties_go_to_the_smaller_body_id():
    selector = ps.PartnerSelector(CONFIG)
    result = selector.update(0.0, [12, 3], frame(person(1.0, 0.5), person(1.0, -0.5)))
    assert result.body_id == 3


@pytest.mark.parametrize('field', ['max_distance', 'lost_timeout', 'angle_margin'])
def test_config_refuses_negative_or_non_finite_values(field):
    with pytest.raises(ValueError, match=field):
        ps.SelectionConfig(**{field: -1.0})
    with pytest.raises(ValueError, match=field):
        ps.SelectionConfig(**{field: float('nan')})


def test_proximity_ids_follow_people_when_their_order_swaps():
    ids = ps.ProximityIds(max_speed=5.0)
    a, b = person(1.0, 0.0), person(1.5, 0.8)
    assert ids.assign(0.0, frame(a, b)) == (0, 1)
    assert ids.assign(1 / 30, frame(b, a)) == (1, 0)
    # A newcomer gets a new id; a body that moved farther than it could gets one too.
    assert ids.assign(2 / 30, frame(a, person(3.0, -1.0), b)) == (0, 2, 1)
    assert ids.assign(3 / 30, frame(person(1.0, 0.6), b)) == (3, 1)


def test_proximity_ids_compare_the_joints_both_frames_have():
    ids = ps.ProximityIds(max_speed=5.0)
    a = person(1.0, 0.0)
    ids.assign(0.0, frame(a))
    blind = a.copy()
    blind[:8] = np.nan                 # spine, head and left arm missing
    assert ids.assign(1 / 30, frame(blind)) == (0,)
    assert ids.assign(2 / 30, frame(a)) == (0,)
    gone = np.full_like(a, np.nan)
    assert ids.assign(3 / 30, frame(gone)) == (1,)


def test_proximity_ids_forget_people_gone_for_long():
    ids = ps.ProximityIds(max_speed=5.0, forget_s=1.0)
    a = person(1.0, 0.0)
    ids.assign(0.0, frame(a))
    assert ids.assign(0.9, frame(a)) == (0,)
    assert ids.assign(2.0, frame(a)) == (1,)


def test_distance_and_facing_equals_the_vector_formulas():
    """The written-out cross product against np.cross, NaN and inf bodies included."""
    from handshake_ros.core.partner_selection import distance_and_facing
    from handshake_ros.core.kinect_joints import UPPER
    rng = np.random.default_rng(3)
    bodies = rng.normal(size=(200, 15, 3))
    bodies[5, UPPER['ShoulderLeft']] = np.nan
    bodies[6, UPPER['SpineBase'], 0] = np.inf
    bodies[7, UPPER['ShoulderLeft']] = bodies[7, UPPER['ShoulderRight']]   # degenerate
    base = bodies[:, UPPER['SpineBase']]
    forward = np.cross(bodies[:, UPPER['ShoulderLeft']] - bodies[:, UPPER['ShoulderRight']],
                       bodies[:, UPPER['SpineShoulder']] - base)[:, :2]
    with np.errstate(invalid='ignore'):
        to_robot = -base[:, :2]
        cosine = np.einsum('ij,ij->i', forward, to_robot) / (
            np.linalg.norm(forward, axis=1) * np.linalg.norm(to_robot, axis=1))
        expected = np.arccos(np.clip(cosine, -1, 1))
    distance, angle = distance_and_facing(bodies)
    good = np.isfinite(expected)
    np.testing.assert_allclose(angle[good], expected[good], atol=1e-6)
    assert (angle[[5, 6, 7]] == np.pi).all() and distance[6] == np.inf
    np.testing.assert_allclose(distance[good], np.linalg.norm(base[good, :2], axis=1))


def _reference_ids(stream, max_speed, slack=0.1, forget_s=1.0):
    """ProximityIds' rule, one pair at a time (greedy from the closest, ties to the older id)."""
    tracks, next_id, out = {}, 0, []
    for stamp, bodies in stream:
        tracks = {i: t for i, t in tracks.items() if stamp - t[0] <= forget_s}
        pairs = []
        for track_id, (seen, joints) in tracks.items():
            for b, body in enumerate(bodies):
                distance = np.linalg.norm(body - joints, axis=-1)
                finite = np.isfinite(distance)
                if finite.any() and distance[finite].mean() <= max_speed * (stamp - seen) + slack:
                    pairs.append((distance[finite].mean(), track_id, b))
        ids, used = [None] * len(bodies), set()
        for _, track_id, b in sorted(pairs):
            if ids[b] is None and track_id not in used:
                ids[b], _ = track_id, used.add(track_id)
        for b, body in enumerate(bodies):
            if ids[b] is None:
                ids[b], next_id = next_id, next_id + 1
            if np.isfinite(body).all(axis=1).any():
                tracks[ids[b]] = (stamp, body.copy())
        out.append(tuple(ids))
    return out


def test_proximity_ids_match_the_pairwise_rule_for_any_number_of_people():
    from handshake_ros.core.partner_selection import ProximityIds
    rng = np.random.default_rng(11)
    people = rng.normal(scale=1.0, size=(4, 15, 3))
    stream = []
    for k in range(300):
        present = [p for p in range(4) if rng.random() < 0.7]
        bodies = people[present] + rng.normal(scale=0.01, size=(len(present), 15, 3))
        if len(present) and rng.random() < 0.1:
            bodies[0, rng.integers(15)] = np.nan
        rng.shuffle(bodies)
        people += rng.normal(scale=0.02, size=people.shape)
        stream.append((k / 30.0, bodies))
    ids = ProximityIds(max_speed=5.0)
    assert [ids.assign(stamp, bodies) for stamp, bodies in stream] == \
        _reference_ids(stream, 5.0)
