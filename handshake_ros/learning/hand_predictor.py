"""The LSTM that predicts, at every frame, where the partner's right hand will end up.

Architecture of the paper (Sec. IV-A, after Vinayavekhin et al. 2017): 2 LSTM
layers, hidden size 64, a linear layer to 3-D at every step. The network is given the
partner's 15 upper-body joints in the partner's body frame fixed at the start of the
episode and gives the partner's final right-hand location in that frame.

Two choices go past the paper (`PredictorConfig`), because a model learnt from one
population and one tracker has to work on others:

* `features='arm_from_shoulder'`: the LSTM sees only the right elbow, wrist and hand
  relative to the right shoulder. The reach is in the arm; the rest of the skeleton
  is where trackers disagree most (Kinect's spine and hips, a Nuitrack torso, a
  motion-capture marker set, an arm-only recording), and where the shoulder itself
  is depends on how far a person leans in (real responders' shoulders came 12 cm
  forward of their collar, synthetic ones stayed put), which says little about how
  far the hand still has to go. `'right_arm'` adds the shoulder, relative to
  SpineShoulder; `'upper_body'` is the paper's input (all 15 joints as they are).
* `residual=True`: the head gives the hand's remaining displacement, added to the
  hand now. Late in a reach the answer is then "about here", whatever the people the
  model was trained on; the network only has to learn how far a moving hand still goes.
* `hand_motion=True`, `motion_frames=4`: the LSTM is also given the hand's mean step per
  frame over the last 4 frames (133 ms). How far a hand still goes is in how fast it
  moves; a one-frame step is mostly tracker jitter late in a reach (the synthetic
  Kinect's is 2 cm a frame, a Nuitrack's 1 cm, the hand's own motion at 75 % of a reach
  about 1.4 cm), and a model trained on one tracker's jitter reads another's wrongly.

The model (`PredictorModel`) is its config and its weights, numpy arrays named as in
the torch network's state_dict (`predictor_network`, which only training and the
benchmarks' torch reference import): input and output normalisation included, so one
`.npz` (read with `allow_pickle=False`) beside one `.json` carries everything. The run
time never imports torch: a robot's computer need not carry a 700 MB framework for a
2 x 64 LSTM. A torch checkpoint (`.pt`) of before is still read where torch is installed.

Online use (`OnlineHandPredictor`) carries the hidden state, so a new frame costs one
step; torch's per-call overhead for batch 1 is several times the arithmetic.
"""
from collections import deque
from dataclasses import asdict, dataclass
import json
from pathlib import Path

import numpy as np

from handshake_ros.core.atomic_files import staged_files
from handshake_ros.core.kinect_joints import UPPER, UPPER_BODY_JOINTS

INPUT_SIZE = 3 * len(UPPER_BODY_JOINTS)
MODEL_FORMAT = 'handshake_hand_predictor'
MODEL_VERSION = 3
#: Version 1 files predate `features` and `residual`: they are the paper's model.
VERSION_1_CONFIG = {'features': 'upper_body', 'residual': False}
#: Version 2 files predate `motion_frames`: their hand motion is the one-frame step.
VERSION_2_CONFIG = {'motion_frames': 1}
HAND = UPPER['HandRight']
ARM_JOINTS = ('ShoulderRight', 'ElbowRight', 'WristRight', 'HandRight')
#: Which joints the LSTM sees, and relative to which joint (None: as they are).
FEATURES = {
    'upper_body': (tuple(range(len(UPPER_BODY_JOINTS))), None),
    'right_arm': (tuple(UPPER[name] for name in ARM_JOINTS), UPPER['SpineShoulder']),
    'arm_from_shoulder': (tuple(UPPER[name] for name in ARM_JOINTS[1:]),
                          UPPER['ShoulderRight']),
}


#: Far above the paper's 64 x 2; at the bounds the LSTM holds 8 M weights (34 MB), so a
#: hostile hand_predictor.json cannot make us allocate gigabytes.
MAX_HIDDEN = 512
MAX_LAYERS = 4
#: One second at 30 fps: a longer mean step says nothing about the motion of now.
MAX_MOTION_FRAMES = 30


