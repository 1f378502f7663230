"""Nodes as their own ROS processes, started through their console scripts, on a private
DDS domain: what the real-ROS tests and the DDS latency benchmark run.

Only the standard library: the processes import rclpy, this module does not. Each node is
started as `NAME --ros-args --params-file FILE [-p name:=value ...]`, as a launch file
would start it, with a random ROS_DOMAIN_ID and discovery on this machine only, so that
runs do not see each other or any other ROS graph.
"""
import os
from pathlib import Path
import random
import shutil
import signal
import subprocess
import sys
import threading
import time

#: The line run_node logs once a node is up (ros_runtime.run_node).
READY_TEXT = ' running'
#: The console script that runs several nodes in one process (ros_entry_points).
COMPOSED_SCRIPT = 'handshake_pipeline'
#: Domain ids Fast DDS can use on Linux without port clashes (0 is everybody's default).
DOMAIN_IDS = range(1, 101)


def ros_environment(domain_id=None):
    """os.environ for a private graph: a random domain id, localhost-only discovery,
    unbuffered and uncoloured logs (so tests can read them line by line)."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(random.SystemRandom().choice(DOMAIN_IDS)
                                 if domain_id is None else int(domain_id)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', RCUTILS_COLORIZED_OUTPUT='0',
               RCUTILS_LOGGING_BUFFERED_STREAM='0', PYTHONUNBUFFERED='1')
    env.pop('ROS_LOCALHOST_ONLY', None)       # deprecated in Jazzy; the range above rules
    return env


def console_script(name):
    """The installed console script of a node (next to this Python first)."""
    beside = Path(sys.executable).with_name(name)
    found = str(beside) if beside.is_file() else shutil.which(name)
    if found is None:
        raise FileNotFoundError(f'console script {name!r} not found: pip install -e . '
                                f'(or colcon build) installs it')
    return found


def ros_arguments(node_name, params_file=None, parameters=None):
    """--ros-args for a params file and -p overrides (values as ROS YAML).

    The overrides name the node (`-p node:name:=value`): a plain `-p name:=value` is a
    `/**` value, and rcl lets the file's own block for the node win over it.
    """
    args = ['--ros-args']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    for name, value in (parameters or {}).items():
        args += ['-p', f'{node_name}:{name}:={yaml_value(value)}']
    return args


def yaml_value(value):
    """A -p value as rcl reads it: YAML (true, 1.0, [1.0, 2.0], 'text')."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(yaml_value(v) for v in value) + ']'
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return repr(value)


class NodeProcess:
    """One node's console script as a child process; its output is kept line by line."""

    def __init__(self, name, env, params_file=None, parameters=None, node_name=None,
                 command=None):
        """`node_name`: run under another name (a remap), e.g. a second replay.
        `command`: the whole command line instead (see `composed`)."""
        self.name = node_name or name
        remap = ['-r', f'__node:={node_name}'] if node_name else []
        self.command = command or [console_script(name),
                                   *ros_arguments(self.name, params_file, parameters),
                                   *remap]
        self.started = time.monotonic()
        self.lines = []
        self.line_times = []      # monotonic seconds when each line arrived
        self._new_line = threading.Condition()
        self.process = subprocess.Popen(self.command, env=env, stdin=subprocess.DEVNULL,
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                        text=True, bufsize=1)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    @classmethod
    def composed(cls, names, env, params_file=None, parameters=None):
        """`handshake_pipeline` running the nodes `names` in one process (the composed
        mode); `parameters` {node: {name: value}} overrides, each for its own node."""
        arguments = ros_arguments(names[0], params_file)
        for node, values in (parameters or {}).items():
            arguments += ros_arguments(node, None, values)[1:]
        return cls('+'.join(names), env,
                   command=[console_script(COMPOSED_SCRIPT), *names, *arguments])

    def wait_all_ready(self, count, timeout_s):
        """Seconds until `count` nodes of this process have logged that they run."""
        return self._wait(lambda: self._nth_line(READY_TEXT, count), timeout_s)

    def _nth_line(self, text, count):
        """Index of the `count`-th line containing `text`, or None."""
        seen = 0
        for index, line in enumerate(self.lines):
            seen += text in line
            if seen == count:
                return index
        return None

    def _read(self):
        for line in self.process.stdout:
            with self._new_line:
                self.lines.append(line.rstrip('\n'))
                self.line_times.append(time.monotonic())
                self._new_line.notify_all()
        with self._new_line:
            self._new_line.notify_all()

    @property
    def output(self):
        return '\n'.join(self.lines)

    def wait_for(self, text, timeout_s):
        """Seconds from start until a line containing `text`; None on timeout or exit."""
        return self._wait(lambda: self._nth_line(text, 1), timeout_s)

    def _wait(self, line_index, timeout_s):
        """Seconds from start to when the line `line_index()` finds arrived (not to when
        it was looked at: several processes are waited for one after another)."""
        deadline = time.monotonic() + timeout_s
        with self._new_line:
            while True:
                index = line_index()
                if index is not None:
                    return self.line_times[index] - self.started
                left = deadline - time.monotonic()
                if left <= 0 or (self.process.poll() is not None and
                                 not self._reader.is_alive()):
                    return None
                self._new_line.wait(min(left, 0.1))

    def wait_ready(self, timeout_s):
        return self.wait_for(READY_TEXT, timeout_s)

    def stop(self, timeout_s=10.0, sig=signal.SIGINT):
        """Send `sig` and wait: (exit status or None if still running, seconds it took)."""
        sent = time.monotonic()
        if self.process.poll() is None:
            self.process.send_signal(sig)
        try:
            status = self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            status = None
        took = time.monotonic() - sent
        self._reader.join(timeout=2.0)
        return status, took

    def finish(self):
        """Kill it if still running (teardown); never raises."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait(timeout=10.0)
        self._reader.join(timeout=2.0)

    def wait(self, timeout_s):
        """The exit status of a process that ends by itself (None if it did not)."""
        try:
            status = self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None
        self._reader.join(timeout=2.0)
        return status
