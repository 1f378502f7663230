"""The hand predictor: the torch network training fits, the numpy model the run time
uses (batch forward and online step, both against the torch forward), its files."""
import json

import numpy as np
import pytest
import torch

from handshake_ros.core.kinect_joints import UPPER
from handshake_ros.learning.hand_baselines import constant_velocity, last_observed
from handshake_ros.learning.hand_predictor import (frame_features, hand_steps, HandMotion,
                                                   load_predictor, OnlineHandPredictor,
                                                   PredictorConfig,
                                                   PredictorModel, save_predictor,
                                                   sequence_features)
from handshake_ros.learning.held_out_checks import final_hand_errors, predict_sequences
from handshake_ros.learning.partner_sequences import PartnerSequence
from handshake_ros.learning.predictor_network import (convert_checkpoint, HandPredictor,
                                                      masked_mse, pad_sequences)
from handshake_ros.learning.predictor_training import (train_predictor, TrainingSettings,
                                                       turned_arms)


def random_network(seed=0, config=PredictorConfig()):
    torch.manual_seed(seed)
    network = HandPredictor(config)
    rng = np.random.default_rng(seed)
    network.set_normalisation(rng.normal(0.2, 0.5, (200, 45)), rng.normal(0.4, 0.1, (200, 3)))
    return network.eval()


def torch_forward(network, joints):
    """The torch network on (B, T, 45) numpy joints, as float64 numpy."""
    with torch.no_grad():
        return network(torch.as_tensor(joints, dtype=torch.float32)).double().numpy()


def torch_steps(network, joints, elapsed):
    """The torch LSTM fed one frame at a time, its state carried, the features taken as
    the online predictor is told (`frame_features`, steps over `elapsed` periods)."""
    config, hc, out = network.config, None, []
    motion = HandMotion(config.motion_frames)
    with torch.no_grad():
        for frame, periods in zip(joints, elapsed):
            frame = frame.reshape(15, 3)
            x = torch.as_tensor(frame_features(frame, motion, config, periods),
                                dtype=torch.float32)
            h, hc = network.lstm(((x - network.input_mean) / network.input_std)[None, None],
                                 hc)
            y = (network.head(h) * network.output_std + network.output_mean)[0, 0].double()
            out.append(y.numpy() + (frame[UPPER['HandRight']] if config.residual else 0))
    return np.array(out)


def toy_sequences(count, seed=0):
    """Reaches whose end point is readable from the start of the motion."""
    rng = np.random.default_rng(seed)
    sequences = []
    for i in range(count):
        length = int(rng.integers(15, 30))
        end = rng.normal([0.45, -0.1, 0.1], 0.08)
        s = np.linspace(0, 1, length)[:, None] ** 2 * (3 - 2 * np.linspace(0, 1, length)[:, None])
        joints = np.tile(rng.normal(0, 0.05, (1, 15, 3)), (length, 1, 1))
        joints[:, 11] = np.array([0.0, -0.2, -0.3]) + s * (end - [0.0, -0.2, -0.3])
        joints += rng.normal(0, 0.005, joints.shape)
        sequences.append(PartnerSequence(joints=joints, label=joints[-1, 11].copy(),
                                         performer=i % 5, source=f's{i}', person=0))
    return sequences


@torch.no_grad()
def test_shapes_and_padding_never_change_the_loss():
    model = random_network()
    seqs = [np.random.default_rng(i).normal(size=(n, 45)) for i, n in enumerate((5, 9, 7))]
    inputs, mask = pad_sequences(seqs)
    assert inputs.shape == (3, 9, 45) and mask.sum() == 21
    out = model(inputs)
    assert out.shape == (3, 9, 3)
    labels = torch.randn(3, 3)
    loss = masked_mse(out, labels, mask)
    garbage = inputs.clone()
    garbage[mask == 0] = 1e3
    longer = torch.cat([garbage, torch.full((3, 4, 45), -7.0)], dim=1)
    longer_mask = torch.cat([mask, torch.zeros(3, 4)], dim=1)
    assert float(masked_mse(model(longer), labels, longer_mask)) == pytest.approx(float(loss),
                                                                                  rel=1e-6)
    # A step that is not padding does count.
    mask[0, 0] = 0.0
    assert float(masked_mse(out, labels, mask)) != pytest.approx(float(loss), rel=1e-6)