def _is_integer(value):
    return isinstance(value, int) and not isinstance(value, bool)


@dataclass(frozen=True)
class PredictorConfig:
    hidden: int = 64
    layers: int = 2
    input_size: int = INPUT_SIZE   # the 15 joints the model is given, whatever it uses
    dropout: float = 0.0   # between LSTM layers, training only
    features: str = 'arm_from_shoulder'
    residual: bool = True
    hand_motion: bool = False
    #: The hand motion is the mean step per frame over this many frames.
    motion_frames: int = 1

    def __post_init__(self):
        """One line naming the first bad field: a model file's config comes here first."""
        for name, high in (('hidden', MAX_HIDDEN), ('layers', MAX_LAYERS)):
            value = getattr(self, name)
            if not _is_integer(value) or not 1 <= value <= high:
                raise ValueError(f'{name} must be an integer in [1, {high}], got {value!r}')
        if not _is_integer(self.input_size) or self.input_size != INPUT_SIZE:
            raise ValueError(f'input_size must be {INPUT_SIZE}, got {self.input_size!r}')
        if (not isinstance(self.dropout, (int, float)) or isinstance(self.dropout, bool)
                or not 0 <= self.dropout < 1):
            raise ValueError(f'dropout must be a number in [0, 1), got {self.dropout!r}')
        if not isinstance(self.features, str) or self.features not in FEATURES:
            raise ValueError(f'features must be one of {sorted(FEATURES)}, got '
                             f'{self.features!r}')
        for name in ('residual', 'hand_motion'):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f'{name} must be true or false, got {getattr(self, name)!r}')
        if not _is_integer(self.motion_frames) or \
                not 1 <= self.motion_frames <= MAX_MOTION_FRAMES:
            raise ValueError(f'motion_frames must be an integer in [1, {MAX_MOTION_FRAMES}], '
                             f'got {self.motion_frames!r}')

    @property
    def feature_size(self):
        return 3 * len(FEATURES[self.features][0]) + (3 if self.hand_motion else 0)


def joint_features(joints, features):
    """(..., 15, 3) body-frame joints -> (..., F) the posture the LSTM sees (numpy or
    torch)."""
    indices, origin = FEATURES[features]
    chosen = joints[..., list(indices), :]
    if origin is not None:
        chosen = chosen - joints[..., origin:origin + 1, :]
    return chosen.reshape(*chosen.shape[:-2], -1)


def hand_steps(joints, frames=1):
    """(..., T, 15, 3) -> (..., T, 3): the hand's mean step per frame (m) over the last
    `frames` frames, or over those there are; zero at the first frame (numpy or torch)."""
    hand = joints[..., HAND, :]
    count = hand.shape[-2]
    earlier = [max(t - frames, 0) for t in range(count)]
    spans = [[float(min(max(t, 1), frames))] for t in range(count)]
    steps = hand - hand[..., earlier, :]
    return steps / (np.asarray(spans) if isinstance(steps, np.ndarray)
                    else steps.new_tensor(spans))


class HandMotion:
    """`hand_steps` one frame at a time: the hand's mean step per frame period since the
    hand `frames` frames ago, the periods counted as told (more than one after a lost
    frame). `reset` at a new episode."""

    def __init__(self, frames=1):
        self._recent = deque(maxlen=int(frames))   # (hand, periods since the one before)

    def reset(self):
        self._recent.clear()

    def step(self, hand, elapsed_frames=1.0):
        hand = np.array(hand, dtype=float)
        periods = max(float(elapsed_frames), 1e-3)
        if self._recent:
            since = periods + sum(p for _, p in list(self._recent)[1:])
            step = (hand - self._recent[0][0]) / since
        else:
            step = np.zeros(3)
        self._recent.append((hand, periods))
        return step


