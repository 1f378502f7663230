"""tools/ros_message_cost.py, the per-message cost on ROS the README reports, runs and
writes every decodable graph topic with both ways' figures (needs rclpy)."""
import json
from pathlib import Path
import subprocess
import sys

import pytest

pytest.importorskip('rclpy')

TOOL = Path(__file__).resolve().parents[1] / 'tools' / 'ros_message_cost.py'
TOPICS = {'/skeleton/bodies', '/handshake/skeleton', '/handshake/prediction',
          '/handshake/arm_command', '/joint_states'}


def test_the_tool_measures_every_graph_message_both_ways(tmp_path):
    out = tmp_path / 'cost.json'
    run = subprocess.run([sys.executable, str(TOOL), '--repeats', '3', '--json', str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    messages = json.loads(out.read_text())['messages']
    assert TOPICS <= set(messages)
    for name, row in messages.items():
        assert row['bytes_long'] > 4, name
        assert all(row[key] > 0 for key in ('classes_send_us', 'classes_take_us',
                                            'bytes_send_us', 'bytes_take_us')), name
    assert 'classes send' in run.stderr       # the table; stdout holds the JSON


def test_the_tool_refuses_a_bad_repeat_count():
    run = subprocess.run([sys.executable, str(TOOL), '--repeats', '0'],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and '--repeats' in run.stderr
