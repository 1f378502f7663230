"""The hand predictor as a torch network: what training fits, and the torch LSTM the
benchmarks compare against. Nothing at run time imports this module (and so torch): a
trained network becomes a `PredictorModel` (numpy weights, `to_model`) before it is
saved or used.

`python -m handshake_ros.learning.predictor_network MODEL.pt` converts a torch
checkpoint of earlier versions into MODEL.npz (the same weights) beside it.
"""
from pathlib import Path
import sys

import numpy as np
import torch
from torch import nn

from handshake_ros.learning.hand_predictor import (HAND, hand_steps, INPUT_SIZE,
                                                   joint_features, load_predictor,
                                                   PredictorConfig, PredictorModel,
                                                   save_predictor, sequence_features)


class HandPredictor(nn.Module):
    """Sequence (B, T, 45) of body-frame joints -> (B, T, 3) final-hand predictions."""

    def __init__(self, config=PredictorConfig()):
        super().__init__()
        self.config = config
        self.lstm = nn.LSTM(config.feature_size, config.hidden, config.layers,
                            batch_first=True,
                            dropout=config.dropout if config.layers > 1 else 0.0)
        self.head = nn.Linear(config.hidden, 3)
        self.register_buffer('input_mean', torch.zeros(config.feature_size))
        self.register_buffer('input_std', torch.ones(config.feature_size))
        self.register_buffer('output_mean', torch.zeros(3))
        self.register_buffer('output_std', torch.ones(3))

    @classmethod
    def from_model(cls, model):
        """The network with a PredictorModel's weights, in eval mode."""
        network = cls(model.config)
        network.load_state_dict({name: torch.from_numpy(np.array(value, dtype=np.float32))
                                 for name, value in model.weights.items()})
        return network.eval()

    def to_model(self):
        """The weights as they are now, as a torch-free PredictorModel."""
        return PredictorModel(self.config, {name: value.detach().cpu().numpy().copy()
                                            for name, value in self.state_dict().items()})

    def set_normalisation(self, joints, labels):
        """Statistics of the training frames: joints (N, 45), or a list of sequences
        (T_i, 45) (needed for the hand's steps), and each frame's label (N, 3), the
        final hand of its sequence."""
        sequences = [joints] if not isinstance(joints, (list, tuple)) else joints
        sequences = [np.asarray(j, dtype=float).reshape(len(j), -1, 3) for j in sequences]
        inputs = np.concatenate([sequence_features(j, self.config) for j in sequences])
        frames = np.concatenate(sequences)
        outputs = np.asarray(labels, dtype=float)
        if self.config.residual:
            outputs = outputs - frames[:, HAND]
        with torch.no_grad():
            self.input_mean.copy_(torch.as_tensor(inputs.mean(axis=0)))
            self.input_std.copy_(torch.as_tensor(np.maximum(inputs.std(axis=0), 1e-3)))
            self.output_mean.copy_(torch.as_tensor(outputs.mean(axis=0)))
            self.output_std.copy_(torch.as_tensor(np.maximum(outputs.std(axis=0), 1e-3)))

    def forward(self, joints):
        joints = joints.reshape(*joints.shape[:-1], -1, 3)
        features = joint_features(joints, self.config.features)
        if self.config.hand_motion:
            features = torch.cat([features, hand_steps(joints, self.config.motion_frames)], dim=-1)
        hidden, _ = self.lstm((features - self.input_mean) / self.input_std)
        out = self.head(hidden) * self.output_std + self.output_mean
        return out + joints[..., HAND, :] if self.config.residual else out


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


def read_checkpoint(path):
    """The arrays of a torch state_dict file (`.pt`), by name; never unpickles objects."""
    try:
        state = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as error:  # torch raises many types for a corrupt or hostile file
        raise ValueError(f'hand predictor {path}: cannot read weights ({error})') from error
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor)
                                              for v in state.values()):
        raise ValueError(f'hand predictor {path}: not a state_dict of tensors')
    return {str(name): value.detach().cpu().numpy() for name, value in state.items()}


def convert_checkpoint(path):
    """Write the model of a torch checkpoint STEM.pt as STEM.npz (and STEM.json) beside
    it, the same weights; returns the .npz path."""
    path = Path(path)
    target = path.with_suffix('.npz')
    if target.exists():
        raise ValueError(f'{target} already exists')
    save_predictor(load_predictor(path), target)
    return target


def main(argv=None):
    paths = sys.argv[1:] if argv is None else argv
    if not paths:
        print('usage: python -m handshake_ros.learning.predictor_network MODEL.pt ...',
              file=sys.stderr)
        return 2
    for path in paths:
        try:
            print(f'wrote {convert_checkpoint(path)}')
        except ValueError as error:
            print(f'error: {error}', file=sys.stderr)
            return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