def test_numpy_batch_and_online_equal_the_torch_forward_and_are_deterministic():
    network = random_network(1)
    model = network.to_model()
    joints = np.random.default_rng(2).normal(0.3, 0.4, (3, 40, 15, 3))
    expected = torch_forward(network, joints.reshape(3, 40, 45))
    batch = model.predict(joints)
    assert batch.shape == (3, 40, 3) and np.abs(batch - expected).max() < 1e-5
    online = OnlineHandPredictor(model)
    first = np.array([online.step(j) for j in joints[0]])
    assert first.dtype == np.float64 and np.abs(first - expected[0]).max() < 1e-5
    online.reset()
    again = np.array([online.step(j.reshape(45)) for j in joints[0]])
    assert np.array_equal(first, again) and online.steps == 40


def test_the_network_and_the_model_carry_the_same_weights():
    network = random_network(2)
    model = network.to_model()
    assert isinstance(model, PredictorModel) and model.config == network.config
    back = HandPredictor.from_model(model)
    assert not back.training
    for name, value in network.state_dict().items():
        assert torch.equal(back.state_dict()[name], value)
        assert np.array_equal(model.weights[name], value.numpy())


def test_save_load_round_trip_and_bad_files(tmp_path):
    network = random_network(3)
    save_predictor(network.to_model(), tmp_path / 'p.npz')
    assert sorted(f.name for f in tmp_path.iterdir()) == ['p.json', 'p.npz']
    loaded = load_predictor(tmp_path / 'p.npz')
    for name, value in network.state_dict().items():
        assert loaded.weights[name].dtype == np.float32
        assert np.array_equal(loaded.weights[name], value.numpy())
    x = np.random.default_rng(0).normal(size=(2, 6, 45))
    np.testing.assert_allclose(loaded.predict(x), torch_forward(network, x), atol=1e-5)
    # Any suffix names the same model; saving again replaces both files.
    assert np.array_equal(load_predictor(tmp_path / 'p.pt').predict(x), loaded.predict(x))
    save_predictor(random_network(4).to_model(), tmp_path / 'p.npz')
    assert not np.array_equal(load_predictor(tmp_path / 'p.npz').predict(x), loaded.predict(x))
    assert sorted(f.name for f in tmp_path.iterdir()) == ['p.json', 'p.npz']
    with pytest.raises(ValueError, match='saved as .npz'):
        save_predictor(loaded, tmp_path / 'q.pt')
    (tmp_path / 'bad.npz').write_bytes(b'not a checkpoint')
    (tmp_path / 'bad.json').write_text((tmp_path / 'p.json').read_text())
    with pytest.raises(ValueError, match='bad.npz'):
        load_predictor(tmp_path / 'bad.npz')


def test_a_torch_checkpoint_of_before_still_loads_and_converts_to_the_same_weights(tmp_path):
    network = random_network(5)
    save_predictor(network.to_model(), tmp_path / 'p.npz')
    (tmp_path / 'p.npz').unlink()
    torch.save(network.state_dict(), tmp_path / 'p.pt')
    old = load_predictor(tmp_path / 'p.pt')
    for name, value in network.state_dict().items():
        assert np.array_equal(old.weights[name], value.numpy())
    assert convert_checkpoint(tmp_path / 'p.pt') == tmp_path / 'p.npz'
    new = load_predictor(tmp_path / 'p.npz')
    for name, value in old.weights.items():
        assert new.weights[name].dtype == value.dtype and np.array_equal(new.weights[name],
                                                                         value)
    with pytest.raises(ValueError, match='already exists'):
        convert_checkpoint(tmp_path / 'p.pt')
    # With both files the .npz is the model: the .pt would need torch.
    torch.save(random_network(6).state_dict(), tmp_path / 'p.pt')
    assert np.array_equal(load_predictor(tmp_path / 'p.pt').weights['head.bias'],
                          new.weights['head.bias'])

    class Evil:
        def __reduce__(self):
            return (print, ('executed',))

    torch.save({'x': Evil()}, tmp_path / 'evil.pt')
    (tmp_path / 'evil.json').write_text((tmp_path / 'p.json').read_text())
    with pytest.raises(ValueError, match='evil.pt'):
        load_predictor(tmp_path / 'evil.pt')


