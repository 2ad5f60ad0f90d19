"""When the planner node replans and on which inputs (ROS-free; stamp-driven, so a replay
reproduces it). See :class:`ReplanSchedule`."""

from __future__ import annotations

import math

import numpy as np

from usv_interfaces_py.plausibility import (MAX_CHART_ISLANDS, check_position_jump,
                                            check_stamp_ahead, goal_in_island, merge_chart)
from usv_interfaces_py.lockstep import first_replan_not_before, is_after

from .errors import ReplannerError
from .inputs import check_goal, check_odom, check_static, check_tracks

__all__ = ['ReplanSchedule']


def _checked(rows, width: int, check, error: str | None):
    """(the rows as an (n, width) array, None) for a set that passes ``check``, else (None,
    the reason): a set that could not be read (``error``) or has a bad row is kept as a
    refusal, never in part."""
    if error is None:
        arr = np.asarray(rows, dtype=np.float64).reshape(-1, width)
        error = check(arr)
        if error is None:
            return arr, None
    return None, error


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

    Fail closed (:mod:`usv_planner.inputs`): each ``add_*`` returns ``None`` when it took the
    input, else the one-line reason it refused it whole. A refused tracks or static message
    still counts as "that topic has spoken at this stamp" (so the schedule does not wait for
    it), but the job carries the last *valid* set of that topic, with its own stamp, and says
    that the newest one was refused (``tracks_refused`` / ``static_refused``). Odometry,
    tracks and static obstacles stamped more than ``max_stamp_jump_s`` after the last
    accepted odometry are from the future and refused without moving any stamp mark, as is
    odometry older than the last accepted; a goal must be in ``map`` and inside ``bounds``.

    Plausibility (:mod:`usv_interfaces_py.plausibility`): every ``add_*`` takes the
    receiver's own clock ``clock_s`` [s] (None: no clock, as in a replay without /clock), and
    an input stamped more than ``max_stamp_jump_s`` after it is refused as from the future,
    before or after the first odometry. Odometry that moves farther from the last accepted
    than ``max_jump_speed_mps`` allows is refused, unless the jumped positions agree with one
    another for ``reanchor_s`` (then the newest is taken: a position reset). Static obstacles
    form a *chart* that only grows (``chart``: the scenario's islands to start from): a job's
    ``static`` is every island charted up to ``t_k``, so an empty or zero-stamped message
    erases nothing; a goal inside a charted island (radius + ``safety_distance_m``) is refused
    and the previous goal stays. Buffers are pruned at every job (the chart folds the static
    messages in).
    """

    def __init__(self, period_s: float, *, input_timeout_s: float = 1.0,
                 goal: tuple[float, float] | None = None, drop_late: bool = False,
                 max_stamp_jump_s: float = 60.0,
                 bounds: tuple[float, float, float, float] | None = None,
                 chart=None, safety_distance_m: float = 0.0,
                 max_jump_speed_mps: float = 0.0, reanchor_s: float = 10.0) -> None:
        if not period_s > 0:
            raise ReplannerError(f'period_s = {period_s!r}: must be > 0')
        if not max_stamp_jump_s > 0:
            raise ReplannerError(f'max_stamp_jump_s = {max_stamp_jump_s!r}: must be > 0')
        self.period = float(period_s)
        self.input_timeout = float(input_timeout_s)
        self.drop_late = drop_late
        self.max_stamp_jump = float(max_stamp_jump_s)
        self.bounds = bounds
        self.safety_distance = float(safety_distance_m)
        self.max_jump_speed = float(max_jump_speed_mps)
        self.reanchor = float(reanchor_s)
        #: islands folded in from pruned static messages (and the scenario's): only grows
        self.chart = None if chart is None else merge_chart(None, chart)
        self._static_refused_pruned = False
        self._jumped: tuple[float, float, np.ndarray] | None = None  # (first, last stamp, state)
        self._tracks_valid_pruned: tuple[float, np.ndarray] | None = None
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

    def _future(self, what: str, stamp_s: float, clock_s: float | None = None) -> str | None:
        why = check_stamp_ahead(what, stamp_s, clock_s, self.max_stamp_jump)
        if why is not None:
            return why
        if math.isfinite(self.odom_mark) and stamp_s > self.odom_mark + self.max_stamp_jump:
            return (f'{what} stamped {stamp_s:.6g} s, {stamp_s - self.odom_mark:.6g} s after the '
                    f'last accepted odometry ({self.odom_mark:.3f} s): from the future '
                    f'(limit {self.max_stamp_jump:g} s)')
        return None

    def add_odom(self, stamp_s: float, state, *, clock_s: float | None = None) -> str | None:
        """Add odometry ``[x, y, yaw, u, v, r]`` (``clock_s``: the receiver's clock [s]);
        returns why it was refused, or None."""
        state = np.asarray(state, dtype=np.float64)
        why = check_odom(state) or self._future('odometry', stamp_s, clock_s)
        if why is None and stamp_s < self.odom_mark:
            why = (f'stamp {stamp_s:.6g} s is older than the last accepted odometry '
                   f'({self.odom_mark:.3f} s)')
        if why is None and self.odom:
            why = self._jump(stamp_s, state)
        if why is not None:
            return why
        self.odom.append((float(stamp_s), state))
        self.odom_mark = float(stamp_s)
        return None

    def _jump(self, stamp_s: float, state: np.ndarray) -> str | None:
        """Why ``state`` is a jump from the last accepted odometry (None: plausible, or a
        jumped stream that has agreed with itself for ``reanchor_s``: re-anchored)."""
        last_s, last = self.odom[-1]
        why = check_position_jump((last[0], last[1]), last_s, (state[0], state[1]), stamp_s,
                                  max_speed_mps=self.max_jump_speed)
        if why is None:
            self._jumped = None
            return None
        j = self._jumped
        if j is not None and check_position_jump((j[2][0], j[2][1]), j[1], (state[0], state[1]),
                                                 stamp_s, max_speed_mps=self.max_jump_speed) \
                is None:
            if stamp_s - j[0] >= self.reanchor:
                self._jumped = None
                return None
            self._jumped = (j[0], float(stamp_s), state)
        else:
            self._jumped = (float(stamp_s), float(stamp_s), state)
        return why + f' (taken once the new positions agree for {self.reanchor:g} s)'

    def add_tracks(self, stamp_s: float, tracks, *, error: str | None = None,
                   clock_s: float | None = None) -> str | None:
        """Add tracks ``(n, 7)`` (``error``: the message could not be read; ``tracks`` is
        ignored then); an unstamped message takes the latest odometry stamp. Returns why the
        message was refused, or None."""
        if stamp_s <= 0:
            stamp_s = self.odom_mark if math.isfinite(self.odom_mark) else 0.0
        why = self._future('tracks', stamp_s, clock_s)
        if why is None and stamp_s < self.tracks_mark:
            why = (f'stamp {stamp_s:.6g} s is older than the last tracks '
                   f'({self.tracks_mark:.3f} s)')
        if why is not None:
            return why
        arr, error = _checked(tracks, 7, check_tracks, error)
        self.tracks.append((float(stamp_s), arr))
        self.tracks_mark = float(stamp_s)
        return error

    def add_static(self, stamp_s: float, static, *, error: str | None = None,
                   clock_s: float | None = None) -> str | None:
        """Add static obstacles ``(n, 3)`` to the chart (``error`` as for :meth:`add_tracks`);
        returns why the message was refused, or None. An empty message adds nothing."""
        why = self._future('static obstacles', stamp_s, clock_s)
        if why is not None:
            return why
        arr, error = _checked(static, 3, check_static, error)
        if arr is not None and len(merge_chart(self.charted(), arr)) > MAX_CHART_ISLANDS:
            arr, error = None, f'the chart would hold more than {MAX_CHART_ISLANDS} islands'
        self.static.append((self._effective(stamp_s), arr))
        self.static.sort(key=lambda item: item[0])
        return error

    def charted(self, t: float = math.inf):
        """Every island charted up to ``t`` [s] (the scenario's and every accepted static
        message's), or None when nothing was ever charted."""
        chart = self.chart
        for stamp, arr in self.static:
            if stamp > t + 1e-9:
                break
            if arr is not None:
                chart = merge_chart(chart, arr)
        return chart

    def add_goal(self, stamp_s: float, goal: tuple[float, float], *,
                 frame_id: str = 'map', clock_s: float | None = None) -> str | None:
        """Add a goal; returns why it was refused (frame, non-finite, outside ``bounds``,
        inside a charted island, from the future)."""
        bounds = self.bounds if self.bounds is not None else (-math.inf, math.inf) * 2
        why = check_goal(frame_id, goal, bounds) or self._future('goal', stamp_s, clock_s)
        if why is None:
            chart = self.charted()
            if chart is not None:
                why = goal_in_island(goal, chart, self.safety_distance)
        if why is not None:
            return why
        self.goals.append((self._effective(stamp_s), (float(goal[0]), float(goal[1]))))
        self.goals.sort(key=lambda item: item[0])
        return None

    # --- schedule ---------------------------------------------------------------------
    @staticmethod
    def _latest(buf: list, t: float):
        out = None
        for item in buf:
            if not is_after(item[0], t):
                out = item
            else:
                break
        return out

    @staticmethod
    def _latest_valid(buf: list, t: float, before=None):
        """The latest entry stamped ``<= t`` whose set was not refused (else ``before``)."""
        out = before
        for item in buf:
            if is_after(item[0], t):
                break
            if item[1] is not None:
                out = item
        return out

    @staticmethod
    def _prune(buf: list, t: float) -> None:
        i = 0
        while i + 1 < len(buf) and not is_after(buf[i + 1][0], t):
            i += 1
        del buf[:i]

    def _is_ready(self, t_k: float) -> bool:
        # Once tracks have been seen, always wait for them: a timeout here would make the
        # inputs depend on delivery order across topics (and so break replay).
        if not is_after(self.odom_mark, t_k):
            return False
        if math.isfinite(self.tracks_mark):
            return is_after(self.tracks_mark, t_k)
        return self.odom_mark > t_k + self.input_timeout

    def waiting_for_tracks(self) -> bool:
        """True when the next replan is held up by tracks lagging odometry > input_timeout."""
        if self.next_k is None or not math.isfinite(self.tracks_mark):
            return False
        t_k = self.next_k * self.period
        return not is_after(self.tracks_mark, t_k) and self.odom_mark > t_k + self.input_timeout

    def job_ready(self) -> bool:
        """True when :meth:`next_job` would return a replan now (cheap: the node wakes its
        worker only then, not at every input message)."""
        if not self.odom:
            return False
        k = self.next_k
        if k is None:
            k = first_replan_not_before(self.odom[0][0], self.period)
        return self._is_ready(k * self.period)

    def next_job(self) -> tuple[int, dict] | None:
        """``(k, inputs)`` of the next replan whose inputs are complete, else None.

        ``inputs``: ``t_k``, ``now_s`` (odometry stamp), ``state``, ``tracks`` and
        ``tracks_stamp_s`` (the last valid set), ``tracks_refused`` (the newest one stamped
        ``<= t_k`` was refused), ``static`` (the chart up to ``t_k``, None when nothing was
        ever charted), ``static_refused`` (the newest static message was refused),
        ``goal`` (None when missing).
        """
        if not self.odom:
            return None
        if self.next_k is None:
            self.next_k = first_replan_not_before(self.odom[0][0], self.period)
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
        newest_tracks = self._latest(self.tracks, t_k)
        tracks = self._latest_valid(self.tracks, t_k, self._tracks_valid_pruned)
        newest_static = self._latest(self.static, t_k)
        static_refused = (newest_static[1] is None if newest_static is not None
                          else self._static_refused_pruned)
        static = self.charted(t_k)
        goal = self._latest(self.goals, t_k)
        self._prune(self.odom, t_k)
        self._tracks_valid_pruned = tracks
        self._prune(self.tracks, t_k)
        self._prune(self.goals, t_k)
        # fold the static messages up to t_k into the chart
        self.chart = static
        self._static_refused_pruned = static_refused
        self.static = [item for item in self.static if item[0] > t_k + 1e-9]
        return k, {'t_k': t_k, 'now_s': odom[0], 'state': odom[1],
                   'tracks': None if tracks is None else tracks[1],
                   'tracks_stamp_s': None if tracks is None else tracks[0],
                   'tracks_refused': newest_tracks is not None and newest_tracks[1] is None,
                   'static': static,
                   'static_refused': static_refused,
                   'goal': None if goal is None else goal[1]}
