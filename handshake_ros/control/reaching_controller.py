"""The reaching controller: one `step` per skeleton frame, one safe joint command out.

Per frame (paper Sec. III-D, DESIGN.md section 7):
1. the partner's motion onset starts the reach; the phase then advances with time over
   the expected duration of a reach;
2. the target blends the LSTM's predicted final hand into the tracked hand;
3. task-space conditioning: the IK solution (prior-weighted, Pinocchio) for the target
   at the final phase; the prior is the ProMP's final posture, the joint bounds the
   postures the arm can still get to in time (control/reachable_bounds.py), and the
   target is as uncertain as the prediction in it still is (`prediction_sd`);
4. from the learnt prior - never from last frame's posterior, so nothing accumulates -
   condition on the current joint state at the current phase and on the IK solution at
   the final phase, held to it closely (`goal_variance_floor`): the solution already
   weighs the prior, and its Laplace covariance would count the prior twice;
5. the command is the conditioned mean over a short horizon, timed so that a robot too
   slow for the nominal timing makes up for it beforehand (control/time_scaling.py),
   clamped to the profile's joint limits and to what its velocity limits allow from the
   posture the arm was last commanded to be in now.
Steps 4 and 5 start from the command stream rather than from the measured state while
the arm keeps up with it (`command_tracking_tolerance`): a real arm lags its commands
(a delay, then a first-order lag), and a plan started from where the lagging arm is
would ask again for what it already asked and never speed up (an arm with a 0.15 s
lag crept at a quarter of its velocity limits). An arm that falls farther behind, held
or blocked, is planned from where it is. `actuator_lead_s` sends each posture that much
earlier, for a known lag.
Before an onset the arm goes back to its rest posture, slowly, so that after one
handshake it is ready for the next.
Baselines share the interface: `method='promp_tracked'` ignores the prediction,
`StraightLineController` interpolates in joint space to the IK of the tracked hand
(Vinayavekhin et al. 2017).
"""
from dataclasses import dataclass

import numpy as np

from handshake_ros.control.controller_settings import ControllerSettings, METHODS
from handshake_ros.control.motion_onset import MotionOnsetDetector
from handshake_ros.control.reachable_bounds import reachable_bounds
from handshake_ros.control.target_blending import blend_target
from handshake_ros.control.time_scaling import horizon_phases
from handshake_ros.core.messages import ArmTrajectory
from handshake_ros.core.min_jerk import min_jerk
from handshake_ros.robots.task_space_ik import TaskSpaceIk


@dataclass(frozen=True)
class JointCommand:
    names: tuple
    positions: np.ndarray     # (n,) next target
    times: np.ndarray         # (H,) absolute times of the horizon points
    horizon: np.ndarray       # (H, n) positions; horizon[0] == positions
    phase: float              # 0 before onset
    target: np.ndarray        # (3,) blended target (NaN before onset)
    reaching: bool
    start: np.ndarray         # (n,) the posture the horizon starts from, at `time`

    def trajectory(self, stamp, time):
        """The command as sent, stamped `stamp`: its start posture at 0, then the
        horizon at its times after the frame's `time`. With its own start the command
        is the planned path itself, which a guard follows whatever the phase of its
        tick against the frames (control/command_guard.py)."""
        return ArmTrajectory(stamp, self.names, np.concatenate([[0.0], self.times - time]),
                             np.vstack([self.start[None], self.horizon]))


_GRID = np.linspace(0.0, 1.0, 201)
_MIN_JERK_GRID = min_jerk(_GRID)


def progress_phase(start, current, final):
    """Phase of a minimum-jerk reach that has covered the share of the way from `start`
    to `final` that `current` has (projected on that line)."""
    way = np.asarray(final, float) - start
    length = float(np.linalg.norm(way))
    if length < 1e-3:
        return 0.0
    covered = min(max(float((np.asarray(current, float) - start) @ way) / length ** 2, 0.0),
                  1.0)
    return float(np.interp(covered, _MIN_JERK_GRID, _GRID))


def _clamped_horizon(plan, current, profile, period):
    """Clamp a planned horizon (H, n) to the joint limits and velocity limits.

    In plain floats, point by point (each point's limits depend on the one before): four
    numpy calls per point cost more than the arithmetic. The plan (`_command` replaces a
    non-finite one) and `current` (a checked state or a command) are finite, so the
    comparisons clamp as np.clip would."""
    steps = (profile.max_velocity * period).tolist()
    lows, highs = profile.lower.tolist(), profile.upper.tolist()
    previous = [low if value < low else high if value > high else value
                for value, low, high in zip(np.asarray(current, float).tolist(), lows, highs)]
    rows = []
    for point in np.asarray(plan, float).tolist():
        row = []
        for value, before, step, low, high in zip(point, previous, steps, lows, highs):
            if before - step > low:
                low = before - step
            if before + step < high:
                high = before + step
            row.append(low if value < low else high if value > high else value)
        rows.append(row)
        previous = row
    return np.array(rows, dtype=float).reshape(np.shape(plan))