def test_a_short_training_run_learns():
    train, validation, test = toy_sequences(64, 0), toy_sequences(16, 2), toy_sequences(16, 1)
    settings = TrainingSettings(epochs=25, seed=0)
    result = train_predictor(train, validation, test, settings, quiet=True)
    assert result.train_loss[-1] < 0.3 * result.train_loss[0]
    assert len(result.test_loss) == 25 and np.isfinite(result.test_loss).all()
    best = result.validation_loss[result.best_epoch - 1]
    assert best == min(result.validation_loss)
    # The kept weights are those of the best validation epoch.
    predictions = predict_sequences(result.model, validation)
    squared = np.concatenate([((p - s.label) ** 2).sum(axis=1)
                              for p, s in zip(predictions, validation)])
    assert squared.mean() == pytest.approx(best, rel=1e-4)
    kept = final_hand_errors(predictions, validation)
    again = train_predictor(train, validation, test, settings, quiet=True)
    assert again.train_loss == result.train_loss and again.best_epoch == result.best_epoch
    assert final_hand_errors(predict_sequences(again.model, validation), validation) == kept
    errors = final_hand_errors(predict_sequences(result.model, test), test)
    stay = final_hand_errors([last_observed(s.hand) for s in test], test)
    assert errors['25'] < stay['25']


def test_the_held_out_predictions_equal_the_torch_forward_on_ragged_sequences():
    # What `handshake train` and `evaluate` report: before, the torch network on a
    # padded float32 batch; now the numpy forward, without torch.
    network = random_network(7, PredictorConfig(hand_motion=True))
    sequences = toy_sequences(9, 3)
    inputs, _ = pad_sequences([s.joints.reshape(len(s.joints), -1) for s in sequences])
    with torch.no_grad():
        padded = network(inputs).double().numpy()
    predictions = predict_sequences(network.to_model(), sequences)
    assert len({len(s.joints) for s in sequences}) > 1
    for prediction, expected, sequence in zip(predictions, padded, sequences):
        assert prediction.shape == (len(sequence.joints), 3)
        np.testing.assert_allclose(prediction, expected[:len(sequence.joints)], atol=1e-5)


def test_baselines():
    hand = np.linspace([0.0, 0.0, 0.0], [0.3, 0.0, 0.3], 10)
    assert np.array_equal(last_observed(hand), hand)
    predicted = constant_velocity(hand, expected_length=10)
    assert predicted[3:] == pytest.approx(np.tile(hand[-1], (7, 1)), abs=1e-12)
    assert predicted[0] == pytest.approx(hand[0])


