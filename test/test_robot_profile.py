from pathlib import Path

import numpy as np
import pytest
import yaml

from handshake_ros.core.promp import BASIS_PRESETS, ProMP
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


def test_unknown_profile_and_bad_yaml(tmp_path):
    with pytest.raises(ProfileError, match='shipped: elenoide, pepper, romeo'):
        load_profile('nao')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('robot: [1, 2\n')
    with pytest.raises(ProfileError, match='not valid YAML'):
        load_profile(bad)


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