def sequence_features(joints, config):
    """(..., T, 15, 3) body-frame joints -> (..., T, F) everything the LSTM sees."""
    posture = joint_features(joints, config.features)
    if not config.hand_motion:
        return posture
    return np.concatenate([posture, hand_steps(joints, config.motion_frames)], axis=-1)


def frame_features(joints, motion, config, elapsed_frames=1.0):
    """What the LSTM sees of one frame (15, 3), `elapsed_frames` frame periods after the
    one before; `motion` is the episode's HandMotion (stepped here)."""
    posture = joint_features(joints, config.features)
    if not config.hand_motion:
        return posture
    return np.concatenate([posture, motion.step(joints[HAND], elapsed_frames)])


def weight_shapes(config):
    """Name -> shape of every array of a model: the torch network's state_dict (gates in
    torch's order input, forget, cell, output), normalisation included."""
    gates, features = 4 * config.hidden, config.feature_size
    shapes = {'input_mean': (features,), 'input_std': (features,),
              'output_mean': (3,), 'output_std': (3,)}
    for layer in range(config.layers):
        shapes[f'lstm.weight_ih_l{layer}'] = (gates, features if layer == 0 else config.hidden)
        shapes[f'lstm.weight_hh_l{layer}'] = (gates, config.hidden)
        shapes[f'lstm.bias_ih_l{layer}'] = (gates,)
        shapes[f'lstm.bias_hh_l{layer}'] = (gates,)
    shapes['head.weight'] = (3, config.hidden)
    shapes['head.bias'] = (3,)
    return shapes


def _sigmoid(x):
    """The logistic function through tanh: no overflow for any float."""
    return 0.5 + 0.5 * np.tanh(0.5 * x)


@dataclass(frozen=True, eq=False)
class PredictorModel:
    """A trained hand predictor without torch: its config and its weights (arrays named
    and shaped as `weight_shapes` says, kept as stored; computed in float64)."""
    config: PredictorConfig
    weights: dict

    def predict(self, joints):
        """Sequences (B, T, 45) or (B, T, 15, 3) -> (B, T, 3) final-hand predictions at
        every step: the torch network's forward pass, in numpy."""
        joints = np.asarray(joints, dtype=float)
        joints = joints.reshape(*joints.shape[:2], -1, 3)
        w = {name: np.asarray(value, dtype=float) for name, value in self.weights.items()}
        x = (sequence_features(joints, self.config) - w['input_mean']) / w['input_std']
        n = self.config.hidden
        for layer in range(self.config.layers):
            projected = (x @ w[f'lstm.weight_ih_l{layer}'].T + w[f'lstm.bias_ih_l{layer}']
                         + w[f'lstm.bias_hh_l{layer}'])
            recurrent = w[f'lstm.weight_hh_l{layer}'].T
            h = np.zeros((len(x), n))
            c = np.zeros((len(x), n))
            x = np.empty((*projected.shape[:2], n))
            for t in range(projected.shape[1]):
                gates = projected[:, t] + h @ recurrent
                c = (_sigmoid(gates[:, n:2 * n]) * c
                     + _sigmoid(gates[:, :n]) * np.tanh(gates[:, 2 * n:3 * n]))
                h = x[:, t] = _sigmoid(gates[:, 3 * n:]) * np.tanh(c)
        out = (x @ w['head.weight'].T + w['head.bias']) * w['output_std'] + w['output_mean']
        return out + joints[..., HAND, :] if self.config.residual else out


def _model_description(config):
    return {'input': 'partner upper-body joints (order: {}) in the partner body frame, m; '
                     'the LSTM sees the {} features'.format(', '.join(UPPER_BODY_JOINTS),
                                                            config.features),
            'output': 'partner final right-hand position in the same frame, m' + (
                ' (the hand now plus its predicted remaining displacement)'
                if config.residual else '')}