@pytest.mark.parametrize('meta, weights, message', [
    ('[1, 2]', None, 'not a version 1'),
    ('{"format": "handshake_hand_predictor", "version": 1, "config": {"size": 3}}', None,
     'config must be'),
    (None, 'junk', 'cannot read weights'),
    (None, 'npy', 'not an .npz archive'),
    (None, 'pickled', 'cannot read weights'),
    (None, 'renamed', r"missing \['head.bias'\], unexpected \['head.bias_old'\]"),
    (None, 'integers', 'head.bias must be an array of floats, got int64'),
    (None, 'huge', 'head.bias takes 8000128 bytes'),
    (None, 'pt tensor', 'not a state_dict'),
])
def test_corrupt_model_files_are_clear_errors(tmp_path, meta, weights, message):
    path = tmp_path / 'p.npz'
    save_predictor(random_network(4).to_model(), path)
    arrays = dict(np.load(path))
    if meta is not None:
        (tmp_path / 'p.json').write_text(meta)
    if weights == 'junk':
        path.write_bytes(b'PK\x03\x04 definitely not a zip')
    elif weights == 'npy':
        with open(path, 'wb') as stream:
            np.save(stream, arrays['head.bias'])
    elif weights == 'pickled':
        arrays['head.bias'] = np.array([{'x': 1}, 2, 3], dtype=object)
        np.savez(path, **arrays, allow_pickle=True)
    elif weights == 'renamed':
        arrays['head.bias_old'] = arrays.pop('head.bias')
        np.savez(path, **arrays)
    elif weights == 'integers':
        arrays['head.bias'] = np.arange(3)
        np.savez(path, **arrays)
    elif weights == 'huge':   # refused before it is read
        arrays['head.bias'] = np.zeros(10 ** 6)
        np.savez(path, **arrays)
    elif weights == 'pt tensor':
        path.unlink()
        torch.save(torch.zeros(3), tmp_path / 'p.pt')
    with pytest.raises(ValueError, match=message) as info:
        load_predictor(path)
    assert '\n' not in str(info.value)


def test_settings_must_be_finite():
    with pytest.raises(ValueError, match='finite'):
        TrainingSettings(input_noise=float('nan'))
    with pytest.raises(ValueError, match='epochs'):
        TrainingSettings(epochs=0)


@pytest.mark.parametrize('features, residual, hand_motion, motion_frames', [
    ('arm_from_shoulder', True, True, 4), ('arm_from_shoulder', True, True, 1),
    ('arm_from_shoulder', True, False, 1), ('right_arm', True, False, 1),
    ('right_arm', False, True, 3), ('upper_body', True, False, 1),
    ('upper_body', False, False, 1)])
def test_every_input_and_output_choice_runs_online_as_the_torch_lstm(
        features, residual, hand_motion, motion_frames):
    network = random_network(3, PredictorConfig(features=features, residual=residual,
                                                hand_motion=hand_motion, layers=3,
                                                motion_frames=motion_frames))
    model = network.to_model()
    rng = np.random.default_rng(3)
    joints = rng.normal(0.1, 0.3, (12, 15, 3))
    batch = torch_forward(network, joints.reshape(1, 12, 45))[0]
    np.testing.assert_allclose(model.predict(joints[None])[0], batch, atol=1e-5)
    online = OnlineHandPredictor(model)
    np.testing.assert_allclose([online.step(j) for j in joints], batch, atol=1e-5)
    # Frames lost in between: the hand's step is taken per frame period, as trained.
    elapsed = rng.choice([1.0, 2.0, 3.5, 0.25, 1e-6], size=12)
    online.reset()
    np.testing.assert_allclose([online.step(j, e) for j, e in zip(joints, elapsed)],
                               torch_steps(network, joints, elapsed), atol=1e-5)


def test_the_right_arm_model_ignores_the_rest_of_the_skeleton_and_adds_to_the_hand():
    # Trackers disagree on the torso, hips and head; the reach is in the arm. Moving
    # those joints changes nothing; moving the whole arm with its SpineShoulder moves
    # the prediction with it, as far as the hand (the residual output).
    model = random_network(4).to_model()
    rng = np.random.default_rng(4)
    joints = rng.normal(0.1, 0.3, (1, 10, 15, 3))
    other = joints.copy()
    others = [UPPER[n] for n in ('SpineBase', 'SpineMid', 'Neck', 'Head', 'ShoulderLeft',
                                 'ElbowLeft', 'WristLeft', 'HandLeft', 'HipLeft', 'HipRight')]
    other[:, :, others] += rng.normal(0, 0.2, (1, 10, len(others), 3))
    shifted = joints + np.array([0.05, -0.02, 0.1])
    out = [model.predict(j) for j in (joints, other, shifted)]
    np.testing.assert_allclose(out[1], out[0], atol=1e-9)
    np.testing.assert_allclose(out[2], out[0] + [0.05, -0.02, 0.1], atol=1e-9)


