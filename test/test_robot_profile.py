from pathlib import Path

import numpy as np
import pytest
import yaml

from handshake_ros.core.promp import ProMP
from handshake_ros.core.rbf_basis import BASIS_PRESETS
from handshake_ros.robots.robot_profile import (available_profiles, load_profile,
                                                ProfileError)

SHIPPED = Path(__file__).resolve().parents[1] / 'config' / 'robots'


def test_every_shipped_profile_loads_and_fits_its_urdf():
    assert set(available_profiles()) >= {'pepper', 'elenoide', 'romeo'}
    for name in available_profiles():
        profile = load_profile(name)
        kinematics = profile.kinematics()
        assert kinematics.joint_names == profile.joints
        assert np.all(profile.lower >= kinematics.lower - 1e-9)
        assert np.all(profile.upper <= kinematics.upper + 1e-9)
        assert np.all(profile.max_velocity <= kinematics.max_velocity + 1e-9)
        assert np.all((profile.rest >= profile.lower) & (profile.rest <= profile.upper))
        hand = kinematics.forward(profile.rest)
        assert np.isfinite(hand).all() and 0.1 < np.linalg.norm(hand) < 1.5
        angles = np.random.default_rng(0).normal(size=(5, 4))
        assert profile.to_canonical(profile.to_robot(angles)) == pytest.approx(angles)


def test_pepper_profile_numbers():
    pepper = load_profile('pepper')
    assert pepper.joints == ('RShoulderPitch', 'RShoulderRoll', 'RElbowYaw', 'RElbowRoll')
    assert pepper.lower == pytest.approx([-2.08567, -1.56207, -2.08567, 0.00873])
    assert pepper.max_velocity == pytest.approx([7.34, 9.23, 7.34, 9.23])


def write_variant(tmp_path, base, change):
    data = yaml.safe_load((SHIPPED / f'{base}.yaml').read_text())
    change(data['robot'])
    path = tmp_path / 'variant.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize('change, message', [
    (lambda r: r['arm']['elbow_roll'].update(joint='RElbowBend'), "no joint 'RElbowBend'"),
    (lambda r: r.update(urdf='urdf/missing.urdf'), 'does not exist'),
    (lambda r: r.update(limits={'RShoulderRoll': {'upper': 0.5}}), 'does not fit the URDF'),
    (lambda r: r.update(limits={'RElbowRoll': {'max_velocity': 50.0}}), 'max_velocity'),
    (lambda r: r['rest'].update(RElbowRoll=3.0), 'outside the limits'),
    (lambda r: r['arm'].pop('elbow_yaw'), 'must map each of'),
    (lambda r: r['arm']['elbow_yaw'].update(sign=2), 'sign must be 1 or -1'),
    (lambda r: r.update(end_effector_frame='r_thumb'), "no link or frame 'r_thumb'"),
    (lambda r: r.update(held_joints={'Nose': 0.0}), "cannot hold joint 'Nose'"),
])
def test_bad_profiles_are_rejected_naming_the_file(tmp_path, change, message):
    path = write_variant(tmp_path, 'pepper', change)
    with pytest.raises(ProfileError, match=message) as info:
        load_profile(path)
    assert str(path) in str(info.value)


