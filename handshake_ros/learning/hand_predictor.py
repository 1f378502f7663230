"""The LSTM that predicts, at every frame, where the partner's right hand will end up.

Architecture of the paper (Sec. IV-A, after Vinayavekhin et al. 2017): 2 LSTM
layers, hidden size 64, a linear layer to 3-D at every step. Input: the partner's
15 upper-body joints in the partner's body frame fixed at the start of the episode;
output: the partner's final right-hand location in that frame. Input and output
normalisation live in the module's buffers, so one `state_dict` (loaded with
`weights_only=True`) carries everything the network needs.

Online use (`OnlineHandPredictor`) runs the same weights in numpy and carries the
hidden state, so a new frame costs one step; torch's per-call overhead for batch 1
is several times the arithmetic.
"""
from dataclasses import asdict, dataclass
import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

from handshake_ros.core.kinect_joints import UPPER_BODY_JOINTS

INPUT_SIZE = 3 * len(UPPER_BODY_JOINTS)
MODEL_FORMAT = 'handshake_hand_predictor'
MODEL_VERSION = 1


@dataclass(frozen=True)
class PredictorConfig:
    hidden: int = 64
    layers: int = 2
    input_size: int = INPUT_SIZE
    dropout: float = 0.0   # between LSTM layers, training only

    def __post_init__(self):
        if (self.hidden < 1 or self.layers < 1 or self.input_size != INPUT_SIZE
                or not 0 <= self.dropout < 1):
            raise ValueError(f'bad predictor config {self}')


class HandPredictor(nn.Module):
    """Sequence (B, T, 45) of body-frame joints -> (B, T, 3) final-hand predictions."""

    def __init__(self, config=PredictorConfig()):
        super().__init__()
        self.config = config
        self.lstm = nn.LSTM(config.input_size, config.hidden, config.layers, batch_first=True,
                            dropout=config.dropout if config.layers > 1 else 0.0)
        self.head = nn.Linear(config.hidden, 3)
        self.register_buffer('input_mean', torch.zeros(config.input_size))
        self.register_buffer('input_std', torch.ones(config.input_size))
        self.register_buffer('output_mean', torch.zeros(3))
        self.register_buffer('output_std', torch.ones(3))

    def set_normalisation(self, inputs, labels):
        """Per-feature statistics of the training inputs (N, 45) and labels (N, 3)."""
        with torch.no_grad():
            self.input_mean.copy_(torch.as_tensor(inputs.mean(axis=0)))
            self.input_std.copy_(torch.as_tensor(np.maximum(inputs.std(axis=0), 1e-3)))
            self.output_mean.copy_(torch.as_tensor(labels.mean(axis=0)))
            self.output_std.copy_(torch.as_tensor(np.maximum(labels.std(axis=0), 1e-3)))

    def forward(self, joints):
        hidden, _ = self.lstm((joints - self.input_mean) / self.input_std)
        return self.head(hidden) * self.output_std + self.output_mean


def masked_mse(prediction, label, mask):
    """Mean squared error (m^2) over the valid steps only; padding never counts."""
    error = ((prediction - label[:, None, :]) ** 2).sum(dim=-1)
    return (error * mask).sum() / mask.sum().clamp(min=1)


def pad_sequences(sequences):
    """Ragged (T_i, 45) arrays -> padded float32 tensor (B, T_max, 45) and mask (B, T_max)."""
    longest = max(len(s) for s in sequences)
    batch = np.zeros((len(sequences), longest, INPUT_SIZE), dtype=np.float32)
    mask = np.zeros((len(sequences), longest), dtype=np.float32)
    for i, s in enumerate(sequences):
        batch[i, :len(s)] = s
        mask[i, :len(s)] = 1.0
    return torch.from_numpy(batch), torch.from_numpy(mask)


def save_predictor(model, path):
    """Weights as a state_dict (`.pt`) and the config beside it (`.json`)."""
    path = Path(path)
    torch.save(model.state_dict(), path)
    meta = {'format': MODEL_FORMAT, 'version': MODEL_VERSION, 'config': asdict(model.config),
            'input': 'partner upper-body joints (order: %s) in the partner body frame, m'
                     % ', '.join(UPPER_BODY_JOINTS),
            'output': 'partner final right-hand position in the same frame, m'}
    path.with_suffix('.json').write_text(json.dumps(meta, indent=1) + '\n')


def load_predictor(path):
    """A HandPredictor in eval mode; never unpickles arbitrary objects."""
    path = Path(path)
    meta_path = path.with_suffix('.json')
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f'hand predictor {meta_path}: {error}') from error
    if (not isinstance(meta, dict) or meta.get('format') != MODEL_FORMAT
            or meta.get('version') != MODEL_VERSION):
        raise ValueError(f'{meta_path}: not a version {MODEL_VERSION} {MODEL_FORMAT} file')
    config = meta.get('config')
    fields = set(PredictorConfig.__dataclass_fields__)
    if not isinstance(config, dict) or not set(config) <= fields:
        raise ValueError(f'{meta_path}: config must be an object with keys among '
                         f'{sorted(fields)}, got {config!r}')
    model = HandPredictor(PredictorConfig(**config))
    try:
        state = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as error:  # torch raises many types for a corrupt or hostile file
        raise ValueError(f'hand predictor {path}: cannot read weights ({error})') from error
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor)
                                              for v in state.values()):
        raise ValueError(f'hand predictor {path}: not a state_dict of tensors')
    try:
        model.load_state_dict(state)
    except RuntimeError as error:
        raise ValueError(f'hand predictor {path}: weights do not fit the config: '
                         f'{error}') from error
    return model.eval()


class OnlineHandPredictor:
    """Frame-by-frame inference with the trained weights, carrying the LSTM state.

    Equal to the batch forward pass (to float32 rounding); `reset` at a new episode.
    """

    def __init__(self, model):
        state = {k: v.detach().cpu().double().numpy() for k, v in model.state_dict().items()}
        cfg = model.config
        self._layers = [(state[f'lstm.weight_ih_l{i}'], state[f'lstm.weight_hh_l{i}'],
                         state[f'lstm.bias_ih_l{i}'] + state[f'lstm.bias_hh_l{i}'])
                        for i in range(cfg.layers)]
        self._head_w, self._head_b = state['head.weight'], state['head.bias']
        self._in_mean, self._in_scale = state['input_mean'], 1.0 / state['input_std']
        self._out_mean, self._out_std = state['output_mean'], state['output_std']
        self._hidden = cfg.hidden
        self.reset()

    def reset(self):
        self._h = [np.zeros(self._hidden) for _ in self._layers]
        self._c = [np.zeros(self._hidden) for _ in self._layers]
        self.steps = 0

    def step(self, joints):
        """One frame of 15 body-frame joints (15, 3) or (45,) -> predicted final hand (3,)."""
        x = (np.asarray(joints, dtype=float).reshape(-1) - self._in_mean) * self._in_scale
        n = self._hidden
        for i, (w_ih, w_hh, bias) in enumerate(self._layers):
            gates = w_ih @ x + w_hh @ self._h[i] + bias
            sig = 1.0 / (1.0 + np.exp(-gates[:2 * n]))
            out = 1.0 / (1.0 + np.exp(-gates[3 * n:]))
            self._c[i] = sig[n:] * self._c[i] + sig[:n] * np.tanh(gates[2 * n:3 * n])
            self._h[i] = x = out * np.tanh(self._c[i])
        self.steps += 1
        return (self._head_w @ x + self._head_b) * self._out_std + self._out_mean
