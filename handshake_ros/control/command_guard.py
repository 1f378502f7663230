"""The last check before a robot, in every bridge: commands stay within joint and
velocity limits, and a stream of commands that goes stale stops the arm.

A trajectory is accepted whole or refused whole (unknown joint, non-finite value,
wrong shape, a stamp too old, too far ahead or older than the command in force).
Staleness is judged by the command's own stamp, not by when it arrived: a command
computed from old data is old however late the network delivered it. A zero stamp
means "start on arrival" (the JointTrajectory convention). Before its stamp a
command does nothing; from its stamp it runs towards its points at their times, from
its first point when that is at time 0, else from the posture held then. A stream of
commands should give each its own posture at time 0 (promp_conditioner does): one
whose first point lies a frame ahead is re-started every frame from wherever the last
tick got to, and a guard ticking just after each command then lags the arm by many
frames. Each control tick asks for the setpoint at that time: the trajectory
interpolated in time, clamped to the position limits and to what the velocity limits
allow from the previous setpoint. With no fresh command the arm holds its last safe
setpoint - for a robot that is not backdrivable that is the safe thing to do.
"""
import numpy as np


class CommandGuard:
    def __init__(self, names, lower, upper, max_velocity, stale_after_s):
        self.names = tuple(names)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.max_velocity = np.asarray(max_velocity, dtype=float)
        if not stale_after_s > 0:
            raise ValueError(f'stale_after_s must be > 0, got {stale_after_s}')
        self.stale_after_s = float(stale_after_s)
        self._column = {name: i for i, name in enumerate(self.names)}
        self._start = None          # the command's own time (its stamp, or arrival)
        self._times = None          # (H,) absolute
        self._points = None         # (H, n) in self.names order
        self._from = None           # (n,) the posture the command starts from
        self._setpoint = None
        self._setpoint_time = None

    def accept(self, trajectory, now):
        """Take a new ArmTrajectory; returns None, or why it was refused."""
        unknown = [name for name in trajectory.names if name not in self._column]
        if unknown:
            return f'unknown joints {unknown}; the arm has {list(self.names)}'
        if len(set(trajectory.names)) != len(trajectory.names):
            return f'duplicate joint names {list(trajectory.names)}'
        positions = np.asarray(trajectory.positions, dtype=float)
        times = np.asarray(trajectory.times, dtype=float)
        if positions.ndim != 2 or positions.shape != (len(times), len(trajectory.names)) \
                or len(times) == 0:
            return f'positions of shape {positions.shape} for {len(times)} points and ' \
                   f'{len(trajectory.names)} joints'
        if not (np.isfinite(positions).all() and np.isfinite(times).all()
                and np.isfinite(trajectory.stamp)):
            return 'non-finite positions, times or stamp'
        if np.any(np.diff(times) <= 0) or times[0] < 0:
            return 'point times are not increasing from 0'
        start = float(trajectory.stamp) or now
        if start < now - self.stale_after_s:
            return f'stale: stamped {now - start:.3f} s ago (stale_after_s ' \
                   f'{self.stale_after_s:g})'
        if start > now + self.stale_after_s:
            return f'stamped {start - now:.3f} s in the future (more than stale_after_s ' \
                   f'{self.stale_after_s:g}): the clocks disagree'
        # (A command in force stamped further ahead than any accepted one could be
        # means the clock went back: it no longer orders anything.)
        if self._start is not None and start < self._start <= now + self.stale_after_s:
            return f'out of order: stamped {self._start - start:.3f} s before the ' \
                   'command in force'
        hold = self._setpoint
        points = np.repeat(hold[None], len(times), axis=0) if hold is not None else \
            np.full((len(times), len(self.names)), np.nan)
        for k, name in enumerate(trajectory.names):
            points[:, self._column[name]] = positions[:, k]
        if np.isnan(points).any():
            return 'the first command must name every arm joint'
        self._start = start
        self._times = start + times
        self._points = points
        self._from = hold
        return None

    def stale(self, now):
        return self._start is None or now - self._start > self.stale_after_s

    def _wanted(self, now, hold):
        if self.stale(now) or now < self._start:
            return hold
        times, points = self._times, self._points
        if times[0] > self._start:      # no point at time 0: from the posture held
            start_posture = self._from if self._from is not None else hold
            times = np.concatenate([[self._start], times])
            points = np.vstack([start_posture[None], points])
        return np.array([np.interp(now, times, points[:, j])
                         for j in range(len(self.names))])

    def setpoint(self, now, current, period):
        """The safe setpoint (n,) for time `now`, or None when there is none to give.

        `current` is the measured posture and `period` the control period: the very
        first step starts from `current` and moves at most one period's worth. A first
        posture that is not finite, or that lies outside the limits by more than that
        step, gives None: no setpoint could be both within the limits and reachable.
        """
        if self._setpoint is not None:
            reference, dt = self._setpoint, max(now - self._setpoint_time, 0.0)
        else:
            reference, dt = np.asarray(current, dtype=float), period
            if reference.shape != self.lower.shape or not np.isfinite(reference).all():
                return None
            inside = np.clip(reference, self.lower, self.upper)
            if np.any(np.abs(inside - reference) > self.max_velocity * dt):
                return None
        step = self.max_velocity * dt
        wanted = self._wanted(now, reference)
        wanted = np.clip(wanted, reference - step, reference + step)
        # The position limits last: a measured first posture slightly outside them (a
        # calibration offset, at most one step: see above) still gives no setpoint
        # outside them.
        wanted = np.clip(wanted, self.lower, self.upper)
        self._setpoint = wanted
        self._setpoint_time = now
        return wanted.copy()

    def why_no_setpoint(self, current):
        """The reason `setpoint` gave None for this first measured posture, in words."""
        current = np.asarray(current, dtype=float)
        if current.shape != self.lower.shape or not np.isfinite(current).all():
            return f'measured posture {current.tolist()} is not finite'
        outside = {name: round(float(value), 4) for name, value, lo, hi in
                   zip(self.names, current, self.lower, self.upper) if not lo <= value <= hi}
        return f'measured posture outside the joint limits {outside}'