def save_predictor(model, path):
    """Weights as an `.npz` of plain arrays at `path`, the config beside it (`.json`);
    both appear at once or not at all (the files there before stay until then)."""
    path = Path(path)
    if path.suffix != '.npz':
        raise ValueError(f'hand predictor {path}: the weights are saved as .npz')
    meta = {'format': MODEL_FORMAT, 'version': MODEL_VERSION, 'config': asdict(model.config),
            **_model_description(model.config)}
    with staged_files(path, path.with_suffix('.json')) as (weights, config):
        with open(weights, 'wb') as stream:
            np.savez(stream, **{name: np.asarray(value) for name, value
                                in model.weights.items()})
        config.write_text(json.dumps(meta, indent=1) + '\n')


def load_predictor(path):
    """The model whose files are named by `path` (any suffix): the config STEM.json and
    the weights STEM.npz, or, when there is no .npz, a torch checkpoint STEM.pt of
    earlier versions (read with torch, which must then be installed). Never unpickles
    anything; refuses, in one line naming the file, weights that do not fit the config
    or that compute NaN."""
    path = Path(path)
    config = _read_config(path.with_suffix('.json'))
    arrays, legacy = path.with_suffix('.npz'), path.with_suffix('.pt')
    if arrays.is_file() or not legacy.is_file():
        source, weights = arrays, _read_arrays(arrays, config)
    else:
        source, weights = legacy, _read_checkpoint(legacy)
    model = PredictorModel(config, _fitting(weights, config, source))
    _check_computes(model, source)
    return model


def _read_config(meta_path):
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f'hand predictor {meta_path}: {error}') from error
    if (not isinstance(meta, dict) or meta.get('format') != MODEL_FORMAT
            or meta.get('version') not in (1, 2, MODEL_VERSION)):
        raise ValueError(f'{meta_path}: not a version 1 to {MODEL_VERSION} {MODEL_FORMAT} '
                         f'file')
    config = meta.get('config')
    fields = set(PredictorConfig.__dataclass_fields__)
    if not isinstance(config, dict) or not set(config) <= fields:
        raise ValueError(f'{meta_path}: config must be an object with keys among '
                         f'{sorted(fields)}, got {config!r}')
    if meta['version'] == 1:
        config = {**config, **VERSION_1_CONFIG}
    if meta['version'] <= 2:
        config = {**config, **VERSION_2_CONFIG}
    try:
        return PredictorConfig(**config)
    except (TypeError, ValueError) as error:
        raise ValueError(f'{meta_path}: {error}') from error


#: Bytes an .npy member may take beyond its float64 data (its header is at most 64 kB).
_NPY_HEADER_BYTES = 65536 + 16


def _read_arrays(path, config):
    """The arrays of an .npz, each checked for size before it is read: a hostile file
    cannot make us decompress gigabytes."""
    shapes = weight_shapes(config)
    try:
        archive = np.load(path, allow_pickle=False)
    except Exception as error:  # numpy and zipfile raise many types for a corrupt file
        raise ValueError(f'hand predictor {path}: cannot read weights ({error})') from error
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ValueError(f'hand predictor {path}: cannot read weights (not an .npz archive)')
    with archive:
        _check_names(set(archive.files), shapes, path)
        for name, shape in shapes.items():
            size = archive.zip.getinfo(f'{name}.npy').file_size
            if size > 8 * int(np.prod(shape)) + _NPY_HEADER_BYTES:
                raise ValueError(f'hand predictor {path}: weights do not fit the config: '
                                 f'{name} takes {size} bytes, more than shape {shape} can')
        try:
            return {name: archive[name] for name in shapes}
        except Exception as error:  # object arrays, truncated members, bad headers
            raise ValueError(f'hand predictor {path}: cannot read weights '
                             f'({error})') from error


def _read_checkpoint(path):
    try:
        from handshake_ros.learning.predictor_network import read_checkpoint
    except ImportError as error:
        raise ValueError(f'hand predictor {path} is a torch checkpoint and torch is not '
                         f'installed ({error}): install torch, or convert it once where '
                         f'torch is: python -m handshake_ros.learning.predictor_network '
                         f'{path}') from error
    return read_checkpoint(path)


