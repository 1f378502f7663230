"""`handshake profile`: the derived mapping reproduces the hand-written profiles, and what
cannot be derived is refused in one line naming the URDF, the link or the chain."""
import numpy as np
import pytest

from handshake_ros.cli.main import main
from handshake_ros.core.promp import ProMP
from handshake_ros.robots.profile_derivation import DerivationError, derive_profile, load_derived
from handshake_ros.robots.robot_profile import available_profiles, load_profile
from handshake_ros.share_files import chosen_profiles
from handshake_ros.share_files import default_model_dir, PROMP_FILE, share_path

GENERATED = ('g1', 'icub', 'talos', 'tiago')


@pytest.fixture(scope='module')
def promp():
    return ProMP.load(default_model_dir() / PROMP_FILE)


def _derived_as_shipped(name, promp):
    shipped = load_profile(name)
    urdf = {'pepper': str(share_path('urdf') / 'pepper.urdf'),
            'romeo': 'example-robot-data:romeo_description/urdf/romeo_small.urdf'}[name]
    derived = derive_profile(urdf, shipped.base_frame, shipped.end_effector_frame, promp,
                             name=name)
    return shipped, derived, load_derived(derived)


@pytest.mark.parametrize('name', ['pepper', 'romeo'])
def test_derived_mapping_is_the_hand_written_one(name, promp):
    shipped, derived, profile = _derived_as_shipped(name, promp)
    assert profile.joints == shipped.joints
    assert profile.sign == pytest.approx(shipped.sign)
    # Offsets too: Pepper's 9-degree elbow bend and Romeo's tilted shoulder axes (26 and 10
    # degrees) are within SNAP_DEG of a right angle, left to the IK as the hand-written
    # profiles do.
    assert profile.offset == pytest.approx(shipped.offset)
    assert profile.lower == pytest.approx(shipped.lower)
    assert profile.max_velocity == pytest.approx(shipped.max_velocity)
    # The held joints are the shipped ones, and for Romeo also TrunkYaw (between its base
    # `body` and the shoulder): held at 0 either way, the derived profile says so.
    assert set(shipped.held) <= set(profile.held)
    assert all(value == 0.0 for value in profile.held.values())
    assert not derived.candidate.swapped
    assert max(derived.candidate.error_deg['upper_arm_mean'],
               derived.candidate.error_deg['forearm_mean']) < 15.0


@pytest.mark.parametrize('name', ['pepper', 'romeo'])
def test_rest_differs_only_where_it_was_chosen_by_hand(name, promp):
    """The rest is the people's start posture; the hand-written ones are rounded choices
    (Pepper's elbow yaw 1.2 against the people's 1.49), within 0.3 rad of it."""
    shipped, derived, profile = _derived_as_shipped(name, promp)
    assert np.all((profile.rest >= profile.lower) & (profile.rest <= profile.upper))
    assert np.abs(profile.rest - shipped.rest).max() < 0.35
    assert derived.placement is None and profile.placement == pytest.approx([0.0, 0.0, 0.0])


def test_the_explanation_names_each_joint_and_why(promp):
    _, derived, _ = _derived_as_shipped('romeo', promp)
    text = derived.explanation()
    for line in ('shoulder_roll <- RShoulderYaw', 'elbow_yaw <- RElbowRoll',
                 'elbow_roll <- RElbowYaw', 'TrunkYaw 0'):
        assert line in text
    assert 'deg from the human shoulder_pitch axis (y)' in text
    assert 'RElbowRoll = +1 * elbow_yaw +0.0000' in derived.yaml_text()


def test_the_shipped_generated_profiles_are_what_the_command_derives(promp):
    """Mapping, holds, limits and rest of config/robots/{g1,icub,talos,tiago}.yaml are the
    derivation's (the placement needs the training episodes, not in the repository)."""
    assert set(GENERATED) <= set(available_profiles())
    for name in GENERATED:
        shipped = load_profile(name)
        urdf = share_path('config') / 'robots' / f'{name}.yaml'
        source = [line.split(': ', 1)[1] for line in urdf.read_text().splitlines()
                  if line.startswith('  urdf: ')][0]
        derived = load_derived(derive_profile(source, shipped.base_frame,
                                              shipped.end_effector_frame, promp, name=name))
        assert derived.joints == shipped.joints, name
        assert derived.sign == pytest.approx(shipped.sign), name
        assert derived.offset == pytest.approx(shipped.offset, abs=1e-4), name
        assert derived.held == shipped.held and derived.rest == pytest.approx(shipped.rest)
        assert np.any(shipped.placement != 0.0), f'{name}: placement not fitted'


SMALL_ARM = """<?xml version="1.0"?>
<robot name="small">
  <link name="torso"/>
  {links}
</robot>
"""


