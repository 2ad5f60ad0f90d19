"""Replan times shared by the planner's schedule and the simulator's lockstep (ROS-free).

Replan ``k`` is for sim time ``t_k = k * period``; its inputs are the first messages
stamped *after* ``t_k``. Both sides decide "after" with :func:`is_after` and its one
epsilon, :data:`AFTER_EPS_S`: the simulator's clock is a sum of ``dt`` steps that drifts
from ``k * dt`` (by ~1e-9 s over hours at 0.05 s) and the planner sees it rounded to the
nanosecond of a header stamp; an epsilon above both and below any step keeps a state
published "at" ``t_k`` on the same side of it for both.

The planner reports each replan on ``/diagnostics`` under the keys below; the simulator's
lockstep reads them back with :func:`replan_report`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = ['AFTER_EPS_S', 'PLAN_START_S', 'PUBLISHED', 'REPLAN_INDEX', 'REPLAN_TIME_S',
           'first_replan_after', 'first_replan_not_before', 'is_after', 'replan_report']

#: [s] a time more than this after ``t_k`` is after it; less, it is at ``t_k`` (above the
#: clock's drift and the nanosecond rounding of stamps, below any simulator step)
AFTER_EPS_S = 1e-6

#: ``/diagnostics`` keys of the planner's status for one replan
REPLAN_INDEX = 'replan_index'   # k
REPLAN_TIME_S = 'replan_time_s'  # t_k [s]
PLAN_START_S = 'plan_start_s'   # the odometry stamp the plan starts at [s]
PUBLISHED = 'published'         # 'True' when this replan published a /plan


def is_after(t: float, t_k: float) -> bool:
    """Whether time ``t`` [s] is after ``t_k`` [s] (by more than :data:`AFTER_EPS_S`)."""
    return t > t_k + AFTER_EPS_S


def first_replan_after(t: float, period: float) -> int:
    """The smallest ``k`` whose ``t_k = k * period`` is after ``t`` (:func:`is_after`)."""
    return math.floor((t + AFTER_EPS_S) / period) + 1


def first_replan_not_before(t: float, period: float) -> int:
    """The smallest ``k`` with ``t`` not after ``t_k = k * period``: the first replan
    whose inputs a message stamped ``t`` can still be part of."""
    return math.ceil((t - AFTER_EPS_S) / period)


def replan_report(values: Mapping[str, str]) -> tuple[int, bool, float] | None:
    """``(k, published, plan start [s])`` from a planner status's key/values, None when it
    does not carry them (e.g. a planner without lockstep support)."""
    try:
        return (int(values[REPLAN_INDEX]), values.get(PUBLISHED) == 'True',
                float(values.get(PLAN_START_S, 'nan')))
    except (KeyError, ValueError):
        return None
