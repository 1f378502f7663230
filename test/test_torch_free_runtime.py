"""The run time without torch: a robot's computer installs handshake_ros without it.

In a fresh interpreter where importing torch fails (as it does where it is not
installed), the shipped model loads and predicts, the hand_predictor node runs in the
in-process graph, `handshake replay` and a short `handshake evaluate` run, and torch
is never imported; a torch checkpoint of before is refused in one line saying what to
do."""
import json
import subprocess
import sys
import textwrap

import torch

from handshake_ros.learning.predictor_network import HandPredictor
from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE

RUN_WITHOUT_TORCH = textwrap.dedent('''
    import json
    from pathlib import Path
    import sys


    class NoTorch:
        """Import torch as if it were not installed."""

        def find_spec(self, name, path=None, target=None):
            if name == 'torch' or name.startswith('torch.'):
                raise ModuleNotFoundError(f'No module named {name!r}', name=name)


    sys.meta_path.insert(0, NoTorch())
    recording, work = sys.argv[1:]
    import numpy as np

    from handshake_ros.core.messages import Skeleton
    from handshake_ros.dataset.build import build_dataset, skeleton_files
    from handshake_ros.dataset.episode_store import save_episodes
    from handshake_ros.dataset.extraction import ExtractionSettings
    from handshake_ros.learning.hand_predictor import load_predictor, OnlineHandPredictor
    from handshake_ros.nodes import topics
    from handshake_ros.runtimes.inprocess import InProcessGraph
    from handshake_ros.share_files import default_model_dir, PREDICTOR_FILE

    found = {}
    try:
        import torch  # noqa: F401
    except ImportError:
        found['blocked'] = True
    model = load_predictor(default_model_dir() / PREDICTOR_FILE)
    online = OnlineHandPredictor(model)
    reach = np.random.default_rng(0).normal(0.0, 0.3, (10, 15, 3))
    found['online'] = bool(np.isfinite([online.step(frame) for frame in reach]).all())
    found['batch'] = bool(np.isfinite(model.predict(reach[None])).all())

    with InProcessGraph() as graph:
        graph.add_node('hand_predictor')
        predictions = []
        graph.subscribe('probe', topics.PREDICTION, predictions.append)
        for k, frame in enumerate(reach):
            graph.publish(topics.SKELETON, Skeleton(k / 30, 'base_link', frame + [1, 0, 0]),
                          'test')
            graph.run_until(graph.now)
        found['node_predictions'] = len(predictions)

    from handshake_ros.cli.main import main

    assert main(['replay', '--input', recording, '--json', f'{work}/replay.json']) == 0
    found['replay'] = json.load(open(f'{work}/replay.json'))[0]['final_error_m']
    settings = ExtractionSettings()
    episodes, _ = build_dataset(skeleton_files(Path(recording).parent), settings)
    save_episodes(f'{work}/episodes.npz', episodes, settings.fps, settings.as_dict())
    assert main(['evaluate', '--data', f'{work}/episodes.npz', '--all-episodes',
                 '--episodes', '1', '--robot', 'pepper', '--methods', 'promp_lstm', '--out',
                 f'{work}/evaluation', '--quiet']) == 0
    found['evaluate'] = sorted(json.load(open(f'{work}/evaluation/evaluation.json')))
    try:
        load_predictor(f'{work}/old.pt')
    except ValueError as error:
        found['old_checkpoint'] = str(error)
    found['torch_imported'] = sorted(m for m in sys.modules if m.split('.')[0] == 'torch')
    print(json.dumps(found))
''')


def test_nodes_replay_and_evaluate_run_without_torch(recording, tmp_path):
    # A checkpoint of before, which only torch can read.
    model = HandPredictor()
    torch.save(model.state_dict(), tmp_path / 'old.pt')
    (tmp_path / 'old.json').write_text(
        (default_model_dir() / PREDICTOR_FILE).with_suffix('.json').read_text())
    run = subprocess.run([sys.executable, '-c', RUN_WITHOUT_TORCH, str(recording),
                          str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    found = json.loads(run.stdout.strip().splitlines()[-1])
    assert found['blocked'] and found['online'] and found['batch']
    assert found['node_predictions'] == 10
    assert found['replay'] < 0.1
    assert 'robots' in found['evaluate']
    error = found['old_checkpoint']
    assert '\n' not in error and str(tmp_path / 'old.pt') in error
    assert 'torch is not installed' in error and 'predictor_network' in error
    assert found['torch_imported'] == []