def _urdf(tmp_path, axes, name='arm.urdf'):
    """A chain torso -> l1 ... -> hand with one revolute joint per axis, 0.15 m apart."""
    parts, parent = [], 'torso'
    for i, axis in enumerate(axes, 1):
        offset = '0 -0.15 0' if i == 1 else '0.15 0 0'
        parts.append(f'<link name="l{i}"/><joint name="j{i}" type="revolute">'
                     f'<parent link="{parent}"/><child link="l{i}"/>'
                     f'<origin xyz="{offset}"/><axis xyz="{axis}"/>'
                     f'<limit lower="-2" upper="2" velocity="3" effort="10"/></joint>')
        parent = f'l{i}'
    parts.append(f'<link name="hand"/><joint name="palm" type="fixed"><parent link="{parent}"/>'
                 f'<child link="hand"/><origin xyz="0.15 0 0"/></joint>')
    path = tmp_path / name
    path.write_text(SMALL_ARM.format(links='\n  '.join(parts)))
    return str(path)


def test_a_small_canonical_arm_is_derived(tmp_path, promp):
    """Pitch y, roll z, twist x, elbow z, pointing forward: the identity map."""
    derived = derive_profile(_urdf(tmp_path, ['0 1 0', '0 0 1', '1 0 0', '0 0 1']),
                             'torso', 'hand', promp)
    assert [derived.joints, derived.sign.tolist()] == [('j1', 'j2', 'j3', 'j4'), [1, 1, 1, 1]]


@pytest.mark.parametrize('make, message', [
    (lambda tmp: str(tmp / 'missing.urdf'), r'URDF .*missing.urdf does not exist'),
    (lambda tmp: 'example-robot-data:nobody/robot.urdf',
     'example-robot-data has no nobody/robot.urdf'),
    (lambda tmp: (tmp / 'bad.urdf').write_text('<robot name="x"><link') and str(
        tmp / 'bad.urdf'), 'Pinocchio cannot read it'),
])
def test_a_bad_urdf_is_one_line_naming_it(tmp_path, promp, make, message):
    with pytest.raises(DerivationError, match=message) as info:
        derive_profile(make(tmp_path), 'torso', 'hand', promp)
    assert '\n' not in str(info.value)


@pytest.mark.parametrize('axes, base, hand, message', [
    (['0 1 0', '0 0 1', '1 0 0', '0 0 1'], 'torso', 'palm_link',
     "no hand link 'palm_link'"),
    (['0 1 0', '0 0 1', '1 0 0', '0 0 1'], 'chest', 'hand', "no base link 'chest'"),
    (['0 1 0', '0 0 1', '1 0 0', '0 0 1'], 'hand', 'torso', 'no joint moves hand link'),
    (['0 1 0', '0 0 1', '0 0 1'], 'torso', 'hand',
     r'has 3 revolute joints \(j1, j2, j3\); the human arm needs 4'),
    (['0 0 1', '0 0 1', '0 0 1', '0 0 1'], 'torso', 'hand',
     'the chain cannot realise the four human arm angles'),
])
def test_links_and_chains_that_do_not_fit_are_one_line(tmp_path, promp, axes, base, hand,
                                                       message):
    with pytest.raises(DerivationError, match=message) as info:
        derive_profile(_urdf(tmp_path, axes), base, hand, promp)
    assert '\n' not in str(info.value) and 'arm.urdf' in str(info.value)


def test_a_left_or_backwards_base_is_refused(tmp_path, promp):
    urdf = _urdf(tmp_path, ['0 1 0', '0 0 1', '1 0 0', '0 0 1']).replace('arm.urdf', 'l.urdf')
    text = open(urdf.replace('l.urdf', 'arm.urdf')).read().replace('0 -0.15 0', '0 0.15 0')
    open(urdf, 'w').write(text)
    with pytest.raises(DerivationError, match=r'at y = \+.* \(left\).*REP-103'):
        derive_profile(urdf, 'torso', 'hand', promp)


def test_command_writes_a_loadable_profile_and_never_overwrites(tmp_path, capsys):
    out = tmp_path / 'small.yaml'
    urdf = _urdf(tmp_path, ['0 1 0', '0 0 1', '1 0 0', '0 0 1'])
    args = ['profile', '--urdf', urdf, '--base', 'torso', '--hand', 'hand', '--out', str(out)]
    assert main(args + ['--no-placement']) == 0
    assert load_profile(out).joints == ('j1', 'j2', 'j3', 'j4')
    assert 'shoulder_pitch <- j1' in capsys.readouterr().out
    before = out.read_text()
    assert main(args + ['--no-placement']) == 2
    assert 'exists; pass --overwrite' in capsys.readouterr().err
    assert out.read_text() == before
    assert main(args + ['--no-placement', '--overwrite']) == 0
    assert main(args + ['--data', str(tmp_path / 'none.npz'), '--overwrite']) == 2
    assert '--no-placement' in capsys.readouterr().err


def test_evaluate_robot_all_and_lists():
    shipped = available_profiles()
    assert chosen_profiles(None) == shipped and chosen_profiles(['all']) == shipped
    assert chosen_profiles(['g1,talos', 'pepper', 'g1']) == ['g1', 'talos', 'pepper']
    assert chosen_profiles(['pepper', 'all'])[0] == 'pepper'
    with pytest.raises(ValueError, match='an empty name'):
        chosen_profiles(['pepper,,romeo'])
