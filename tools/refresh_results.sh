#!/usr/bin/env bash
# Refresh results/ and the README's results section from the commands that make them.
# Deterministic inputs: the training corpus of the shipped models (synth seed 2026, 630
# recordings) and the demo's own people (seed 4242). About 35 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f data/train_episodes.npz ]; then
  handshake synth --out data/train_corpus --count 630 --seed 2026
  handshake dataset --ntu-dir data/train_corpus --out data/train_episodes.npz \
    --report data/dataset_report.json
fi
mkdir -p results
cp models/training_report.json results/training_report.json
# Every shipped profile (--robot all): the four generated ones with the three written by
# hand, one table with each robot's reachable share.
handshake evaluate --data data/train_episodes.npz --robot all --out data/eval --quiet
cp data/eval/evaluation.json results/evaluation.json
# Real people, where this machine has the development recordings (they never enter the
# repository or the models; a clone without ../shared keeps the last real results).
real=../shared/dev_data/nuisi/nuisi_train_sequences.npz
if [ -f "$real" ]; then
  handshake dataset --nuisi "$real" --out data/real_episodes.npz --report data/real_report.json
  handshake evaluate --data data/real_episodes.npz --all-episodes --out data/eval_real --quiet
  cp data/eval_real/evaluation.json results/evaluation_real.json
else
  echo "refresh_results: $real absent; results/evaluation_real.json left as it is" >&2
fi
# The earlier release's synthetic people, for "not worse than before" on the same people
# (the release comes from this repository's history).
python tools/earlier_people.py --json results/evaluation_earlier_people.json > /dev/null
handshake demo --out data/demo --quiet
cp data/demo/report.json results/demo_report.json
cp data/demo/prediction_snapshots.png results/prediction_snapshots.png
handshake bench --json results/bench.json
python -m handshake_ros.benchmarks.onset_detection --json results/onset_benchmark.json
python tools/cli_startup.py --repeats 5 --json results/cli_startup.json > /dev/null
# Real ROS (the [ros] extra): start-up and DDS latency of the nodes as processes.
if python -c 'import rclpy' 2> /dev/null; then
  python tools/node_startup.py --repeats 5 --json results/node_startup.json > /dev/null
  python tools/ros_latency.py --frames 1000 --json results/ros_latency.json > /dev/null
  python tools/ros_latency.py --frames 1000 --composed \
    --json results/ros_latency_composed.json > /dev/null
  python tools/ros_message_cost.py --json results/ros_message_cost.json > /dev/null
fi
handshake results
