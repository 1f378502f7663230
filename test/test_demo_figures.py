"""Demo figures: prediction snapshots, the meeting GIF and strip, FakeRobot markers."""
import os

import numpy as np
from PIL import Image, ImageSequence
import pybullet_data
import pytest

from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.evaluation import demo_figures
from handshake_ros.evaluation.demo_figures import (
    MeetingScene, plot_prediction_snapshots, render_meeting_gif, render_meeting_strip,
    snapshot_frames)
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.sim.fake_robot import arm_spec, ArmSpec, FakeRobot

SMALL = (96, 72)
PERIOD = 1.0 / 30.0


@pytest.fixture(scope='module')
def pepper():
    return load_profile('pepper')


@pytest.fixture(scope='module')
def kinematics(pepper):
    return pepper.kinematics()


def pepper_spec(profile):
    return arm_spec(profile)


def reach(profile, count):
    """Arm joints from rest to a raised forearm: the hand moves ~0.2 m forward and up."""
    goal = np.clip(profile.rest + np.array([-0.6, 0.0, 0.0, 0.9]), profile.lower,
                   profile.upper)
    return profile.rest + np.linspace(0.0, 1.0, count)[:, None] * (goal - profile.rest)


def red_pixels(image):
    image = np.asarray(image, dtype=int)
    return (image[..., 0] > 150) & (image[..., 1] < 60) & (image[..., 2] < 60)


def synthetic_episode(count=25):
    """A standing partner 0.9 m ahead, facing the robot, raising the right hand."""
    rng = np.random.default_rng(3)
    body = rng.normal(scale=0.15, size=(len(UPPER), 3)) + [0.9, 0.0, 0.0]
    skeletons = np.repeat(body[None], count, axis=0)
    start, end = np.array([0.85, 0.15, -0.4]), np.array([0.45, 0.0, -0.1])
    s = np.linspace(0.0, 1.0, count)[:, None]
    skeletons[:, UPPER['HandRight']] = start + s * (end - start)
    predictions = end + (1.0 - s) * [0.1, -0.05, 0.05]
    predictions[:3] = np.nan                  # the predictor needs a few frames
    targets = skeletons[:, UPPER['HandRight']] * (1 - s) + predictions * s
    robot_hand = np.array([0.1, -0.15, -0.3]) + s * (end - [0.1, -0.15, -0.3]) * 0.9
    return skeletons, predictions, targets, robot_hand


# -- snapshots -------------------------------------------------------------------------

def test_snapshot_frames_span_onset_to_end():
    assert snapshot_frames(41, (0, .25, .5, .75, 1.0)) == [0, 10, 20, 30, 40]
    assert snapshot_frames(41, (0, 1.0), onset_index=8) == [8, 40]
    with pytest.raises(ValueError):
        snapshot_frames(5, (0,), onset_index=5)


def test_snapshots_write_png_of_the_documented_size(tmp_path):
    path = tmp_path / 'snapshots.png'
    plot_prediction_snapshots(path, *synthetic_episode(), title='synthetic', period=PERIOD)
    with Image.open(path) as image:
        assert image.format == 'PNG'
        width, height = (round(v * demo_figures.SNAPSHOT_DPI)
                         for v in demo_figures.SNAPSHOT_SIZE_IN)
        assert image.size == (width, height)
        pixels = np.asarray(image.convert('RGB'))
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50   # something was drawn


def test_snapshots_refuse_mismatched_arrays(tmp_path):
    skeletons, predictions, targets, robot_hand = synthetic_episode()
    with pytest.raises(ValueError, match='targets'):
        plot_prediction_snapshots(tmp_path / 'x.png', skeletons, predictions, targets[1:],
                                  robot_hand)
    with pytest.raises(ValueError, match='skeletons'):
        plot_prediction_snapshots(tmp_path / 'x.png', skeletons[:, :10], predictions,
                                  targets, robot_hand)


# -- FakeRobot: markers, link poses, teleport ------------------------------------------