def test_hand_motion_is_the_hands_step_since_the_frame_before():
    joints = np.random.default_rng(5).normal(0, 0.3, (2, 6, 15, 3))
    features = sequence_features(joints, PredictorConfig(hand_motion=True))
    posture = sequence_features(joints, PredictorConfig(hand_motion=False))
    assert features.shape == (2, 6, 12) and posture.shape == (2, 6, 9)
    np.testing.assert_array_equal(features[..., :9], posture)
    np.testing.assert_array_equal(features[:, 0, 9:], 0.0)
    np.testing.assert_allclose(features[:, 1:, 9:], np.diff(joints[:, :, 11], axis=1))
    # A moved-on posture with the same step gives the same motion features, and the
    # online predictor starts every episode from a zero step.
    network = HandPredictor(PredictorConfig(hand_motion=True))
    network.set_normalisation([j.reshape(6, 45) for j in joints], np.zeros((12, 3)))
    online = OnlineHandPredictor(network.to_model())
    first = online.step(joints[0, 0])
    online.step(joints[0, 1])
    online.reset()
    np.testing.assert_allclose(online.step(joints[0, 0]), first)
    # A step over two frame periods, told as such, is taken per period.
    moved = joints[0, 0].copy()
    moved[11] += [0.04, 0.0, 0.02]
    motion = HandMotion(1)
    config = PredictorConfig(hand_motion=True)
    frame_features(joints[0, 0], motion, config)
    skipped = frame_features(moved, motion, config, 2.0)
    np.testing.assert_allclose(skipped[9:], [0.02, 0.0, 0.01], atol=1e-12)
    np.testing.assert_array_equal(skipped[:9], frame_features(moved, None, PredictorConfig()))


def test_hand_motion_over_several_frames_is_the_mean_step_since_the_oldest():
    rng = np.random.default_rng(6)
    joints = rng.normal(0, 0.3, (9, 15, 3))
    hand = joints[:, 11]
    steps = hand_steps(joints, 4)
    expected = [np.zeros(3)] + [(hand[t] - hand[max(t - 4, 0)]) / min(t, 4)
                                for t in range(1, 9)]
    np.testing.assert_allclose(steps, expected, atol=1e-12)
    np.testing.assert_allclose(hand_steps(joints[None], 4)[0], steps, atol=1e-12)
    torch_steps_ = hand_steps(torch.as_tensor(joints), 4).numpy()
    np.testing.assert_allclose(torch_steps_, steps, atol=1e-12)
    # Online, frame by frame, it is the same; across lost frames it counts the periods.
    motion = HandMotion(4)
    np.testing.assert_allclose([motion.step(h) for h in hand], steps, atol=1e-12)
    motion.reset()
    periods = [1.0, 1.0, 3.0, 1.0, 2.0, 1.0]
    online = [motion.step(h, p) for h, p in zip(hand, periods)]
    np.testing.assert_allclose(online[3], (hand[3] - hand[0]) / 5.0, atol=1e-12)
    np.testing.assert_allclose(online[5], (hand[5] - hand[1]) / 7.0, atol=1e-12)
    with pytest.raises(ValueError, match='motion_frames must be an integer in'):
        PredictorConfig(motion_frames=0)


def test_normalising_by_sequences_never_takes_a_step_across_two_of_them():
    # Two still hands far apart: within each sequence the hand never moves, so the step
    # features have no spread (the floor); frames pooled across the pair would show a
    # 1 m jump.
    still = [np.tile(np.full((1, 45), value), (5, 1)) for value in (0.0, 1.0)]
    model = HandPredictor(PredictorConfig(hand_motion=True))
    model.set_normalisation(still, np.zeros((10, 3)))
    np.testing.assert_allclose(model.input_std[9:].numpy(), 1e-3)
    np.testing.assert_allclose(model.input_mean[9:].numpy(), 0.0)