class _ControllerBase:
    def __init__(self, profile, kinematics, settings, onset=None):
        self.profile = profile
        self.settings = settings
        self.ik = TaskSpaceIk(kinematics, max_iterations=settings.ik_iterations)
        self.onset = onset or MotionOnsetDetector(distance=settings.onset_distance,
                                                  held_out=settings.held_out_start)
        self._last_command = None
        self._clamp_from = None

    def reset(self):
        self.onset.reset()
        self.ik.reset()
        self._last_command = None
        self._clamp_from = None

    def _checked_state(self, joint_state):
        state = np.asarray(joint_state, dtype=float)
        if state.shape != (len(self.profile.joints),) or not np.isfinite(state).all():
            raise ValueError(f'joint state must be {len(self.profile.joints)} finite values '
                             f'for {self.profile.joints}, got {joint_state!r}')
        return state

    def _commanded_now(self, time):
        """The posture the last command asked for at `time`, or None (no command, or
        `time` outside it)."""
        last = self._last_command
        if last is None or self.settings.command_tracking_tolerance <= 0.0:
            return None
        first = last.times[0] - self.settings.frame_period
        if not first <= time <= last.times[-1]:
            return None
        # np.interp's arithmetic on every joint at once: the start, then the horizon.
        k = int(np.searchsorted(last.times, time, side='right'))   # segment k: k-1 -> k
        if k == len(last.times):
            return last.horizon[-1].copy()
        t0, before = (first, last.start) if k == 0 else (last.times[k - 1], last.horizon[k - 1])
        if time == t0:
            return np.array(before, dtype=float)
        slope = (last.horizon[k] - before) / (last.times[k] - t0)
        return slope * (time - t0) + before

    def _reference(self, time, measured):
        """Where the plan starts: the commanded posture while the measured arm keeps up
        with it, else the measured one. The velocity clamp always starts from the
        commanded posture when there is one, so the command stream itself never jumps."""
        commanded = self._commanded_now(time)
        if commanded is not None and np.max(np.abs(commanded - measured)) <= \
                self.settings.command_tracking_tolerance:
            self._clamp_from = commanded
            return commanded
        self._clamp_from = commanded      # None: plan and clamp from the measured arm
        return measured

    def _towards_rest(self, state):
        """A horizon (H, n) from the arm towards the rest posture, slowly."""
        s = self.settings
        step = s.rest_return_speed * self.profile.max_velocity * s.frame_period
        counts = np.arange(1, s.horizon + 1)[:, None]
        return state + np.clip(self.profile.rest - state, -step * counts, step * counts)

    def _command(self, time, plan, state, phase, target, reaching):
        """`state` is where the plan starts (see `_reference`)."""
        s = self.settings
        if not np.isfinite(plan).all():
            plan = np.repeat(state[None], len(plan), axis=0)   # never let a NaN out
        start = state if self._clamp_from is None else self._clamp_from
        horizon = _clamped_horizon(plan, state, self.profile, s.frame_period)
        if start is not state:
            # Planned from the measured arm, which fell behind: the commands come back
            # to within a step of it, at no more than the velocity limits.
            horizon = _clamped_horizon(horizon, start, self.profile, s.frame_period)
        command = JointCommand(
            names=self.profile.joints, positions=horizon[0].copy(),
            times=time + s.frame_period * np.arange(1, len(horizon) + 1), horizon=horizon,
            phase=float(phase), target=target, reaching=reaching,
            start=np.clip(start, self.profile.lower, self.profile.upper))
        self._last_command = command
        return command

    def step(self, time, predicted_hand, tracked_hand, joint_state, partner_joints=None):
        """One frame: hands in the robot base frame (m), joint state in profile order;
        `partner_joints` (15, 3), also in the base frame, let a hand held out start the
        reach (control/held_out_hand.py)."""
        state = self._reference(time, self._checked_state(joint_state))
        tracked = np.asarray(tracked_hand, dtype=float)
        predicted = None if predicted_hand is None else np.asarray(predicted_hand, float)
        usable = tracked.shape == (3,) and np.isfinite(tracked).all() and (
            predicted is None or (predicted.shape == (3,) and np.isfinite(predicted).all()))
        if not usable:
            # A bad frame: keep the last plan, re-clamped from where the arm is now.
            plan = (self._last_command.horizon if self._last_command is not None
                    else np.repeat(state[None], self.settings.horizon, axis=0))
            last = self._last_command
            return self._command(time, plan, state, last.phase if last else 0.0,
                                 np.full(3, np.nan), bool(last and last.reaching))
        onset = self.onset.update(time, tracked, partner_joints)
        if onset is None:
            return self._command(time, self._towards_rest(state), state, 0.0,
                                 np.full(3, np.nan), False)
        elapsed = time - onset
        return self._reach(time, elapsed, predicted, tracked, state)