def test_marker_is_drawn_where_set_and_gone_after_removal(pepper):
    with FakeRobot(pepper_spec(pepper), gravity=False, meshes=True) as robot:
        spot = robot.link_pose('base_link')[0] + [0.4, -0.3, 0.0]   # clear of the body
        camera = dict(target=spot, distance=0.6, yaw=55, pitch=-10)
        assert not red_pixels(robot.camera_image(*SMALL, **camera)).any()
        robot.set_marker('hand', spot, radius=0.04, rgba=(1, 0, 0, 1))
        np.testing.assert_allclose(robot.marker_position('hand'), spot, atol=1e-9)
        red = red_pixels(robot.camera_image(*SMALL, **camera))
        assert red.sum() > 20
        rows, cols = np.nonzero(red)     # the camera looks at the marker: image centre
        assert abs(rows.mean() - SMALL[1] / 2) < 4 and abs(cols.mean() - SMALL[0] / 2) < 4
        robot.set_marker('hand', spot + [0.0, 0.0, 1.0])    # moved far above the view
        assert not red_pixels(robot.camera_image(*SMALL, **camera)).any()
        robot.set_marker('hand', spot)
        robot.remove_marker('hand')
        assert not red_pixels(robot.camera_image(*SMALL, **camera)).any()
        robot.remove_marker('hand')                           # already gone: ignored
        with pytest.raises(KeyError):
            robot.marker_position('hand')


def test_marker_changes_colour_and_size(pepper):
    with FakeRobot(pepper_spec(pepper), gravity=False, meshes=True) as robot:
        spot = robot.link_pose('base_link')[0] + [0.4, -0.3, 0.0]
        camera = dict(target=spot, distance=0.6, yaw=55, pitch=-10)
        robot.set_marker('m', spot, radius=0.02, rgba=(1, 0, 0, 1))
        small = red_pixels(robot.camera_image(*SMALL, **camera)).sum()
        robot.set_marker('m', spot, radius=0.05, rgba=(1, 0, 0, 1))
        assert red_pixels(robot.camera_image(*SMALL, **camera)).sum() > 3 * small
        robot.set_marker('m', spot, radius=0.05, rgba=(0, 0, 1, 1))
        image = robot.camera_image(*SMALL, **camera).astype(int)
        assert not red_pixels(image).any()
        assert ((image[..., 2] > 150) & (image[..., 0] < 60)).sum() > 20


def test_markers_do_not_touch_the_physics(pepper):
    """A marker inside the moving arm neither collides with it nor slows it."""
    spec = pepper_spec(pepper)
    goal = reach(pepper, 2)[-1]
    paths = []
    for marker in (False, True):
        with FakeRobot(spec) as robot:
            if marker:
                robot.set_marker('m', robot.end_effector_pose()[0], radius=0.1)
            robot.command(spec.joint_names, goal)
            path = []
            for _ in range(10):
                robot.step(0.05)
                path.append(robot.joint_state()[0])
            paths.append(np.array(path))
    np.testing.assert_array_equal(paths[0], paths[1])


def test_reset_joints_teleports_and_holds(pepper):
    spec = pepper_spec(pepper)
    q = reach(pepper, 2)[-1]
    with FakeRobot(spec) as robot:
        robot.reset_joints(q)
        np.testing.assert_allclose(robot.joint_state()[0], q, atol=1e-12)
        np.testing.assert_allclose(robot.target, q)
        robot.step(0.2)
        np.testing.assert_allclose(robot.joint_state()[0], q, atol=1e-3)
        robot.reset_joints([1.2], names=['LShoulderPitch'])   # a joint outside the arm
        robot.step(0.2)
        np.testing.assert_allclose(robot.joint_state()[0], q, atol=1e-3)
        with pytest.raises(ValueError):
            robot.reset_joints([0.0], names=['no_such_joint'])
        with pytest.raises(ValueError):
            robot.reset_joints(q[:2])
        assert robot.root_link == 'base_footprint' == robot.links[0]


# -- base frame -> pybullet world ------------------------------------------------------

def test_base_frame_point_lands_on_the_end_effector(pepper, kinematics):
    """Pepper's base_link is 0.82 m above the URDF root: FK in the base frame, converted,
    must be where pybullet has the palm, and a marker put there must sit on it."""
    with MeetingScene(pepper) as scene:
        np.testing.assert_allclose(scene.base_origin, [0.0, 0.0, 0.82], atol=1e-6)
        for q in reach(pepper, 4):
            hand = kinematics.forward(q)
            scene.pose(q, hand)
            palm = scene.robot.end_effector_pose()[0]
            np.testing.assert_allclose(scene.to_world(hand), palm, atol=1e-6)
            np.testing.assert_allclose(scene.robot.marker_position('hand'), palm, atol=1e-6)
            np.testing.assert_allclose(scene.to_base(palm), hand, atol=1e-6)


def test_arm_spec_finds_its_base_frame_in_the_shipped_profile(pepper):
    """arm_spec(profile) carries no base frame: the shipped profile supplies it."""
    for scene in (MeetingScene(pepper_spec(pepper)),
                  MeetingScene(pepper_spec(pepper), base_frame='base_link')):
        with scene:
            np.testing.assert_allclose(scene.base_origin, [0.0, 0.0, 0.82], atol=1e-6)


