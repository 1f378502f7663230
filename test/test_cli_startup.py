"""`handshake --help` must answer at once on a robot's computer: the parsers load no heavy
framework, and no third-party banner reaches the user's terminal."""
import subprocess
import sys

import pytest

from handshake_ros.cli.main import COMMANDS

HEAVY = ('torch', 'scipy', 'matplotlib', 'pybullet', 'pinocchio', 'rosbags', 'rclpy')
COMMAND_NAMES = [module.__name__.rsplit('.', 1)[1].removesuffix('_command')
                 for module in COMMANDS]


def _python(code):
    return subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)


def test_building_every_parser_loads_no_heavy_framework():
    done = _python('import sys\n'
                   'from handshake_ros.cli.main import build_parser\n'
                   'build_parser()\n'
                   f'print([m for m in {HEAVY!r} if m in sys.modules])')
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == '[]'


@pytest.mark.parametrize('command', [[]] + [[name] for name in COMMAND_NAMES],
                         ids=['handshake'] + COMMAND_NAMES)
def test_help_prints_usage_and_nothing_on_stderr(command):
    done = subprocess.run([sys.executable, '-m', 'handshake_ros.cli.main', *command,
                           '--help'], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith('usage: handshake')
    assert done.stderr == ''


def test_pybullet_is_imported_without_its_banner_and_other_output_passes():
    done = _python('import os\n'
                   'from handshake_ros.sim.pybullet_module import import_pybullet\n'
                   'p = import_pybullet()\n'
                   'os.write(2, b"after\\n")\n'
                   'print(p.getAPIVersion() > 0)')
    assert done.returncode == 0 and done.stdout.strip() == 'True'
    assert done.stderr == 'after\n'
