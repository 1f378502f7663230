"""Training of the hand predictor (paper Sec. IV-A): masked MSE with each sequence's own
final hand as label, Adam, batch 32, 200 epochs, seeded. The only run of torch besides
the benchmarks' reference: the result is a torch-free PredictorModel. torch is imported
when training runs, so the settings (`handshake train --help`) come without it."""
import copy
from dataclasses import dataclass
import math
import time

import numpy as np

from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.core.progress import progress_bar
from handshake_ros.learning.hand_predictor import (MAX_MOTION_FRAMES, PredictorConfig,
                                                   PredictorModel)


@dataclass(frozen=True)
class TrainingSettings:
    epochs: int = 200
    batch_size: int = 32
    learning_rate: float = 1e-3
    seed: int = 0
    #: Std of Gaussian noise (m) added to the joints of every training batch.
    input_noise: float = 0.01
    weight_decay: float = 0.0
    dropout: float = 0.0
    #: What the LSTM sees and gives (hand_predictor.PredictorConfig).
    features: str = 'arm_from_shoulder'
    residual: bool = True
    #: The hand's step as an input beside the posture: its mean step per frame over
    #: the last `motion_frames` frames (hand_predictor.PredictorConfig). Over 4 frames
    #: rather than 1, six training seeds gave 0.047-0.052 m instead of 0.051-0.059 m at
    #: 75 % observed on the real NuiSI partners, and no worse on the synthetic test
    #: people (0.033-0.036 m either way; tools/motion_frames_seeds.py).
    hand_motion: bool = True
    motion_frames: int = 4
    #: Each training sequence is scaled about the body frame's origin by a factor drawn
    #: from 1 +- this (uniform): people come in more sizes than a corpus has.
    scale_augmentation: float = 0.1
    #: Each training sequence's arm (elbow, wrist, hand and the label) is turned about
    #: the shoulder by a yaw and a pitch drawn from +- this (rad, uniform): people reach
    #: in more directions, and meet higher or lower, than a corpus has; and the residual
    #: head has to read the remaining displacement from the arm's motion, not recall a
    #: meeting point.
    direction_augmentation: float = 0.2

    def __post_init__(self):
        if self.epochs < 1 or self.batch_size < 1 or not self.learning_rate > 0:
            raise ValueError(f'epochs and batch size must be >= 1 and the learning rate > 0, '
                             f'got {self}')
        numbers = (self.learning_rate, self.input_noise, self.weight_decay, self.dropout,
                   self.scale_augmentation, self.direction_augmentation)
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(f'training settings must be finite numbers, got {self}')
        if self.input_noise < 0 or self.weight_decay < 0 or not 0 <= self.dropout < 1 \
                or not 0 <= self.scale_augmentation < 1 \
                or not 0 <= self.direction_augmentation <= 1:
            raise ValueError(f'input noise and weight decay must be >= 0, dropout and scale '
                             f'augmentation in [0, 1), got {self}')
        if not 1 <= self.motion_frames <= MAX_MOTION_FRAMES:
            raise ValueError(f'motion frames must be in [1, {MAX_MOTION_FRAMES}], got '
                             f'{self.motion_frames}')


@dataclass
class TrainingResult:
    model: PredictorModel   # weights of the epoch with the lowest validation loss
    train_loss: list       # per epoch, m^2
    validation_loss: list
    test_loss: list
    best_epoch: int        # 1-based
    seconds: float


def _tensors(sequences):
    import torch

    from handshake_ros.learning.predictor_network import pad_sequences

    inputs, mask = pad_sequences([s.joints.reshape(len(s.joints), -1) for s in sequences])
    labels = torch.from_numpy(np.array([s.label for s in sequences], dtype=np.float32))
    return inputs, mask, labels


_SHOULDER = UPPER['ShoulderRight']
_DISTAL = [UPPER[n] for n in ('ElbowRight', 'WristRight', 'HandRight')]


