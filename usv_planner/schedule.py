"""When the planner node replans and on which inputs (ROS-free; stamp-driven, so a replay
reproduces it). See :class:`ReplanSchedule`."""

from __future__ import annotations

import math

import numpy as np

from .errors import ReplannerError

__all__ = ['ReplanSchedule']


class ReplanSchedule:
    """When to replan and on which inputs: stamp-driven, so a replay reproduces it.

    Not thread-safe (the node holds a lock). Feed messages in arrival order with
    :meth:`add_odom`, :meth:`add_tracks`, :meth:`add_static`, :meth:`add_goal` (times [s]
    are header stamps); :meth:`next_job` returns replan ``k`` for ``t_k = k * period`` once
    odometry stamped after ``t_k`` has arrived and tracks stamped after ``t_k`` have arrived
    (while no tracks message has ever arrived: once odometry has passed
    ``t_k + input_timeout``, and the replan has no vessels). The job holds the latest odometry
    stamped ``<= t_k`` (the plan starts at its stamp), the latest tracks stamped ``<= t_k``
    and the latest goal/static obstacles whose time is ``<= t_k`` (their stamp; an unstamped
    one (0) counts from the latest odometry stamp when it arrived).
    """

    def __init__(self, period_s: float, *, input_timeout_s: float = 1.0,
                 goal: tuple[float, float] | None = None, drop_late: bool = False) -> None:
        if not period_s > 0:
            raise ReplannerError(f'period_s = {period_s!r}: must be > 0')
        self.period = float(period_s)
        self.input_timeout = float(input_timeout_s)
        self.drop_late = drop_late
        self.odom: list[tuple[float, np.ndarray]] = []
        self.tracks: list[tuple[float, np.ndarray]] = []
        self.static: list[tuple[float, np.ndarray]] = []
        self.goals: list[tuple[float, tuple[float, float]]] = \
            [(-math.inf, (float(goal[0]), float(goal[1])))] if goal is not None else []
        self.odom_mark = -math.inf
        self.tracks_mark = -math.inf
        self.next_k: int | None = None

    # --- inputs -----------------------------------------------------------------------
    def _effective(self, stamp_s: float) -> float:
        if stamp_s > 0:
            return float(stamp_s)
        return self.odom_mark

    def add_odom(self, stamp_s: float, state) -> bool:
        """Add odometry; False (ignored) if it is older than the last one."""
        if stamp_s < self.odom_mark:
            return False
        self.odom.append((float(stamp_s), np.asarray(state, dtype=np.float64)))
        self.odom_mark = float(stamp_s)
        return True

    def add_tracks(self, stamp_s: float, tracks) -> bool:
        """Add tracks ``(n, 7)``; an unstamped message takes the latest odometry stamp."""
        if stamp_s <= 0:
            stamp_s = self.odom_mark if math.isfinite(self.odom_mark) else 0.0
        if stamp_s < self.tracks_mark:
            return False
        self.tracks.append((float(stamp_s), np.asarray(tracks, dtype=np.float64).reshape(-1, 7)))
        self.tracks_mark = float(stamp_s)
        return True

    def add_static(self, stamp_s: float, static) -> None:
        self.static.append((self._effective(stamp_s),
                            np.asarray(static, dtype=np.float64).reshape(-1, 3)))
        self.static.sort(key=lambda item: item[0])

    def add_goal(self, stamp_s: float, goal: tuple[float, float]) -> None:
        self.goals.append((self._effective(stamp_s), (float(goal[0]), float(goal[1]))))
        self.goals.sort(key=lambda item: item[0])

    # --- schedule ---------------------------------------------------------------------
    @staticmethod
    def _latest(buf: list, t: float):
        out = None
        for item in buf:
            if item[0] <= t + 1e-9:
                out = item
            else:
                break
        return out

    @staticmethod
    def _prune(buf: list, t: float) -> None:
        i = 0
        while i + 1 < len(buf) and buf[i + 1][0] <= t + 1e-9:
            i += 1
        del buf[:i]

    def _is_ready(self, t_k: float) -> bool:
        # Once tracks have been seen, always wait for them: a timeout here would make the
        # inputs depend on delivery order across topics (and so break replay).
        if not self.odom_mark > t_k + 1e-9:
            return False
        if math.isfinite(self.tracks_mark):
            return self.tracks_mark > t_k + 1e-9
        return self.odom_mark > t_k + self.input_timeout

    def waiting_for_tracks(self) -> bool:
        """True when the next replan is held up by tracks lagging odometry > input_timeout."""
        if self.next_k is None or not math.isfinite(self.tracks_mark):
            return False
        t_k = self.next_k * self.period
        return self.tracks_mark <= t_k + 1e-9 and self.odom_mark > t_k + self.input_timeout

    def next_job(self) -> tuple[int, dict] | None:
        """``(k, inputs)`` of the next replan whose inputs are complete, else None.

        ``inputs``: ``t_k``, ``now_s`` (odometry stamp), ``state``, ``tracks``,
        ``tracks_stamp_s``, ``static``, ``goal`` (None when missing).
        """
        if not self.odom:
            return None
        if self.next_k is None:
            self.next_k = math.ceil(self.odom[0][0] / self.period - 1e-9)
        k = self.next_k
        if self.drop_late:
            while self._is_ready((k + 1) * self.period):
                k += 1
        t_k = k * self.period
        if not self._is_ready(t_k):
            return None
        self.next_k = k + 1
        odom = self._latest(self.odom, t_k)
        if odom is None:  # only if odometry older than t_k was never seen
            return None
        tracks = self._latest(self.tracks, t_k)
        static = self._latest(self.static, t_k)
        goal = self._latest(self.goals, t_k)
        self._prune(self.odom, t_k)
        self._prune(self.tracks, t_k)
        return k, {'t_k': t_k, 'now_s': odom[0], 'state': odom[1],
                   'tracks': None if tracks is None else tracks[1],
                   'tracks_stamp_s': None if tracks is None else tracks[0],
                   'static': None if static is None else static[1],
                   'goal': None if goal is None else goal[1]}