def _check_names(names, shapes, path):
    missing, unexpected = sorted(set(shapes) - names), sorted(names - set(shapes))
    if missing or unexpected:
        raise ValueError(f'hand predictor {path}: weights do not fit the config: missing '
                         f'{missing}, unexpected {unexpected}')


def _fitting(weights, config, path):
    """`weights` if they are the config's arrays, real floats of the right shapes."""
    shapes = weight_shapes(config)
    _check_names(set(weights), shapes, path)
    for name, shape in shapes.items():
        value = weights[name]
        if not isinstance(value, np.ndarray) or value.dtype.kind != 'f':
            raise ValueError(f'hand predictor {path}: {name} must be an array of floats, '
                             f'got {getattr(value, "dtype", type(value).__name__)}')
        if value.shape != shape:
            raise ValueError(f'hand predictor {path}: weights do not fit the config: {name} '
                             f'has shape {value.shape}, the config needs {shape}')
    return {name: weights[name] for name in shapes}


def _check_computes(model, path):
    """Refuse a model that loads but computes NaN (NaN weights, a zero std): it would
    publish NaN on every frame instead of failing here, naming its file."""
    for name, value in model.weights.items():
        if not np.isfinite(value).all():
            raise ValueError(f'hand predictor {path}: {name} is not finite')
    for name in ('input_std', 'output_std'):
        if not (model.weights[name] > 0).all():
            raise ValueError(f'hand predictor {path}: {name} must be > 0, its smallest '
                             f'value is {float(model.weights[name].min())}')
    standing = np.random.default_rng(0).normal(0.0, 0.3, (1, 5, INPUT_SIZE))
    for what, joints in (('a zero input', np.zeros((1, 5, INPUT_SIZE))),
                         ('a random posture', standing)):
        with np.errstate(over='ignore', invalid='ignore'):
            online = OnlineHandPredictor(model)    # the run time's own arithmetic too
            out = np.concatenate([model.predict(joints).ravel(),
                                  *(online.step(frame) for frame in joints[0])])
        if not np.isfinite(out).all():
            raise ValueError(f'hand predictor {path}: computes non-finite predictions on '
                             f'{what}')


