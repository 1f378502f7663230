"""The package must build with colcon and install with pip: check what both rely on."""
from pathlib import Path
import re
import subprocess
import xml.etree.ElementTree as ElementTree

ROOT = Path(__file__).resolve().parents[1]


def test_package_xml_is_format_3_ament_python_with_ros_dependencies():
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3' and root.findtext('name') == 'handshake_ros'
    assert root.find('export').findtext('build_type') == 'ament_python'
    depends = {e.text for e in root.iter('exec_depend')}
    for name in ('rclpy', 'geometry_msgs', 'sensor_msgs', 'trajectory_msgs',
                 'visualization_msgs', 'std_msgs', 'python3-numpy', 'python3-scipy',
                 'pinocchio'):
        assert name in depends
    assert (ROOT / 'resource' / 'handshake_ros').is_file()


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    text = (ROOT / 'setup.cfg').read_text()
    assert 'script_dir=$base/lib/handshake_ros' in text
    assert 'install_scripts=$base/lib/handshake_ros' in text


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / 'README.md').read_text().splitlines()
    commands = [line for line in readme
                if line.startswith('pip install torch==2.13.0') and 'pytest' in line]
    assert len(commands) == 1
    printed = subprocess.run(['bash', str(ROOT / '.ci' / 'run'), '--print-command'],
                             capture_output=True, text=True, check=True).stdout.strip()
    assert printed == commands[0]


def _imports_of(folder):
    pattern = re.compile(r'^\s*(?:from|import) (handshake_ros\.\w+)', re.MULTILINE)
    return {(path.name, module) for path in (ROOT / 'handshake_ros' / folder).glob('*.py')
            for module in pattern.findall(path.read_text())}


def test_nodes_hold_only_nodes_and_benchmarks_live_together():
    assert not [hit for hit in _imports_of('nodes')
                if hit[1] in ('handshake_ros.evaluation', 'handshake_ros.benchmarks')]
    strays = [path.relative_to(ROOT) for path in (ROOT / 'handshake_ros').rglob('*benchmark*.py')]
    assert strays == []
    assert {path.stem for path in (ROOT / 'handshake_ros' / 'benchmarks').glob('*.py')} >= {
        'promp', 'ik', 'lstm_step', 'onset_detection', 'pipeline'}
