import numpy as np

from handshake_ros.core.kinect_joints import KINECT, UPPER_BODY_INDICES
from handshake_ros.evaluation.onset_benchmark import (clairvoyant_frames, human_start_delays,
                                                      MotionOnsetDetector, synthetic_reaches,
                                                      synthetic_rests, table)


def test_the_bound_falls_with_more_joints_and_never_above_the_detector():
    reaches = synthetic_reaches(6, seed=3)
    for track in reaches:
        hand = clairvoyant_frames(track)
        assert hand == clairvoyant_frames(track, [KINECT['HandRight']])
        assert clairvoyant_frames(track, UPPER_BODY_INDICES) <= hand
        assert clairvoyant_frames(track, range(25)) <= clairvoyant_frames(
            track, UPPER_BODY_INDICES)
        detector = MotionOnsetDetector()
        fired = next(k for k in range(len(track.noisy))
                     if detector.update(k / 30, track.noisy[k]) is not None)
        assert fired - track.onset >= hand - 2   # no detector beats the bound by much


def test_human_start_delays_are_the_responder_after_the_initiator():
    initiator, responder = human_start_delays(5, seed=1)
    assert initiator.shape == responder.shape == (5,)
    assert np.all(initiator > 0) and np.all(responder > initiator)


def test_the_table_has_one_row_per_setting():
    reaches = synthetic_reaches(3, seed=0)
    settings = (('default', MotionOnsetDetector),)
    rests = synthetic_rests(3, seed=0)
    lines = table(reaches, rests, rests, settings)
    assert len(lines) == 3 and lines[2].startswith('default')
