"""Per-frame cost of the hand predictor: our numpy step against torch ways of doing it.

torch is imported only here, when the benchmark runs: the torch network is built from
the model's (numpy) weights."""
import itertools

import numpy as np

from handshake_ros.core.latency import time_call
from handshake_ros.learning.hand_predictor import (HAND, INPUT_SIZE, joint_features,
                                                   OnlineHandPredictor)

#: Frames of one interaction when re-running the whole history (the reach median).
HISTORY_FRAMES = 32


def benchmark_predictor(model, frames=10000, seed=0):
    """p50/p99 per frame of: numpy online step, torch step with carried state, and
    re-running torch over the whole history (the earlier public approach)."""
    import torch

    from handshake_ros.learning.predictor_network import HandPredictor

    network = HandPredictor.from_model(model)
    config = model.config
    inputs = np.random.default_rng(seed).normal(0.0, 0.3, (HISTORY_FRAMES * 8, INPUT_SIZE))
    frame = itertools.cycle(inputs)
    online = OnlineHandPredictor(model)

    def numpy_step(x):
        if online.steps == HISTORY_FRAMES:
            online.reset()
        online.step(x)

    state = {'hc': None, 'n': 0, 'hand': None}

    def torch_step(x):
        if state['n'] == HISTORY_FRAMES:
            state['hc'], state['n'], state['hand'] = None, 0, None
        with torch.no_grad():
            joints = torch.as_tensor(x, dtype=torch.float32).view(1, 1, -1, 3)
            features = joint_features(joints, config.features)
            if config.hand_motion:   # the hand's step since the frame before, as trained
                hand = joints[..., HAND, :]
                step = hand - state['hand'] if state['hand'] is not None else hand * 0
                features = torch.cat([features, step], dim=-1)
                state['hand'] = hand
            z = (features - network.input_mean) / network.input_std
            h, state['hc'] = network.lstm(z, state['hc'])
            out = network.head(h) * network.output_std + network.output_mean
            if config.residual:
                out = out + joints[..., HAND, :]
        state['n'] += 1

    history = []

    def rerun_history(x):
        if len(history) == HISTORY_FRAMES:
            history.clear()
        history.append(x)
        with torch.no_grad():
            network(torch.as_tensor(np.array(history), dtype=torch.float32)[None])

    return {name: time_call(lambda: step(next(frame)), frames, warmup=200)
            for name, step in (('lstm_step_numpy', numpy_step), ('lstm_step_torch', torch_step),
                               ('lstm_rerun_history_torch', rerun_history))}