class ReachingController(_ControllerBase):
    """ProMP reaching conditioned per frame (methods 'promp_lstm' and 'promp_tracked')."""

    def __init__(self, profile, promp, kinematics, settings=ControllerSettings(),
                 method='promp_lstm', onset=None):
        super().__init__(profile, kinematics, settings, onset)
        if method not in ('promp_lstm', 'promp_tracked'):
            raise ValueError(f'ReachingController method must be promp_lstm or promp_tracked, '
                             f'got {method!r}')
        if promp.dof != len(profile.joints):
            raise ValueError(f'ProMP has {promp.dof} DoF, robot {profile.name} '
                             f'{len(profile.joints)}')
        self.method = method
        self.prior = robot_prior(promp, profile)
        self._start_hand = None
        self._goal_mean, self._goal_cov = self.prior.marginal(1.0)
        self._goal_floor = settings.goal_variance_floor * np.eye(len(profile.joints))

    def reset(self):
        super().reset()
        self._start_hand = None

    def _reach(self, time, elapsed, predicted, tracked, state):
        s = self.settings
        if self.method == 'promp_tracked':
            predicted = None
        if self._start_hand is None:
            self._start_hand = tracked.copy()
        target = blend_target(predicted, tracked, elapsed, s.alpha, s.tau)
        phase = min(elapsed / s.expected_duration, 1.0)
        if s.progress_phase and predicted is not None:
            # Towards the target, not the raw prediction: the prediction overshoots or
            # falls short by a centimetre or two, and near the end of the way the
            # inverse minimum-jerk profile turns a 6 mm overshoot of a 0.3 m reach into
            # a phase of 0.87 when the hand arrives, so the arm arrived late; the target
            # blends into the tracked hand, so the phase reaches 1 as the hand arrives.
            phase = max(phase, progress_phase(self._start_hand, tracked, target))
        bounds = None
        if s.reachable_bounds:
            time_left = max((1.0 - phase) * s.expected_duration, s.frame_period)
            bounds = reachable_bounds(state, self.profile.max_velocity, time_left,
                                      self.profile.lower, self.profile.upper)
        target_variance = s.target_variance
        if predicted is not None and s.prediction_sd:
            # The target is as uncertain as the prediction in it: early on the IK keeps
            # closer to the prior's posture, and a slow arm is not sent after a guess.
            target_variance += (s.prediction_sd * (1.0 - phase)) ** 2
        solution = self.ik.solve(target, target_variance, self._goal_mean, self._goal_cov,
                                 bounds=bounds)
        # The solution already weighs the ProMP's prior: observed with the floor alone,
        # the final posture is the solution's (see ControllerSettings.laplace_goal).
        goal_cov = (solution.covariance + self._goal_floor if s.laplace_goal
                    else self._goal_floor)
        observations = [(1.0, solution.joints, goal_cov)]
        if phase < 1.0:
            # Once the reach is due the state is no longer observed: next to the goal it
            # would hold the arm where it is; the velocity clamp keeps the rest smooth.
            observations.append((phase, state, s.state_variance))
        # The command follows the posterior mean; its covariance is not needed.
        mean = self.prior.conditioned_mean(observations)
        rate = 1.0 / s.expected_duration
        if s.velocity_timing:
            phases = horizon_phases(mean, phase, rate, self.profile.max_velocity,
                                    s.frame_period, s.horizon)
        else:
            phases = np.minimum(phase + rate * s.frame_period * np.arange(1, s.horizon + 1),
                                1.0)
        if s.actuator_lead_s:
            phases = np.minimum(phases + rate * s.actuator_lead_s, 1.0)
        plan = mean(phases)
        return self._command(time, plan, state, phase, target, True)


class StraightLineController(_ControllerBase):
    """Joint-space straight line from the posture at onset to the IK of the tracked hand."""

    method = 'straight_line'

    def __init__(self, profile, kinematics, settings=ControllerSettings(), onset=None):
        super().__init__(profile, kinematics, settings, onset)
        self._start = None

    def reset(self):
        super().reset()
        self._start = None

    def _reach(self, time, elapsed, predicted, tracked, state):
        s = self.settings
        if self._start is None:
            self._start = state.copy()
        solution = self.ik.solve(tracked, s.target_variance, self.profile.rest,
                                 np.eye(len(state)) * 1.0)
        phase = min(elapsed / s.expected_duration, 1.0)
        phases = np.minimum(phase + s.frame_period / s.expected_duration
                            * np.arange(1, s.horizon + 1), 1.0)
        plan = self._start + phases[:, None] * (solution.joints - self._start)
        return self._command(time, plan, state, phase, tracked, True)


def robot_prior(promp, profile):
    """The learnt canonical ProMP in the robot's joints (an exact affine map)."""
    return promp.affine(np.diag(profile.sign), profile.offset, dof_names=profile.joints)


def make_controller(method, profile, promp, kinematics, settings=ControllerSettings(),
                    onset=None):
    """A controller by method name (see METHODS); `onset` replaces its onset detector
    (anything with update(time, hand, joints=None) -> onset time or None, reset(),
    started)."""
    if method == 'straight_line':
        return StraightLineController(profile, kinematics, settings, onset)
    if method in METHODS:
        return ReachingController(profile, promp, kinematics, settings, method, onset)
    raise ValueError(f'unknown method {method!r}; known: {", ".join(METHODS)}')