def test_arm_of_no_shipped_profile_needs_the_base_frame_named():
    urdf = os.path.join(pybullet_data.getDataPath(), 'kuka_iiwa', 'model.urdf')
    joints = tuple(f'lbr_iiwa_joint_{i}' for i in range(1, 8))
    spec = ArmSpec(urdf=urdf, joint_names=joints, lower=-np.ones(7), upper=np.ones(7),
                   max_velocity=np.ones(7), end_effector_link='lbr_iiwa_link_7',
                   rest=np.zeros(7))
    with pytest.raises(ValueError, match='base frame'):
        MeetingScene(spec)
    with MeetingScene(spec, base_frame='lbr_iiwa_link_0') as scene:
        np.testing.assert_allclose(scene.base_origin, 0.0, atol=1e-9)


# -- GIF and strip ---------------------------------------------------------------------

def gif_frames(path):
    with Image.open(path) as image:
        info = dict(image.info, animated=image.is_animated, n=image.n_frames)
        frames = [np.asarray(f.convert('RGB')) for f in ImageSequence.Iterator(image)]
    return info, frames


def test_gif_animates_the_arm(pepper, tmp_path):
    count, every = 11, 2
    path = tmp_path / 'meeting.gif'
    hands = np.full((count, 3), np.nan)          # no marker: only the arm can change
    written = render_meeting_gif(path, pepper, reach(pepper, count), hands, PERIOD,
                                 every=every, size=SMALL, caption=False)
    info, frames = gif_frames(path)
    assert written == info['n'] == 6 and info['animated']
    assert info['loop'] == 0
    assert abs(info['duration'] - PERIOD * every * 1000) <= 10   # GIF stores 10 ms steps
    assert frames[0].shape == (SMALL[1], SMALL[0], 3)
    for before, after in zip(frames, frames[1:]):
        assert np.abs(before.astype(int) - after).sum(axis=2).astype(bool).sum() > 10


def test_gif_shows_the_partner_hand(pepper, kinematics, tmp_path):
    joints = reach(pepper, 4)
    ahead = np.array([0.35, -0.25, 0.0])      # in front of the robot, clear of the arm
    hands = np.array([ahead, ahead, [np.nan] * 3, ahead])
    path = tmp_path / 'hand.gif'
    render_meeting_gif(path, pepper, joints, hands, PERIOD, every=1, size=SMALL)
    _, frames = gif_frames(path)
    visible = [red_pixels(frame).sum() for frame in frames]
    assert visible[0] > 10 and visible[1] > 10 and visible[3] > 10
    assert visible[2] == 0


def test_strip_puts_frames_side_by_side(pepper, tmp_path):
    count = 9
    path = tmp_path / 'strip.png'
    hands = np.repeat([[0.35, -0.25, 0.0]], count, axis=0)
    shown = render_meeting_strip(path, pepper, reach(pepper, count), hands, PERIOD,
                                 frames=4, size=SMALL)
    assert shown == 4
    with Image.open(path) as image:
        assert image.size == (4 * SMALL[0] + 3 * 4, SMALL[1])
        pixels = np.asarray(image.convert('RGB'))
    tiles = [pixels[:, k * (SMALL[0] + 4):k * (SMALL[0] + 4) + SMALL[0]] for k in range(4)]
    assert not np.array_equal(tiles[0], tiles[-1])
    assert all(red_pixels(tile).sum() > 10 for tile in tiles)


def orange_pixels(image):
    image = np.asarray(image, dtype=int)
    return (image[..., 0] > 190) & (image[..., 1] > 110) & (image[..., 1] < 190) & \
        (image[..., 2] < 90)


