"""The handshake graph on ROS 2 Jazzy: one process per node (launch_scripts/README.md).

    ros2 launch handshake_ros handshake.launch.py bridge:=pepper robot:=pepper
    ros2 launch handshake_ros handshake.launch.py source:=replay replay_input:=REC recording:=OUT

Every node gets the `params` YAML first, then the launch arguments as overrides.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from handshake_ros.nodes.topics import GRAPH_TOPICS
from handshake_ros.runtimes.parameters_file import load_parameters_file, parameters_for

PACKAGE = 'handshake_ros'
#: The console script run for each choice of the `bridge` argument.
BRIDGE_EXECUTABLES = {
    'fake': 'fake_robot',
    'pepper': 'pepper_bridge',
    'elenoide': 'elenoide_bridge',
}
#: Node parameters the launch arguments set.
ROBOT_PARAMETER = 'robot'
REPLAY_INPUT_PARAMETER = 'input'
#: With source:=replay of one NTU file: the robot stands at the recording's responder
#: (skeleton_ingest computes the camera pose from the file, skeleton_replay leaves the
#: responder out), and the replay starts once the nodes downstream listen.
NTU_SUFFIX = '.skeleton'
RESPONDER_PARAMETERS = {'skeleton_replay': {'exclude_body_ids': 'responder'},
                        'skeleton_ingest': {'responder_recording': None}}   # the file
REPLAY_WAITS_FOR = {'wait_for_topics': '/handshake/skeleton:2,/handshake/prediction:1'}


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory(PACKAGE), 'config',
                                  'handshake.yaml')
    return LaunchDescription([
        DeclareLaunchArgument(
            'robot', default_value='pepper',
            description='Robot profile: a name in config/robots (pepper, elenoide, romeo, '
                        '...) or a path to a profile YAML. Set on every node; nodes that do '
                        'not declare it ignore it.'),
        DeclareLaunchArgument(
            'source', default_value='camera', choices=['camera', 'replay'],
            description='camera: skeletons from the RGB-D tracker (the camera topic of '
                        'skeleton_ingest in params); replay: skeleton_replay plays '
                        'replay_input.'),
        DeclareLaunchArgument(
            'replay_input', default_value='',
            description='Recording for skeleton_replay; required with source:=replay.'),
        DeclareLaunchArgument(
            'recording', default_value='',
            description='Empty: no recording. Else PATH: ros2 bag record -s mcap -o PATH '
                        'of the graph topics (PATH must not exist yet).'),
        DeclareLaunchArgument(
            'params', default_value=default_params,
            description='Node parameters (YAML with ros__parameters).'),
        DeclareLaunchArgument(
            'bridge', default_value='fake', choices=list(BRIDGE_EXECUTABLES),
            description='Which robot the arm commands drive: fake (pybullet), pepper '
                        '(naoqi_driver2) or elenoide.'),
        OpaqueFunction(function=graph),
    ])


def graph(context):
    """The processes for the given arguments.

    A function rather than conditions on substitutions so that an empty argument sets
    no parameter at all (the params file keeps its value) and mistakes fail early.
    """
    argument = {name: LaunchConfiguration(name).perform(context) for name in
                ('robot', 'source', 'replay_input', 'recording', 'params', 'bridge')}
    if not os.path.isfile(argument['params']):
        raise RuntimeError(f"params:={argument['params']} is not a file")
    robot, bridge = argument['robot'], argument['bridge']
    named_profile = os.sep not in robot and not robot.endswith(('.yaml', '.yml'))
    if bridge != 'fake' and named_profile and robot != bridge:
        # The default robot:=pepper would otherwise plan Pepper's arm for Elenoide.
        raise RuntimeError(f'bridge:={bridge} drives {bridge} but robot:={robot}; '
                           f'pass robot:={bridge} or the path of a {bridge} profile')
    common = {'params': argument['params'], 'overrides': {ROBOT_PARAMETER: robot}}
    ingest = dict(common['overrides'])
    actions = []
    if argument['source'] == 'replay':
        recording = argument['replay_input']
        if not recording:
            raise RuntimeError('source:=replay needs replay_input:=PATH (the recording to play)')
        replay = {REPLAY_INPUT_PARAMETER: recording, **REPLAY_WAITS_FOR, **common['overrides']}
        if recording.endswith(NTU_SUFFIX):
            replay.update(RESPONDER_PARAMETERS['skeleton_replay'])
            ingest.update({name: recording for name in RESPONDER_PARAMETERS['skeleton_ingest']})
        actions.append(_node(executable='skeleton_replay', params=argument['params'],
                             overrides=replay))
    actions += [
        _node(executable='skeleton_ingest', params=argument['params'], overrides=ingest),
        _node(executable='hand_predictor', **common),
        _node(executable='promp_conditioner', **common),
        _node(executable=BRIDGE_EXECUTABLES[bridge], **common),
    ]
    if argument['recording']:
        actions.append(ExecuteProcess(
            cmd=['ros2', 'bag', 'record', '-s', 'mcap', '-o', argument['recording'],
                 '--topics', *recorded_topics(argument['params'])],
            output='screen'))
    return actions


def recorded_topics(params):
    """What recording:= records: the camera topic the ingest reads (from the params
    file), /tf_static (its pose), and the graph's own topics: a recording replays as
    the input of `handshake replay` or `handshake dataset --bag`."""
    ingest = parameters_for('skeleton_ingest', load_parameters_file(params))
    camera = ingest.get('input_topic', '/skeleton/bodies')
    return [camera, '/tf_static', *(topic.name for topic in GRAPH_TOPICS)]


def _node(executable, params, overrides):
    """One node process; its name is the executable's, as the params file expects."""
    # value_type=str: launch_ros would otherwise read each value as YAML ('42' -> 42).
    typed = {name: ParameterValue(value, value_type=str) for name, value in overrides.items()}
    return Node(package=PACKAGE, executable=executable, name=executable, output='screen',
                parameters=[params, typed])