def write_text_variant(tmp_path, base, old, new):
    """The shipped profile with one line of its text replaced (keeps YAML as written)."""
    text = (SHIPPED / f'{base}.yaml').read_text()
    assert old in text
    path = tmp_path / 'variant.yaml'
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize('base, old, new, message', [
    # A typo in a limit used to fall back silently to the URDF's faster limit.
    ('elenoide', 'R_elbow_flexion: {max_velocity: 1.5}', 'R_elbow_flexion: {max_velocty: 1.5}',
     r"limits.R_elbow_flexion: unknown key 'max_velocty'; did you mean 'max_velocity'\?"),
    ('elenoide', '  limits:', '  limitz:', r"robot: unknown key 'limitz'; did you mean 'limits'"),
    ('elenoide', 'stale_after_s: 0.3', 'stale_afer_s: 0.3',
     r"bridge: unknown key 'stale_afer_s'; did you mean 'stale_after_s'"),
    ('pepper', 'base_xyz:', 'base_xzy:', "placement: unknown key 'base_xzy'"),
    ('pepper', 'RShoulderPitch, sign: 1', 'RShoulderPitch, sing: 1',
     r"arm.shoulder_pitch: unknown key 'sing'; did you mean 'sign'"),
    ('pepper', 'shoulder_roll: {joint', 'shoulder_rol: {joint',
     "arm: unknown key 'shoulder_rol'; did you mean 'shoulder_roll'"),
    ('pepper', 'rest: {RShoulderPitch', 'rest: {RShoulderPich',
     "rest: unknown key 'RShoulderPich'; did you mean 'RShoulderPitch'"),
    ('pepper', 'limits: {}', 'limits: {RElbowRol: {upper: 1.0}}',
     "limits: unknown key 'RElbowRol'; did you mean 'RElbowRoll'"),
    ('pepper', 'delay_s: 0.04', 'delay: 0.04', "actuator: unknown key 'delay'"),
    ('pepper', 'delay_s: 0.04', 'delay_s: 0.04\n    joints: {RElbowRoll: {tau: 0.1}}',
     "actuator.joints.RElbowRoll: unknown key 'tau'"),
    ('pepper', 'control_rate_hz: 30.0', 'control_rate_hz: 0',
     r'control_rate_hz must be in \(0, 1000\], got 0'),
    ('pepper', 'control_rate_hz: 30.0', 'control_rate_hz: -30',
     r'control_rate_hz must be in \(0, 1000\]'),
    ('pepper', 'control_rate_hz: 30.0', 'control_rate_hz: .inf',
     'control_rate_hz must be a finite number'),
    # Integers beyond int64 used to end in a TypeError from numpy.
    ('pepper', 'control_rate_hz: 30.0', f'control_rate_hz: {2 ** 70}',
     r'control_rate_hz must be in \(0, 1000\], got 1.18059e\+21'),
    ('pepper', 'control_rate_hz: 30.0', f'control_rate_hz: {10 ** 400}',
     'control_rate_hz must be a finite number, got 1000'),
    ('romeo', 'RElbowYaw: 0.3}', f'RElbowYaw: {-2 ** 64}}}',
     r'rest \[.*-1.8446744073709552e\+19\] is outside the limits'),
    ('pepper', 'limits: {}', 'limits: [RElbowRoll]', 'limits must be a mapping'),
    ('romeo', 'placement: {base_xyz: [0.18, -0.02, 0.2]}', 'placement: [0.18, -0.02, 0.2]',
     'placement must be a mapping'),
    ('romeo', 'RElbowYaw: 0.3}', 'RElbowYaw: .nan}', 'rest: RElbowYaw must be a finite number'),
    ('pepper', 'stale_after_s: 0.2', 'stale_after_s: 0', r'stale_after_s must be in \(0, 10\]'),
    ('pepper', 'stale_after_s: 0.2', 'stale_after_s: -1', 'stale_after_s must be in'),
    ('pepper', 'mode: joint_angles', 'mode: joint_angels', 'mode must be one of'),
    ('pepper', 'time_constant_s: 0.05', 'time_constant_s: -0.05',
     r'actuator: time_constant_s must be in \[0, 2\]'),
    ('pepper', 'delay_s: 0.04', 'delay_s: 40', r'actuator: delay_s must be in \[0, 1\]'),
])
def test_profile_mistakes_are_one_line_errors_naming_file_and_key(tmp_path, base, old, new,
                                                                  message):
    path = write_text_variant(tmp_path, base, old, new)
    with pytest.raises(ProfileError, match=message) as info:
        load_profile(path)
    text = str(info.value)
    assert text.startswith(str(path)) and '\n' not in text


def test_unknown_top_level_section_is_refused(tmp_path):
    path = write_variant(tmp_path, 'pepper', lambda r: None)
    path.write_text(path.read_text() + 'robto: {}\n')
    with pytest.raises(ProfileError, match="unknown key 'robto'; did you mean 'robot'"):
        load_profile(path)


def test_actuator_model_for_all_joints_and_per_joint(tmp_path):
    assert load_profile('elenoide').actuator.delay_s == pytest.approx([0.1] * 4)
    path = write_variant(tmp_path, 'pepper', lambda r: r.update(actuator={
        'delay_s': 0.02, 'time_constant_s': 0.03,
        'joints': {'RElbowRoll': {'time_constant_s': 0.2}, 'RShoulderPitch': {'delay_s': 0}}}))
    actuator = load_profile(path).actuator
    assert actuator.delay_s == pytest.approx([0.0, 0.02, 0.02, 0.02])
    assert actuator.time_constant_s == pytest.approx([0.03, 0.03, 0.03, 0.2])
    ideal = write_variant(tmp_path, 'pepper', lambda r: r.pop('actuator'))
    assert load_profile(ideal).actuator.is_ideal


def test_unknown_profile_and_bad_yaml(tmp_path):
    shipped = 'shipped: elenoide, g1, icub, pepper, romeo, talos, tiago'
    with pytest.raises(ProfileError, match=shipped):
        load_profile('nao')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('robot: [1, 2\n')
    with pytest.raises(ProfileError, match=r'bad.yaml:2: not valid YAML') as info:
        load_profile(bad)
    assert '\n' not in str(info.value)


def test_a_canonical_promp_maps_exactly_into_robot_joints():
    rng = np.random.default_rng(2)
    demos = [np.cumsum(rng.normal(0, 0.05, (30, 4)), axis=0) + [1.4, -0.1, 1.5, 0.3]
             for _ in range(40)]
    canonical = ProMP.fit(demos, BASIS_PRESETS['k8'])
    romeo = load_profile('romeo')
    sign = np.diag(romeo.sign)
    mapped = canonical.affine(sign, romeo.offset, dof_names=romeo.joints)
    for phase in (0.0, 0.3, 1.0):
        mean, cov = canonical.marginal(phase)
        mapped_mean, mapped_cov = mapped.marginal(phase)
        assert mapped_mean == pytest.approx(romeo.to_robot(mean))
        assert mapped_cov == pytest.approx(sign @ cov @ sign.T)