def test_gif_draws_the_partner_arm_and_a_legend_at_a_readable_size(pepper, tmp_path):
    joints = reach(pepper, 2)
    hand = np.array([0.35, -0.25, 0.0])
    hands = np.array([hand, hand])
    # Shoulder, elbow, wrist and hand of a partner standing ahead, arm reaching forward.
    arm = np.array([[0.75, -0.1, 0.25], [0.6, -0.2, 0.05], [0.45, -0.24, 0.0], hand])
    arms = np.array([arm, arm])
    plain, drawn = tmp_path / 'plain.gif', tmp_path / 'drawn.gif'
    render_meeting_gif(plain, pepper, joints, hands, PERIOD, every=1, legend=False,
                       caption=False)
    render_meeting_gif(drawn, pepper, joints, hands, PERIOD, every=1, partner_arms=arms)
    (_, without), (_, with_arm) = gif_frames(plain), gif_frames(drawn)
    assert with_arm[0].shape == (480, 640, 3)        # the default size
    assert orange_pixels(without[0]).sum() == 0
    assert orange_pixels(with_arm[0]).sum() > 500     # the arm, and its legend swatch
    # The legend: a light panel in the bottom right corner, where the plain one is empty.
    corner = (slice(430, 470), slice(420, 630))
    assert (with_arm[0][corner].min(axis=2) > 240).mean() > 0.5
    assert (without[0][corner].min(axis=2) > 240).mean() < 0.05
    with pytest.raises(ValueError, match='partner_arms'):
        render_meeting_gif(tmp_path / 'bad.gif', pepper, joints, hands, PERIOD,
                           partner_arms=arms[:, :1])


def _run(hand, end, reachable, count=5):
    from handshake_ros.evaluation.closed_loop import EpisodeRun
    times = np.arange(count) / 30.0
    s = np.linspace(0.0, 1.0, count)[:, None]
    start = np.array([0.1, -0.15, -0.3])
    return EpisodeRun(source='/some/where/S001C001P001R001A058.skeleton',
                      method='promp_lstm', times=times,
                      partner_hand=np.repeat([hand], count, axis=0) + (1 - s) * 0.2,
                      predicted=np.repeat([hand], count, axis=0),
                      target=np.repeat([hand], count, axis=0),
                      end_effector=start + s * (np.asarray(end) - start),
                      joints=np.linspace(0.0, 0.5, count)[:, None] * np.ones(4),
                      commands=np.linspace(0.0, 0.5, count)[:, None] * np.ones(4),
                      arrival_frame=count - 1, reachable=reachable, violations=0,
                      speed_corrections=0)


def test_spatial_figure_keeps_a_grid_of_partners_apart(tmp_path):
    from handshake_ros.evaluation.evaluation_plots import plot_spatial, spatial_figure
    import matplotlib.pyplot as plt
    grid = [(dy, dz) for dy in (-0.1, 0.0, 0.1) for dz in (-0.1, 0.0, 0.1)]
    runs = [_run([0.4, dy, dz], [0.38, dy + 0.01, dz - 0.02], k % 2 == 0)
            for k, (dy, dz) in enumerate(grid)]
    fig = spatial_figure(runs, 'pepper')
    try:
        front = fig.axes[0]
        partner = {tuple(np.round(c.get_offsets()[0], 6)) for c in front.collections
                   if len(c.get_offsets()) == 1}
        assert partner == {(round(dy, 6), round(dz, 6)) for dy, dz in grid}   # 9, not 3
        assert all(ax.get_ylabel() and ax.get_xlabel() for ax in fig.axes)
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert labels == ['partner hand (reachable)', 'partner hand (out of reach)',
                          'robot hand']
        handles = fig.legends[0].legend_handles
        colours = [tuple(h.get_edgecolor()[0]) for h in handles[:2]] + \
            [tuple(handles[2].get_facecolor()[0])]
        assert len(set(colours)) == 3
    finally:
        plt.close(fig)
    plot_spatial(tmp_path / 'spatial.png', runs, 'pepper')
    assert Image.open(tmp_path / 'spatial.png').format == 'PNG'


def test_interaction_figure_names_every_line_in_its_legend(pepper):
    from handshake_ros.control.reaching_controller import robot_prior
    from handshake_ros.core.promp import ProMP
    from handshake_ros.evaluation.evaluation_plots import interaction_figure
    from handshake_ros.share_files import default_model_dir, PROMP_FILE
    import matplotlib.pyplot as plt
    prior = robot_prior(ProMP.load(default_model_dir() / PROMP_FILE), pepper)
    fig = interaction_figure(_run([0.4, 0.0, 0.0], [0.39, 0.0, 0.0], True), prior, 1.0667,
                             'pepper')
    try:
        rows = np.array(fig.axes).reshape(2, -1)
        for row in rows:
            legend = {t.get_text() for t in row[0].get_legend().get_texts()}
            for ax in row:
                if not ax.axison:
                    continue
                assert ax.get_ylabel()
                for line in ax.get_lines():
                    assert line.get_label() in legend, line.get_label()
        assert "partner's hand arrives" in legend
        assert 'S001C001P001R001A058.skeleton (reachable' in fig._suptitle.get_text()
    finally:
        plt.close(fig)
