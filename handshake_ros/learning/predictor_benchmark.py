"""Per-frame cost of the hand predictor: our numpy step against torch ways of doing it."""
import time

import numpy as np
import torch

from handshake_ros.learning.hand_predictor import INPUT_SIZE, OnlineHandPredictor

#: Frames of one interaction when re-running the whole history (the reach median).
HISTORY_FRAMES = 32


def percentiles_us(samples_ns):
    samples = np.asarray(samples_ns, dtype=float) / 1e3
    return {'p50_us': round(float(np.percentile(samples, 50)), 2),
            'p99_us': round(float(np.percentile(samples, 99)), 2)}


def _timed(call, inputs, warmup=200):
    for x in inputs[:warmup]:
        call(x)
    out = np.empty(len(inputs), dtype=np.int64)
    for i, x in enumerate(inputs):
        start = time.perf_counter_ns()
        call(x)
        out[i] = time.perf_counter_ns() - start
    return out


def benchmark_predictor(model, frames=10000, seed=0):
    """p50/p99 per frame of: numpy online step, torch step with carried state, and
    re-running torch over the whole history (the earlier public approach)."""
    model = model.eval()
    inputs = np.random.default_rng(seed).normal(0.0, 0.3, (frames, INPUT_SIZE))
    online = OnlineHandPredictor(model)

    def numpy_step(x):
        if online.steps == HISTORY_FRAMES:
            online.reset()
        online.step(x)

    state = {'hc': None, 'n': 0}

    def torch_step(x):
        if state['n'] == HISTORY_FRAMES:
            state['hc'], state['n'] = None, 0
        with torch.no_grad():
            z = (torch.as_tensor(x, dtype=torch.float32).view(1, 1, -1) - model.input_mean) \
                / model.input_std
            h, state['hc'] = model.lstm(z, state['hc'])
            model.head(h)
        state['n'] += 1

    history = []

    def rerun_history(x):
        if len(history) == HISTORY_FRAMES:
            history.clear()
        history.append(x)
        with torch.no_grad():
            model(torch.as_tensor(np.array(history), dtype=torch.float32)[None])

    return {
        'lstm_step_numpy': percentiles_us(_timed(numpy_step, inputs)),
        'lstm_step_torch': percentiles_us(_timed(torch_step, inputs)),
        'lstm_rerun_history_torch': percentiles_us(_timed(rerun_history, inputs)),
    }