class OnlineHandPredictor:
    """Frame-by-frame inference with the trained weights, carrying the LSTM state.

    Equal to the batch forward pass and to the torch network to float32 rounding (a
    few 1e-7 m); `reset` at a new episode. Built for the per-frame cost, which is
    numpy's per-call overhead and memory traffic far more than the arithmetic, so a
    step makes few calls, each on a buffer made once:

    * one vector holds the frame's joints, the hand's step, and every layer's state,
      each state after a 1: [joints, step, 1, h_0, 1, h_1, ...]. Layer i reads its
      [input, 1, state] as one slice, and its new state, written in place, is the next
      layer's input;
    * so one matrix product per layer gives all four gates, bias included; the
      features (joints relative to their origin) and the input normalisation are
      linear, and folded into the first layer's weights; the head, its bias and the
      output normalisation are one product over the whole vector;
    * one tanh gives all four gates: sigmoid(x) = (1 + tanh(x / 2)) / 2, the halving
      folded into the weights; the gates are ordered [cell, forget, input, output] and
      the cell state sits just before them, so one product gives both [forget * cell,
      input * candidate];
    * in float32, the precision the weights were trained and stored in: half the
      memory to stream per product, and tanh several times faster than in float64
      (24 against 33 us a step, 62 us before all this; float64 differs by 1e-7 m).
    """

    _DTYPE = np.float32

    def __init__(self, model):
        config, n = model.config, model.config.hidden
        w = {name: np.asarray(value, dtype=float) for name, value in model.weights.items()}
        indices, origin = FEATURES[config.features]
        rows = sorted({*indices, HAND} | ({origin} if origin is not None else set()))
        self._rows = slice(rows[0], rows[-1] + 1)
        joints = 3 * (rows[-1] + 1 - rows[0])
        motion = 3 if config.hand_motion else 0
        starts = [joints + motion + k * (n + 1) for k in range(config.layers)]  # the 1s
        self._vector, self._ones = np.zeros(starts[-1] + 1 + n, self._DTYPE), starts
        self._joints = self._vector[:joints].reshape(-1, 3)
        self._motion = self._vector[joints:joints + motion] if motion else None
        self._hand_motion = HandMotion(config.motion_frames)
        # The features as a linear map of the joints held: posture (relative to the
        # origin), then the hand's step taken as it is.
        features = np.zeros((config.feature_size, joints + motion))
        for k, joint in enumerate(indices):
            for axis in range(3):
                features[3 * k + axis, 3 * (joint - rows[0]) + axis] = 1.0
                if origin is not None:
                    features[3 * k + axis, 3 * (origin - rows[0]) + axis] = -1.0
        if motion:
            features[-3:, joints:] = np.eye(3)
        order = np.r_[2 * n:3 * n, n:2 * n, 0:n, 3 * n:4 * n]   # torch's i, f, g, o
        half = np.r_[np.ones(n), np.full(3 * n, 0.5)]
        self._layers = []
        for layer, start in enumerate(starts):
            w_ih = w[f'lstm.weight_ih_l{layer}']
            bias = w[f'lstm.bias_ih_l{layer}'] + w[f'lstm.bias_hh_l{layer}']
            if layer == 0:   # (features - mean) / std, from the joints held
                w_ih = w_ih / w['input_std']
                bias = bias - w_ih @ w['input_mean']
                w_ih = w_ih @ features
            weight = np.hstack([w_ih, bias[:, None], w[f'lstm.weight_hh_l{layer}']])
            first = 0 if layer == 0 else starts[layer - 1] + 1
            cell_and_gates = np.zeros(5 * n, self._DTYPE)
            self._layers.append((
                np.ascontiguousarray(weight[order] * half[:, None], self._DTYPE),
                self._vector[first:start + 1 + n],       # [input, 1, state]
                self._vector[start + 1:start + 1 + n],   # state
                cell_and_gates[:n], cell_and_gates[n:], cell_and_gates[n:2 * n],
                cell_and_gates[2 * n:], cell_and_gates[:2 * n], cell_and_gates[2 * n:4 * n],
                cell_and_gates[4 * n:], np.empty(2 * n, self._DTYPE)))
        head = np.zeros((3, len(self._vector)))
        head[:, starts[-1] + 1:] = w['head.weight'] * w['output_std'][:, None]
        head[:, starts[-1]] = w['head.bias'] * w['output_std'] + w['output_mean']
        self._head, self._residual = head.astype(self._DTYPE), config.residual
        self.reset()

    def reset(self):
        self._vector[:] = 0.0
        self._vector[self._ones] = 1.0
        for layer in self._layers:
            layer[3][:] = 0.0
        self._hand_motion.reset()
        self.steps = 0

    def step(self, joints, elapsed_frames=1.0):
        """One frame of 15 body-frame joints (15, 3) or (45,) -> predicted final hand (3,).

        `elapsed_frames`: training frame periods since the frame before (more than one
        after a lost frame); the hand's step is taken per frame period."""
        joints = np.asarray(joints, dtype=float).reshape(-1, 3)
        if self._motion is not None:   # the first step of an episode is 0
            self._motion[:] = self._hand_motion.step(joints[HAND], elapsed_frames)
        self._joints[:] = joints[self._rows]
        for (weight, inputs, state, cell, gates, candidate, sigmoids, cell_and_candidate,
             forget_and_input, output, products) in self._layers:
            np.dot(weight, inputs, out=gates)
            np.tanh(gates, out=gates)
            sigmoids *= 0.5
            sigmoids += 0.5
            np.multiply(forget_and_input, cell_and_candidate, out=products)
            np.add(products[:len(cell)], products[len(cell):], out=cell)
            np.tanh(cell, out=state)
            state *= output
        self.steps += 1
        out = np.dot(self._head, self._vector)
        return out + joints[HAND] if self._residual else out.astype(float)
