"""Per message, what a node pays to send and take in each topic's message on ROS, two ways
(needs requirements-ros.txt):

    python tools/ros_message_cost.py --json results/ros_message_cost.json

- `classes`: through rclpy's message classes, as rclpy does by default: encode into an
  rclpy message then `serialize_message` (send); `deserialize_message` then decode (take).
- `bytes`: CDR bytes made and read by wire.cdr (rosbags; PoseArray as one numpy array),
  what the ros runtime sends and takes (raw subscriptions, bytes published).

The messages are those of the in-process graph on a synthetic handshake (one of each
topic, taken mid-reach). Both ways give the same bytes (test_wire_cdr). p50 in us over
--repeats calls, single-threaded, one process; no DDS.
"""
import argparse
from pathlib import Path
import sys
import tempfile

from rclpy.serialization import deserialize_message, serialize_message

from handshake_ros.benchmarks.pipeline import looped_graph, single_threaded, \
    synthetic_recordings
from handshake_ros.benchmarks.report import write_report
from handshake_ros.core.latency import time_call
from handshake_ros.robots.robot_profile import load_profile
from handshake_ros.wire.backend import RclpyBackend
from handshake_ros.wire.cdr import from_cdr, to_cdr
from handshake_ros.wire.converters import can_decode, decode, encode

#: Graph time (s) after which the messages are taken: the first reach is under way.
TAKE_AFTER_S = 3.0


def graph_messages(robot='pepper'):
    """{topic name: (topic, value)}: the first message of each decodable graph topic
    after TAKE_AFTER_S, the camera's included."""
    taken = {}
    with tempfile.TemporaryDirectory() as folder:
        recording = synthetic_recordings(Path(folder), 1)[0]
        graph = looped_graph(recording, load_profile(robot))
        try:
            def tap(topic, now, value):
                if now > TAKE_AFTER_S and can_decode(topic.domain_type, topic.ros_type):
                    taken.setdefault(topic.name, (topic, value))
            graph.add_tap(tap)
            graph.run_for(TAKE_AFTER_S + 1.0)
        finally:
            graph.close()
    return taken


def p50_us(call, repeats):
    return round(time_call(call, repeats, warmup=1)['p50_us'], 1)


def measure(repeats=2000, robot='pepper'):
    backend = RclpyBackend()
    rows = {}
    for name, (topic, value) in sorted(graph_messages(robot).items()):
        ros_type, domain = topic.ros_type, topic.domain_type
        cls = backend.message_class(ros_type)
        data = to_cdr(value, ros_type)
        rows[name] = {
            'ros_type': ros_type, 'bytes_long': len(data),
            'classes_send_us': p50_us(lambda: serialize_message(encode(value, ros_type,
                                                                       backend)), repeats),
            'classes_take_us': p50_us(lambda: decode(deserialize_message(data, cls),
                                                     ros_type, domain), repeats),
            'bytes_send_us': p50_us(lambda: to_cdr(value, ros_type), repeats),
            'bytes_take_us': p50_us(lambda: from_cdr(data, ros_type, domain), repeats),
        }
    return {'repeats': repeats, 'robot': robot, 'messages': rows}


def report_lines(result):
    lines = [f'per message, p50 us over {result["repeats"]} calls (send = value -> bytes, '
             f'take = bytes -> value):',
             f'  {"topic":30s} {"bytes":>6s} {"classes send":>13s} {"take":>7s} '
             f'{"bytes send":>11s} {"take":>7s}']
    for name, row in result['messages'].items():
        lines.append(f'  {name:30s} {row["bytes_long"]:6d} {row["classes_send_us"]:13.1f} '
                     f'{row["classes_take_us"]:7.1f} {row["bytes_send_us"]:11.1f} '
                     f'{row["bytes_take_us"]:7.1f}')
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=2000,
                        help='calls per figure (default: %(default)s)')
    parser.add_argument('--robot', default='pepper', help='robot profile (default: pepper)')
    parser.add_argument('--json', help='write the figures here (e.g. '
                                       'results/ros_message_cost.json)')
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error('--repeats must be >= 1')
    with single_threaded():
        result = measure(args.repeats, args.robot)
    print('\n'.join(report_lines(result)), file=sys.stderr)
    write_report(result, args.json)
    return 0


if __name__ == '__main__':
    sys.exit(main())
