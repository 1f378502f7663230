"""`colcon build` and `colcon build --symlink-install` of a copy of the package, and what
they install: the share files the nodes and launch files look for and one console
script per node under lib/handshake_ros (where `ros2 run` looks).

colcon comes from PyPI (colcon-common-extensions, in requirements-ros.txt); without it
these tests skip. No ROS installation is needed: colcon builds ament_python packages
with setuptools.
"""
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

from handshake_ros.nodes.registry import NODE_CLASSES

ROOT = Path(__file__).resolve().parents[1]
SHARE_FILES = ('package.xml', 'config/handshake.yaml', 'config/robots/pepper.yaml',
               'config/robots/elenoide.yaml', 'launch_scripts/handshake.launch.py',
               'launch_scripts/fake_robot.launch.py', 'urdf/pepper.urdf',
               'models/hand_predictor.npz', 'models/hand_predictor.json', 'models/reach_promp.npz')
#: What the build needs from the source folder (no tests, results or data).
SOURCES = ('setup.py', 'setup.cfg', 'package.xml', 'README.md', 'requirements-ros.txt',
           'resource', 'handshake_ros', 'launch_scripts', 'config', 'urdf', 'models')


def colcon():
    beside = Path(sys.executable).parent
    found = shutil.which('colcon') or shutil.which('colcon', path=str(beside))
    if found is None:
        pytest.skip('colcon is not installed (pip install colcon-common-extensions)')
    return found


@pytest.fixture
def workspace(tmp_path):
    """A colcon workspace with a copy of the package in src/."""
    source = tmp_path / 'src' / 'handshake_ros'
    source.mkdir(parents=True)
    ignore = shutil.ignore_patterns('__pycache__', '*.egg-info', '*.pyc')
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=ignore)
        else:
            shutil.copy2(path, source / name)
    return tmp_path


def build(workspace, *options):
    done = subprocess.run([colcon(), 'build', *options, '--event-handlers',
                           'console_cohesion+'], cwd=workspace, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return workspace / 'install' / 'handshake_ros'


def check_install_tree(install):
    share = install / 'share' / 'handshake_ros'
    for name in SHARE_FILES:
        assert (share / name).is_file(), name
    assert (install / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'handshake_ros').is_file()
    scripts = install / 'lib' / 'handshake_ros'
    for name in (*NODE_CLASSES, 'handshake'):
        script = scripts / name
        assert script.is_file(), name
        assert f"'console_scripts', '{name}'" in script.read_text(), name


def test_colcon_build_installs_share_files_and_node_scripts(workspace):
    install = build(workspace)
    check_install_tree(install)
    packages = list((install / 'lib').glob('python3*/site-packages/handshake_ros'))
    assert packages and (packages[0] / 'runtimes' / 'ros_entry_points.py').is_file()
    entry_points, = (install / 'lib').glob('python3*/site-packages/handshake_ros-*/'
                                           'entry_points.txt')
    for name in NODE_CLASSES:
        assert f'{name} = handshake_ros.runtimes.ros_entry_points:{name}_main' in \
            entry_points.read_text(), name


def test_colcon_symlink_install_links_the_sources(workspace):
    install = build(workspace, '--symlink-install')
    check_install_tree(install)
    # The package itself is not copied: the install points at the source folder.
    build_folder = workspace / 'build' / 'handshake_ros'
    links = list((install / 'lib').glob('python3*/site-packages/handshake*.egg-link'))
    assert links and str(build_folder) in links[0].read_text()
    package = build_folder / 'handshake_ros'
    assert package.is_symlink() and package.resolve() == \
        (workspace / 'src' / 'handshake_ros' / 'handshake_ros').resolve()