def test_a_model_with_hand_motion_learns_how_far_a_moving_hand_still_goes():
    # Reaches of different lengths whose end cannot be read from where the hand is at
    # a given frame, only from how fast it moves there.
    rng = np.random.default_rng(6)
    sequences = []
    for i in range(60):
        distance = rng.uniform(0.2, 0.5)
        s = np.linspace(0, 1, 25)[:, None]
        path = distance * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
        joints = np.zeros((25, 15, 3))
        joints[:, UPPER['HandRight'], 0] = path[:, 0]
        joints[:, UPPER['ElbowRight'], 2] = -0.3
        sequences.append(PartnerSequence(joints=joints, label=joints[-1, 11].copy(),
                                         performer=i % 6, source=f'r{i}', person=0))
    errors = {}
    for hand_motion, frames in ((False, 1), (True, 1), (True, 4)):
        result = train_predictor(sequences[:40], sequences[40:50], sequences[50:],
                                 TrainingSettings(epochs=60, input_noise=0.0, seed=1,
                                                  hand_motion=hand_motion,
                                                  motion_frames=frames,
                                                  scale_augmentation=0.0,
                                                  direction_augmentation=0.0), quiet=True)
        predictions = predict_sequences(result.model, sequences[50:])
        errors[hand_motion, frames] = final_hand_errors(predictions, sequences[50:])['50']
    # On noise-free reaches the one-frame step is the sharper; the mean over 4 frames
    # lags the speed a little, and still says much of how far the hand goes.
    assert errors[True, 1] < 0.5 * errors[False, 1], errors
    assert errors[True, 4] < 0.75 * errors[False, 1], errors


def test_a_version_1_model_file_is_the_papers_model(tmp_path):
    model = HandPredictor(PredictorConfig(features='upper_body', residual=False)).to_model()
    save_predictor(model, tmp_path / 'old.npz')
    meta = json.loads((tmp_path / 'old.json').read_text())
    meta['version'] = 1
    del meta['config']['features'], meta['config']['residual']
    (tmp_path / 'old.json').write_text(json.dumps(meta))
    loaded = load_predictor(tmp_path / 'old.npz')
    assert loaded.config.features == 'upper_body' and loaded.config.residual is False
    meta['version'] = 2
    meta['config'].update(features='upper_body', residual=False, motion_frames=4)
    (tmp_path / 'old.json').write_text(json.dumps(meta))
    assert load_predictor(tmp_path / 'old.npz').config.motion_frames == 1
    meta['config']['features'] = 'left_leg'
    (tmp_path / 'old.json').write_text(json.dumps(meta))
    with pytest.raises(ValueError, match='old.json.*features must be one of'):
        load_predictor(tmp_path / 'old.npz')


def test_direction_augmentation_turns_the_arm_about_the_shoulder_and_nothing_else():
    torch.manual_seed(5)
    inputs = torch.randn(4, 6, 45, dtype=torch.float64)
    labels = torch.randn(4, 3, dtype=torch.float64)
    turned, turned_labels = turned_arms(inputs, labels, 0.2)
    before, after = inputs.view(4, 6, 15, 3), turned.view(4, 6, 15, 3)
    arm = [UPPER[n] for n in ('ElbowRight', 'WristRight', 'HandRight')]
    rest = [j for j in range(15) if j not in arm]
    assert torch.equal(before[:, :, rest], after[:, :, rest])
    assert not torch.allclose(before[:, :, arm], after[:, :, arm])
    pivot = before[:, :1, UPPER['ShoulderRight']]
    for a, b in ((before[:, :, arm] - pivot[:, :, None], after[:, :, arm] - pivot[:, :, None]),
                 (labels - pivot[:, 0], turned_labels - pivot[:, 0])):
        torch.testing.assert_close(a.norm(dim=-1), b.norm(dim=-1))    # a rigid turn
    # The hand keeps its distance to its label: the remaining reach is the same.
    torch.testing.assert_close((before[:, -1, UPPER['HandRight']] - labels).norm(dim=-1),
                               (after[:, -1, UPPER['HandRight']] - turned_labels).norm(dim=-1))
    # Within the amount: no point turns by more than yaw + pitch.
    cos = torch.nn.functional.cosine_similarity(labels - pivot[:, 0],
                                                turned_labels - pivot[:, 0], dim=-1)
    assert torch.all(cos >= np.cos(0.4) - 1e-9)