def turned_arms(inputs, labels, amount):
    """Batch (B, T, 45) and labels (B, 3) with each right arm turned about its shoulder
    (at the first frame) by a random yaw (about z) and pitch (about y) within +-amount."""
    import torch

    count = len(inputs)
    yaw, pitch = (amount * (2 * torch.rand(2, count) - 1)).unbind(0)
    cy, sy, cp, sp = torch.cos(yaw), torch.sin(yaw), torch.cos(pitch), torch.sin(pitch)
    zero, one = torch.zeros(count), torch.ones(count)
    turn_z = torch.stack([cy, -sy, zero, sy, cy, zero, zero, zero, one], 1).view(-1, 3, 3)
    turn_y = torch.stack([cp, zero, sp, zero, one, zero, -sp, zero, cp], 1).view(-1, 3, 3)
    rotation = (turn_z @ turn_y).to(inputs.dtype)                 # (B, 3, 3)
    joints = inputs.reshape(count, inputs.shape[1], -1, 3).clone()
    pivot = joints[:, :1, _SHOULDER:_SHOULDER + 1]                # (B, 1, 1, 3)
    distal = joints[:, :, _DISTAL] - pivot
    joints[:, :, _DISTAL] = torch.einsum('bij,btkj->btki', rotation, distal) + pivot
    turned = torch.einsum('bij,bj->bi', rotation, labels - pivot[:, 0, 0]) + pivot[:, 0, 0]
    return joints.reshape(inputs.shape), turned


def _loss(model, inputs, mask, labels):
    import torch

    from handshake_ros.learning.predictor_network import masked_mse

    with torch.no_grad():
        return float(masked_mse(model(inputs), labels, mask))


def train_predictor(train, validation, test, settings=TrainingSettings(), quiet=False):
    """Fit a HandPredictor on `train`, keep the epoch that does best on `validation`.

    The network overfits the training performers after a few tens of epochs, so the
    weights of the best validation epoch are kept (early stopping without stopping:
    all epochs run, so the curves show the whole story). `test` is only reported.
    """
    import torch

    from handshake_ros.learning.predictor_network import HandPredictor, masked_mse

    if not train or not validation:
        raise ValueError('need training and validation sequences')
    torch.manual_seed(settings.seed)
    rng = np.random.default_rng(settings.seed)
    model = HandPredictor(PredictorConfig(dropout=settings.dropout, features=settings.features,
                                          residual=settings.residual,
                                          hand_motion=settings.hand_motion,
                                          motion_frames=settings.motion_frames))
    model.set_normalisation([s.joints.reshape(len(s.joints), -1) for s in train],
                            np.concatenate([np.repeat(s.label[None], len(s.joints), axis=0)
                                            for s in train]))
    optimiser = torch.optim.Adam(model.parameters(), lr=settings.learning_rate,
                                 weight_decay=settings.weight_decay)
    inputs, mask, labels = _tensors(train)
    lengths = mask.sum(dim=1).long()
    validation_tensors = _tensors(validation)
    test_tensors = _tensors(test) if test else None
    train_curve, validation_curve, test_curve = [], [], []
    best_state, best_epoch = None, 0
    start = time.perf_counter()
    bar = progress_bar(range(settings.epochs), desc='hand predictor', unit='epoch',
                       quiet=quiet)
    for _ in bar:
        model.train()
        order = torch.from_numpy(rng.permutation(len(train)))
        for first in range(0, len(order), settings.batch_size):
            batch = order[first:first + settings.batch_size]
            steps = int(lengths[batch].max())
            optimiser.zero_grad()
            x, y = inputs[batch, :steps], labels[batch]
            if settings.direction_augmentation:
                x, y = turned_arms(x, y, settings.direction_augmentation)
            if settings.scale_augmentation:
                factor = 1 + settings.scale_augmentation * (2 * torch.rand(len(batch), 1) - 1)
                x, y = x * factor[:, :, None], y * factor
            if settings.input_noise:
                x = x + settings.input_noise * torch.randn(x.shape)
            loss = masked_mse(model(x), y, mask[batch, :steps])
            loss.backward()
            optimiser.step()
        model.eval()
        train_curve.append(_loss(model, inputs, mask, labels))
        validation_curve.append(_loss(model, *validation_tensors))
        test_curve.append(_loss(model, *test_tensors) if test_tensors else float('nan'))
        if validation_curve[-1] <= min(validation_curve):
            best_state = copy.deepcopy(model.state_dict())
            best_epoch = len(validation_curve)
        bar.set_postfix(train=f'{train_curve[-1]:.2e}', val=f'{validation_curve[-1]:.2e}',
                        test=f'{test_curve[-1]:.2e}')
    if best_state is None:
        raise ValueError('training diverged: the validation loss was never finite')
    model.load_state_dict(best_state)
    return TrainingResult(model=model.to_model(), train_loss=train_curve,
                          validation_loss=validation_curve, test_loss=test_curve,
                          best_epoch=best_epoch, seconds=time.perf_counter() - start)
