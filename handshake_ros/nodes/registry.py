"""Every node of the graph by name: the console scripts, launch files and the in-process
runtime find node classes here. Imported lazily so a node's heavy imports (pybullet,
Pinocchio) load only where it runs."""
from importlib import import_module

NODE_CLASSES = {
    'skeleton_ingest': 'handshake_ros.nodes.skeleton_ingest:SkeletonIngest',
    'hand_predictor': 'handshake_ros.nodes.hand_predictor_node:HandPredictorNode',
    'promp_conditioner': 'handshake_ros.nodes.promp_conditioner:PrompConditioner',
    'pepper_bridge': 'handshake_ros.nodes.pepper_bridge:PepperBridge',
    'elenoide_bridge': 'handshake_ros.nodes.elenoide_bridge:ElenoideBridge',
    'fake_robot': 'handshake_ros.nodes.fake_robot_node:FakeRobotNode',
    'skeleton_replay': 'handshake_ros.nodes.skeleton_replay:SkeletonReplay',
}


def node_class(name):
    """The node class registered under `name`."""
    try:
        module_name, class_name = NODE_CLASSES[name].split(':')
    except KeyError:
        raise ValueError(f'unknown node {name!r}; known: {", ".join(NODE_CLASSES)}') from None
    return getattr(import_module(module_name), class_name)
