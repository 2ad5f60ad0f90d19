"""FlightPlanner (ROS-free closed-loop layer, SPEC §7): commitment, hysteresis, deviation,
goal changes, flyable output (fillets + the last leg to the goal), parameter validation and
one closed loop with the simulator (no ROS)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.domain import pack_vessels
from usv_interfaces_py.scenario import load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner.errors import ReplannerError
from usv_planner.flight import FlightParams, FlightPlanner, plan_position, vessel_defaults
from usv_planner.replanner import Replanner
from usv_planner.smoothing import clearance_ok, fillet_radii, min_turn_radius, turn_radii

ROOT = Path(__file__).resolve().parent.parent
HEADON = ROOT / 'test' / 'data' / 'headon.yaml'
HEADON_V5 = ROOT / 'config' / 'encounters' / 'headon_v5.yaml'
ITER = 20


def tracks_of(scenario, t: float = 0.0) -> np.ndarray:
    """The scenario's vessels moved at constant velocity to time ``t``, as track rows."""
    rows = []
    for v in scenario.vessels:
        vx, vy = v.speed * math.cos(v.heading), v.speed * math.sin(v.heading)
        rows.append([v.x + vx * t, v.y + vy * t, vx, vy, v.length, v.beam, v.id])
    return np.array(rows, dtype=np.float64).reshape(-1, 7)


def start_state(sc) -> list[float]:
    x, y, h, v = sc.start
    return [x, y, h, v, 0.0, 0.0]


def on_plan_state(path: np.ndarray, t: float) -> list[float]:
    """The USV exactly where the plan ``path`` puts it at ``t``, with the heading and speed
    of the segment it is on."""
    x, y = plan_position(path, t)
    i = min(int(np.searchsorted(path[:, 0], t, side='right')), len(path) - 1)
    return [x, y, float(path[i, 3]), float(path[i, 4]), 0.0, 0.0]


@pytest.fixture(scope='module')
def headon():
    return load_scenario(HEADON)


@pytest.fixture(scope='module')
def headon_v5():
    return load_scenario(HEADON_V5)


@pytest.fixture(scope='module')
def defaults(headon_v5):
    """(margin [m], fillet radius [m]) of the scenario's vessel."""
    return vessel_defaults(load_vessel_params(vessel_params_path(headon_v5)))


@pytest.fixture(scope='module', autouse=True)
def _compiled(headon_v5):
    Replanner(headon_v5, iterations_per_replan=2, seed=0).warmup()


def planner(sc, defaults, *, seed: int = 3, **flight) -> FlightPlanner:
    margin, radius = defaults
    flight.setdefault('turn_radius_m', radius)
    rp = Replanner(sc, iterations_per_replan=ITER, seed=seed, margin_m=margin)
    return FlightPlanner(rp, FlightParams(**flight))


def assert_starts_at_state(sc, path: np.ndarray, state) -> None:
    """A plan from the USV's state starts at the grid node nearest the USV (the Replanner
    plans from grid nodes: ``Problem.node_of`` rounds to the nearest one), or at the USV
    itself when a straight lead-out leg replaces the first grid rows (``flight._lead_out``)."""
    x0, _, y0, _ = sc.bounds
    res = sc.grid_resolution
    node = [x0 + res * round((state[0] - x0) / res), y0 + res * round((state[1] - y0) / res)]
    start = path[0, 1:3].tolist()
    assert start == pytest.approx(node, abs=1e-9) or \
        start == pytest.approx([state[0], state[1]], abs=1e-9), (start, node, state[:2])
    assert abs(path[0, 1] - state[0]) <= 0.5 * res and abs(path[0, 2] - state[1]) <= 0.5 * res


def moving_speeds_consistent(path: np.ndarray) -> None:
    seg = np.hypot(np.diff(path[:, 1]), np.diff(path[:, 2]))
    dt = np.diff(path[:, 0])
    moving = seg > 1e-6
    assert moving.sum() >= 2
    assert np.all(dt[moving] > 0)
    np.testing.assert_allclose(seg[moving] / dt[moving], path[1:, 4][moving], rtol=1e-9)


# --- 1. first replan ---------------------------------------------------------------------
@pytest.mark.parametrize('which, now', [('headon', 10.0), ('headon_v5', 0.0)])
def test_first_replan_plans_from_state_and_is_flyable(which, now, request, defaults):
    sc = request.getfixturevalue(which)
    fp = planner(sc, defaults)
    state = start_state(sc)
    fl = fp.replan(now, state, tracks_of(sc, now), None, sc.goal, index=0)
    assert fl.ok, fl.error
    assert fl.result.ok and not fl.committed and not fl.kept and fl.outcome == 'nominal'
    assert fl.result.now_s == now
    # nothing committed before it: the optimizer's rows, but from the USV itself, straight to
    # one of them (the lead-out), the later ones as they were, moved by one time shift
    j = len(fl.result.path) - len(fl.grid) + 1
    assert fl.grid[0, 1:3].tolist() == state[:2] and fl.grid[0, 0] == now
    np.testing.assert_array_equal(fl.grid[1:, 1:], fl.result.path[j:, 1:])
    shift = fl.grid[1:, 0] - fl.result.path[j:, 0]
    np.testing.assert_allclose(shift, shift[0], atol=1e-9)
    assert fl.path[0, 0] == pytest.approx(now, abs=1e-9)
    assert fl.path[0, 1:3].tolist() == state[:2]
    assert math.hypot(fl.path[-1, 1] - sc.goal[0], fl.path[-1, 2] - sc.goal[1]) <= 1e-6
    assert np.all(np.diff(fl.path[:, 0]) >= 0)
    moving_speeds_consistent(fl.path)
    assert fp.current is fl
    # fillets: the tightest turn of the path is no tighter than the fillets the grid allows
    _, radius = defaults
    fr = fillet_radii(fl.grid, radius)
    assert np.isfinite(fr).any(), 'the grid path has corners (so fillets were built)'
    assert fl.corners_kept == 0
    assert min_turn_radius(fl.path) >= fr[np.isfinite(fr)].min() * (1 - 1e-9)
    assert min_turn_radius(fl.path) < math.inf
    assert len(fl.path) > len(fl.grid)  # arcs were sampled


def test_final_leg_to_an_off_grid_goal_reaches_it(headon_v5, defaults):
    """A goal off the grid: the optimizer ends at a grid point near it, the path at it."""
    sc, goal = headon_v5, (5450.0, 2040.0)
    fl = planner(sc, defaults).replan(0.0, start_state(sc), tracks_of(sc), None, goal, index=0)
    assert fl.ok, fl.error
    assert math.hypot(fl.grid[-1, 1] - goal[0], fl.grid[-1, 2] - goal[1]) > 1.0
    assert math.hypot(fl.path[-1, 1] - goal[0], fl.path[-1, 2] - goal[1]) <= 1e-6
    assert fl.path[-1, 0] > fl.path[-2, 0]
    moving_speeds_consistent(fl.path)


@pytest.mark.parametrize('goal', [(5450.0, 2040.0), (5530.0, 1960.0)])
def test_final_leg_to_an_off_grid_goal_is_curvature_bounded(headon_v5, defaults, goal):
    sc = headon_v5
    _, radius = defaults
    fl = planner(sc, defaults).replan(0.0, start_state(sc), tracks_of(sc), None, goal, index=0)
    assert fl.ok, fl.error
    assert math.hypot(fl.path[-1, 1] - goal[0], fl.path[-1, 2] - goal[1]) <= 1e-6
    # the leg to the goal is smoothed with the grid rows: its corner gets a fillet too, as
    # large as the legs allow (the same rule as every other corner)
    legs = np.vstack([fl.grid, [[fl.path[-1, 0], goal[0], goal[1], 0.0, fl.path[-1, 4]]]])
    fr = fillet_radii(legs, radius)
    bound = min(radius, fr[np.isfinite(fr)].min()) if np.isfinite(fr).any() else radius
    assert fl.corners_kept > 0 or min_turn_radius(fl.path) >= bound * (1 - 1e-9), (
        f'turn radii at the end {turn_radii(fl.path)[-3:]}, fillet radius {radius}')


def _last_straight_m(path: np.ndarray) -> float:
    """Length of the path's last straight piece: back from the goal over the rows that keep
    the last segment's heading (1e-6 rad)."""
    head = np.arctan2(np.diff(path[:, 2]), np.diff(path[:, 1]))
    i = len(head) - 1
    while i > 0 and abs((head[i - 1] - head[-1] + math.pi) % (2 * math.pi) - math.pi) < 1e-6:
        i -= 1
    return float(math.hypot(path[-1, 1] - path[i, 1], path[-1, 2] - path[i, 2]))


@pytest.mark.parametrize('goal', [(5450.0, 2040.0), (5530.0, 1960.0)])
def test_final_approach_is_straight_for_more_than_a_fillet_radius(headon_v5, defaults, goal):
    """The grid rows near an off-grid goal give way to one straight leg from farther than
    two fillet radii out, so the ship is on the line when it gets there; with
    final_leg_factor 0 (only the last grid point joins the goal) the straight is shorter."""
    sc = headon_v5
    _, radius = defaults
    fl = planner(sc, defaults).replan(0.0, start_state(sc), tracks_of(sc), None, goal, index=0)
    assert fl.ok, fl.error
    assert math.hypot(fl.path[-1, 1] - goal[0], fl.path[-1, 2] - goal[1]) <= 1e-6
    assert _last_straight_m(fl.path) >= radius, _last_straight_m(fl.path)
    old = planner(sc, defaults, final_leg_factor=0.0).replan(
        0.0, start_state(sc), tracks_of(sc), None, goal, index=0)
    assert _last_straight_m(old.path) < _last_straight_m(fl.path)


def _straight_rows(n: int, res: float = 100.0) -> np.ndarray:
    """n + 1 grid rows east along y = 0 at 5 m/s from t = 0."""
    x = res * np.arange(n + 1, dtype=float)
    return np.column_stack([x / 5.0, x, np.zeros(n + 1), np.zeros(n + 1), np.full(n + 1, 5.0)])


def test_final_approach_never_drops_the_committed_rows_and_falls_back_when_blocked(headon_v5):
    from dataclasses import replace as dc_replace

    from usv_planner.flight import _Clearance, _to_goal

    path, goal = _straight_rows(10), (1050.0, 80.0)
    free = _Clearance.of_scenario(dc_replace(headon_v5, vessels=(),
                                             static_obstacles=np.zeros((0, 3))), 0.0)
    out = _to_goal(path, goal, free, final_leg_m=424.0)
    # the rows past the last one farther than 424 m (x = 600) are replaced by one leg
    np.testing.assert_array_equal(out[:-1], path[:7])
    assert out[-1, 1:3].tolist() == list(goal)
    assert out[-1, 0] == pytest.approx(path[6, 0] + math.hypot(450.0, 80.0) / 5.0)
    # committed rows (0..keep) stay, however near the goal
    out = _to_goal(path, goal, free, final_leg_m=424.0, keep=8)
    np.testing.assert_array_equal(out[:-1], path[:9])
    # final_leg_m = 0: only the last grid point joins the goal (the behaviour before)
    np.testing.assert_array_equal(_to_goal(path, goal, free)[:-1], path)
    # an island across the long leg: the next row whose leg keeps clear is taken
    island = np.array([[800.0, 50.0, 30.0]])
    blocked = _Clearance.of_scenario(dc_replace(headon_v5, vessels=(), static_obstacles=island),
                                     0.0)
    out = _to_goal(path, goal, blocked, final_leg_m=424.0)
    assert blocked.clear(out[-2:]) and len(out) > 8


def test_a_plan_from_the_state_leaves_the_usv_on_a_straight_leg(headon_v5):
    """The optimizer starts at the grid node nearest the USV along the grid direction nearest
    its heading; the flight leaves from the USV itself, straight to the farthest row within
    5 cells whose leg passes the rows it replaces within half a cell, the later rows moved by
    the time that leg gains. A USV 30 m to starboard of its grid line on a heading 9 deg to
    starboard of it (random worlds, where the grid line read as a first turn to port): it
    flies straight on to the row 400 m ahead, not to port."""
    from dataclasses import replace as dc_replace

    from usv_planner.flight import _Clearance, _lead_out

    rows = _straight_rows(10)
    rows[5:, 2] = -np.arange(1, 7) * 100.0  # then 45 deg to starboard
    rows[5:, 1] = 400.0 + np.arange(1, 7) * 100.0
    free = _Clearance.of_scenario(dc_replace(headon_v5, vessels=(),
                                             static_obstacles=np.zeros((0, 3))), 0.0)
    origin = (20.0, -30.0)
    out = _lead_out(rows, origin, free, 100.0)
    assert out[0, 1:3].tolist() == list(origin) and out[0, 0] == 0.0
    np.testing.assert_array_equal(out[1:, 1:], rows[4:, 1:])  # straight to x = 400
    gained = math.hypot(380.0, 30.0) / 5.0 - rows[4, 0]
    np.testing.assert_allclose(out[1:, 0], rows[4:, 0] + gained)
    assert math.degrees(out[0, 3]) == pytest.approx(math.degrees(math.atan2(30.0, 380.0)))
    # a row 80 m off the line is not cut past: the leg ends at it
    bent = rows.copy()
    bent[2, 2] = 80.0
    out = _lead_out(bent, (0.0, 0.0), free, 100.0)
    assert len(out) == len(bent) - 1 and out[1, 1:3].tolist() == [200.0, 80.0]
    # an island across the leg: the farthest row whose leg keeps clear
    island = np.array([[300.0, -60.0, 20.0]])
    blocked = _Clearance.of_scenario(dc_replace(headon_v5, vessels=(), static_obstacles=island),
                                     0.0)
    out = _lead_out(rows, (0.0, -30.0), blocked, 100.0)
    assert blocked.clear(out[:2]) and out[1, 1] < 400.0
    # a speed change inside the reach: the leg ends before it
    slow = rows.copy()
    slow[3:, 4] = 2.5
    out = _lead_out(slow, origin, free, 100.0)
    assert out[1, 1:3].tolist() == [200.0, 0.0]


def test_repeated_rows_are_dropped_but_stops_stay():
    from usv_planner.flight import _drop_repeats

    p = np.array([[0.0, 0.0, 0.0, 0.0, 5.0],
                  [0.0, 0.0, 0.0, 0.1, 5.0],       # repeats the start: dropped
                  [20.0, 100.0, 0.0, 0.0, 5.0],
                  [20.0, 100.0, 0.0, 1.5, 5.0],    # repeat: the later row (heading) stays
                  [40.0, 100.0, 0.0, 1.5, 0.0],    # a stop: same place, later stamp
                  [60.0, 100.0, 100.0, 1.5, 5.0],
                  [60.0, 100.0, 100.0, 1.5, 5.0]])  # the goal, repeated: one stays
    out = _drop_repeats(p)
    np.testing.assert_array_equal(out, p[[0, 3, 4, 6]])


def test_a_repeat_a_few_mm_off_is_refused_by_the_simulator_node_and_dropped_by_flight():
    """Found over DDS: on untuned world 115 the first two plans had two poses 0.00 m apart
    (printed to cm) at one stamp and the simulator node refused them, so the USV waited at
    its start for 47 s; the in-process bench, which skipped the wire, did not see it (it now
    sends plans through the same conversion and check)."""
    from usv_interfaces_py.convert import array_to_path, sec_to_stamp
    from usv_planner.flight import _drop_repeats
    from usv_sim.node import plan_rows_from_path
    from usv_sim.simulation import PlanError

    p = np.array([[0.0, 0.0, 0.0, 0.0, 5.0],
                  [20.0, 100.0, 0.0, 0.0, 5.0],
                  [20.0, 100.004, 0.0, 1.5, 5.0],
                  [40.0, 100.0, 100.0, 1.5, 5.0]])
    with pytest.raises(PlanError, match='same stamp'):
        plan_rows_from_path(array_to_path(p, stamp=sec_to_stamp(0.0)))
    rows = plan_rows_from_path(array_to_path(_drop_repeats(p), stamp=sec_to_stamp(0.0)))
    assert len(rows) == 3


# --- 2. commitment ---------------------------------------------------------------------------
def test_commitment_keeps_the_committed_part(headon_v5, defaults):
    sc = headon_v5
    horizon = 40.0
    fp = planner(sc, defaults, commit_horizon_s=horizon)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    assert fl.ok
    n_replaced = 0
    for k in range(1, 6):
        now = 20.0 * k
        old = fl
        fl = fp.replan(now, on_plan_state(old.path, now), tracks_of(sc, now), None, sc.goal,
                       index=k)
        assert fl.ok, fl.error
        assert fl.kept or fl.committed
        assert fl.deviation_m == pytest.approx(0.0, abs=1e-9)
        c = int(np.flatnonzero(old.grid[:, 0] >= now + horizon)[0])
        assert fl.result.now_s == old.grid[c, 0]
        if fl.kept:
            assert fl.path is old.path and fl.grid is old.grid
            continue
        n_replaced += 1
        first = int(np.searchsorted(old.grid[:, 0], now, side='right')) - 1
        head = fl.grid[fl.grid[:, 0] <= old.grid[c, 0]]
        np.testing.assert_array_equal(head, old.grid[first:c + 1])
        np.testing.assert_array_equal(fl.result.path[0, :3], old.grid[c, :3])
        np.testing.assert_array_equal(fl.grid[len(head) - 1:], fl.result.path)
        # the published path starts on the plan in force, at or before now, and ends at goal
        assert fl.path[0, 0] <= now
        np.testing.assert_array_equal(fl.path[0, :3], old.grid[first, :3])
        assert math.hypot(fl.path[-1, 1] - sc.goal[0], fl.path[-1, 2] - sc.goal[1]) <= 1e-6
        assert np.all(np.diff(fl.path[:, 0]) >= 0)
        moving_speeds_consistent(fl.path)
    assert n_replaced >= 1, 'no committed replacement happened: the check above never ran'


def test_less_than_the_horizon_left_keeps_the_plan(headon_v5, defaults):
    sc = headon_v5
    fp = planner(sc, defaults)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    now = float(fl.grid[-1, 0]) - 10.0
    now = min(now, float(fl.path[-1, 0]) - 1.0)
    fl2 = fp.replan(now, on_plan_state(fl.path, now), tracks_of(sc, now), None, sc.goal,
                    index=1)
    assert fl2.kept and fl2.ok and fl2.outcome == 'kept'
    assert fl2.path is fl.path
    assert 'commit horizon' in (fl2.result.error or '')


# --- 3. hysteresis ---------------------------------------------------------------------------
def test_hysteresis_keeps_the_plan_in_force(headon_v5, defaults):
    """Without COLREG roles: a plan made under other roles (here the head-on's port guard,
    which ends as the USV alters to starboard) has no claim to hysteresis
    (:func:`test_a_plan_made_under_other_roles_has_no_hysteresis`)."""
    sc = headon_v5
    fp = planner(sc, defaults, replace_margin=1e9, colregs=False)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    for k in range(1, 4):
        now = 20.0 * k
        fl2 = fp.replan(now, on_plan_state(fl.path, now), tracks_of(sc, now), None, sc.goal,
                        index=k)
        assert fl2.kept and fl2.outcome == 'kept', fl2.result.error
        assert fl2.result.ok  # a new plan was found, and still not taken
        np.testing.assert_array_equal(fl2.path, fl.path)
        np.testing.assert_array_equal(fl2.grid, fl.grid)
        assert fp.current is fl2


def test_a_plan_made_under_other_roles_has_no_hysteresis(headon_v5, defaults):
    """Head-on: the first plan is made with the port guard; 20 s later the USV has altered to
    starboard, the guard has ended, and a better plan replaces the one in force however large
    the replace margin."""
    sc = headon_v5
    fp = planner(sc, defaults, replace_margin=1e9)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    assert fl.roles.by_id == {1: 'head_on_wide'} and len(fl.roles.extra) == 1
    fl2 = fp.replan(20.0, on_plan_state(fl.path, 20.0), tracks_of(sc, 20.0), None, sc.goal,
                    index=1)
    assert fl2.roles.by_id == {1: 'head_on_wide'} and fl2.roles.extra == ()
    assert fl2.outcome == 'committed' and not fl2.kept


@pytest.mark.parametrize('replace_margin', [0.0, 1e9])
def test_infeasible_plan_in_force_is_replaced(headon_v5, defaults, replace_margin):
    """With a margin no new plan can beat (1e9), only the broken plan in force replaces."""
    sc = headon_v5
    horizon, now = 40.0, 20.0
    fp = planner(sc, defaults, replace_margin=replace_margin, commit_horizon_s=horizon)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    assert fl.ok
    # a slow vessel (0.5 m/s northward) on the old grid path ~300 s after the commit point
    j = int(np.flatnonzero(fl.grid[:, 0] >= now + horizon + 300.0)[0])
    tj, px, py = fl.grid[j, :3]
    vy = 0.5
    blocker = [px, py - vy * (tj - now), 0.0, vy, 150.0, 25.0, 99]
    tracks = np.vstack([tracks_of(sc, now), blocker])
    fl2 = fp.replan(now, on_plan_state(fl.path, now), tracks, None, sc.goal, index=1)
    assert fl2.ok, fl2.error
    assert fl2.committed and not fl2.kept and fl2.outcome == 'committed'
    res = fl2.result
    c = int(np.flatnonzero(fl.grid[:, 0] >= now + horizon)[0])
    assert res.now_s == fl.grid[c, 0]
    rp = fp.replanner
    # the premise: the plan in force broke on the new inputs
    assert rp.evaluate(res.scenario, fl.grid[c:])[1] is False
    # the new one is clear: the optimizer's check ...
    obj, ok = rp.evaluate(res.scenario, res.path)
    assert ok and obj == pytest.approx(res.objective, rel=1e-9)
    assert rp.evaluate(res.scenario, fl2.grid[fl2.grid[:, 0] >= res.now_s])[1] is True
    # ... and the published path, sampled, keeps out of every red zone (the blocker's too)
    d = res.scenario.ship_domain
    zone_p = np.array([d.p_red, d.p_blue, d.p_green])
    packed = pack_vessels(res.scenario.vessels, d)
    args = (res.scenario.static_obstacles, d.usv_safety_distance, packed, zone_p,
            d.blue_scale ** 2, d.green_scale ** 2)
    assert not clearance_ok(fl.grid[c:], *args, t_offset=res.start_s).all()
    after = fl2.path[fl2.path[:, 0] >= res.now_s]
    assert clearance_ok(after, *args, t_offset=res.start_s).all()


# --- 4. deviation ----------------------------------------------------------------------------
def test_off_the_plan_replans_from_the_state(headon_v5, defaults):
    sc = headon_v5
    fp = planner(sc, defaults, deviation_m=150.0)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    now = 20.0
    st = on_plan_state(fl.path, now)
    px, py = st[0], st[1]
    st[1] += 400.0  # 400 m north of the plan
    fl2 = fp.replan(now, st, tracks_of(sc, now), None, sc.goal, index=1)
    assert fl2.ok, fl2.error
    assert not fl2.committed and not fl2.kept
    assert fl2.deviation_m == pytest.approx(math.hypot(st[0] - px, st[1] - py), abs=1e-6)
    assert fl2.deviation_m > fp.params.deviation_m
    assert fl2.result.now_s == now
    assert fl2.path[0, 0] == pytest.approx(now, abs=1e-9)
    assert_starts_at_state(sc, fl2.path, st)
    assert math.hypot(fl2.path[-1, 1] - sc.goal[0], fl2.path[-1, 2] - sc.goal[1]) <= 1e-6


# --- 5. goal change --------------------------------------------------------------------------
def test_new_goal_replans_from_the_state(headon_v5, defaults):
    sc = headon_v5
    fp = planner(sc, defaults)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    now, goal = 20.0, (5000.0, 3050.0)
    st = on_plan_state(fl.path, now)
    fl2 = fp.replan(now, st, tracks_of(sc, now), None, goal, index=1)
    assert fl2.ok, fl2.error
    assert not fl2.committed and not fl2.kept
    assert fl2.result.now_s == now
    assert_starts_at_state(sc, fl2.path, st)
    assert math.hypot(fl2.path[-1, 1] - goal[0], fl2.path[-1, 2] - goal[1]) <= 1e-6
    # the new goal is the one in force now: the next on-plan replan commits to it
    now2 = 40.0
    fl3 = fp.replan(now2, on_plan_state(fl2.path, now2), tracks_of(sc, now2), None, goal,
                    index=2)
    assert fl3.ok and (fl3.kept or fl3.committed)
    assert math.hypot(fl3.path[-1, 1] - goal[0], fl3.path[-1, 2] - goal[1]) <= 1e-6


# --- 6. no commitment ------------------------------------------------------------------------
def test_commit_horizon_zero_always_plans_from_the_state(headon_v5, defaults):
    sc = headon_v5
    fp = planner(sc, defaults, commit_horizon_s=0.0)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    for k in range(1, 5):
        now = 20.0 * k
        st = on_plan_state(fl.path, now)
        fl = fp.replan(now, st, tracks_of(sc, now), None, sc.goal, index=k)
        assert fl.ok, fl.error
        assert not fl.committed and not fl.kept
        assert fl.result.now_s == now
        assert fl.path[0, 0] == pytest.approx(now, abs=1e-9)
        assert_starts_at_state(sc, fl.path, st)


# --- 7. no smoothing -------------------------------------------------------------------------
@pytest.mark.parametrize('goal, extra', [(None, 0), ((5450.0, 2040.0), 1)])
def test_turn_radius_zero_publishes_the_grid_path(headon_v5, defaults, goal, extra):
    sc = headon_v5
    goal = sc.goal if goal is None else goal
    fp = planner(sc, defaults, turn_radius_m=0.0)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, goal, index=0)
    flights = [fl]
    for k in range(1, 3):
        now = 20.0 * k
        fl = fp.replan(now, on_plan_state(fl.path, now), tracks_of(sc, now), None, goal,
                       index=k)
        flights.append(fl)
    assert any(f.committed and not f.kept for f in flights[1:]) or all(
        f.kept for f in flights[1:])
    for f in flights:
        assert f.ok and f.corners_kept == 0
        n = len(f.grid)
        assert len(f.path) == n + extra
        np.testing.assert_array_equal(f.path[:n], f.grid)
        assert math.hypot(f.path[-1, 1] - goal[0], f.path[-1, 2] - goal[1]) <= 1e-6


# --- 8. parameters ---------------------------------------------------------------------------
@pytest.mark.parametrize('name', ['commit_horizon_s', 'replace_margin', 'deviation_m',
                                  'turn_radius_m', 'spacing_m', 'final_leg_factor'])
@pytest.mark.parametrize('value', [-1.0, math.nan, math.inf])
def test_flight_params_reject_bad_values(name, value):
    with pytest.raises(ReplannerError, match=name):
        FlightParams(**{name: value})


def test_flight_params_accept_zero_and_reject_zero_spacing():
    p = FlightParams(commit_horizon_s=0.0, replace_margin=0.0, deviation_m=0.0,
                     turn_radius_m=0.0)
    assert (p.commit_horizon_s, p.replace_margin, p.deviation_m, p.turn_radius_m) == (0,) * 4
    with pytest.raises(ReplannerError, match='spacing_m'):
        FlightParams(spacing_m=0.0)


def test_vessel_defaults(headon_v5, defaults):
    from usv_planner.flight import TRACKING_ALLOWANCE_M, TURN_RADIUS_FACTOR
    from usv_sim.manoeuvring import steady_turn_radius
    params = load_vessel_params(vessel_params_path(headon_v5))
    margin, radius = defaults
    assert margin == pytest.approx(0.5 * params.length * params.scale_lambda
                                   + TRACKING_ALLOWANCE_M)
    assert radius == pytest.approx(TURN_RADIUS_FACTOR * steady_turn_radius(params, 5.0))
    assert margin > TRACKING_ALLOWANCE_M and radius > 0


# --- 9. closed loop --------------------------------------------------------------------------
@pytest.mark.slow  # a 2500 s closed loop in-process
def test_closed_loop_headon_v5_is_safe(headon_v5, defaults):
    from usv_sim.simulation import Simulation

    sc = headon_v5
    params = load_vessel_params(vessel_params_path(sc))
    sim = Simulation(sc, params)
    fp = planner(sc, defaults, seed=0)
    k = replaced = 0
    while sim.time < 2500.0 and not sim.encounters.reached_goal:
        fl = fp.replan(sim.time, [*sim.pose, *sim.body_velocity], sim.planner_tracks(), None,
                       sc.goal, index=k)
        k += 1
        if fl.ok and not fl.kept:
            sim.set_plan(fl.path)
            replaced += 1
        for _ in range(400):
            sim.step()
            if sim.encounters.reached_goal:
                break
    s = sim.summary()
    assert s['reached_goal'], s
    assert s['safe'], {c: s[c] for c in ('collisions', 'groundings', 'margin_intrusions',
                                         'red_zone_entries')}
    assert replaced >= 1 and k > replaced  # plans were published, and some kept


def test_no_plan_keeps_the_plan_in_force_and_says_so(headon_v5, defaults):
    """A replan that finds nothing (here: no goal) is the outcome no_plan; the plan in force
    stays in force, and the next good replan goes on from it."""
    sc = headon_v5
    fp = planner(sc, defaults)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    assert fl.ok and fl.outcome == 'nominal'
    none = fp.replan(20.0, on_plan_state(fl.path, 20.0), tracks_of(sc, 20.0), None, None,
                     index=1)
    assert not none.ok and none.outcome == 'no_plan' and fp.current is fl


# --- 7. COLREG roles: a held stand-on keeps its speed -------------------------------------
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_a_held_stand_on_plan_keeps_course_and_speed(defaults, seed):
    """Crossing from port, the USV at 5 m/s: while it holds (the vessel is expected to give
    way), the plan flies 5 m/s throughout (without the hold it slowed to its 2.5 m/s cruise,
    a speed change the judge's Rule 17 score counts as a manoeuvre)."""
    from usv_interfaces_py.colregs import ROLE_HOLD
    sc = load_scenario(ROOT / 'config' / 'encounters' / 'crossing_port_v2p5.yaml')
    fp = planner(sc, defaults, seed=seed)
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    assert fl.ok and fl.roles.by_id == {1: ROLE_HOLD} and fl.roles.speed_mode == 2
    assert np.all(fl.grid[1:, 4] == 5.0), np.unique(fl.grid[1:, 4])
    assert np.all(fl.path[1:, 4] == 5.0)


def test_roles_that_leave_only_a_fallback_plan_are_relaxed(headon_v5, defaults):
    """Safety before seamanship: when the roles' guards leave only an escape or least-risk
    plan, the replan plans without them (``Roles.relaxed``) and flies that plan when it is a
    nominal one. Here a strip laid over the USV's start (a guard the USV is inside of) leaves
    only an escape; without it the plan is nominal."""
    from usv_planner.colregs import PortGuard, Roles
    sc = headon_v5
    x, y, h, _ = sc.start
    strip = PortGuard(x - 500.0 * math.cos(h), y - 500.0 * math.sin(h), h, 1500.0, -200.0,
                      400.0).vessel(-1)
    strict = Roles({}, (strip,), max_mode=2)
    fp = planner(sc, defaults)
    res = fp.replanner.plan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0,
                            roles=strict)
    assert res.ok and res.fallback, res.fallback  # the strict roles alone: a fallback
    fp.role_keeper.planning_roles = lambda: strict  # the roles this replan is handed
    fp.compliance = None  # the check of the rules after it: test_compliance.py
    fl = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    assert fl.ok and fl.outcome == 'nominal', fl.outcome
    assert fl.roles == strict.relaxed() and fl.roles.extra == () and fl.roles.max_mode is None


def test_a_replan_at_more_effort_runs_that_many_times_the_iterations(headon_v5, defaults):
    fp = planner(headon_v5, defaults)
    sc = headon_v5
    one = fp.replanner.plan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    four = fp.replanner.plan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0,
                             effort=4)
    assert one.ok and four.ok
    assert one.iterations == ITER and four.iterations == 4 * ITER
    for bad in (0, -1):
        with pytest.raises(ReplannerError, match='effort'):
            fp.replanner.plan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, effort=bad)


@pytest.mark.parametrize('seed', [8, 9, 12])
def test_the_roles_are_searched_harder_before_they_are_relaxed(defaults, seed, monkeypatch):
    """The suite's 8 m/s crosser from starboard: at 50 iterations the give-way role's plan
    (passing astern) was missed at t = 0 in these seeds, the replan relaxed the roles to the
    port guard alone, and the USV crossed ahead of the vessel's bow (the judge's ``ahead``).
    At four times the iterations the role's own plan is found and flown. (With the port guard
    along the course: turned to starboard, the guard finds the role's plan at 50 already.)"""
    from usv_interfaces_py.colregs import GIVE_WAY
    from usv_planner import flight
    from usv_planner.colregs import RoleKeeper
    monkeypatch.setattr(RoleKeeper, '_turned', lambda self, enc: False)
    monkeypatch.setattr(flight, 'WAITS_S', ())  # no stop either (it keeps the roles too)
    sc = load_scenario(ROOT / 'config' / 'encounters' / 'fast_crosser_v2p5.yaml')
    margin, radius = defaults
    shipped = flight.RETRY_EFFORT
    assert shipped > 1

    def first(effort: int):
        monkeypatch.setattr(flight, 'RETRY_EFFORT', effort)
        rp = Replanner(sc, iterations_per_replan=50, seed=seed, margin_m=margin)
        fp = FlightPlanner(rp, FlightParams(turn_radius_m=radius))
        return fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)

    once = first(1)
    assert once.ok and once.roles.by_id == {}, once.roles.describe()  # relaxed at 50
    harder = first(shipped)
    assert harder.ok and harder.outcome == 'nominal'
    assert harder.roles.by_id == {1: GIVE_WAY}, harder.roles.describe()


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def test_a_give_way_without_a_plan_clear_of_the_domain_stops_before_the_rules_are_dropped(
        defaults, monkeypatch):
    """Random world 5's start: a 284 m ship crossing from starboard at 6.8 m/s, 1.2 km off,
    on the course the goal lies on. No plan turning to starboard keeps out of its domain; the
    relaxed roles turned to port ahead of it (the judge's ``port_first``). The replan gives way
    by stopping (Rule 8(e)): the USV brakes, waits where the braking ends with the port guard
    still in force, then goes on."""
    from usv_planner import flight
    sc = load_scenario(ROOT / 'test' / 'data' / 'give_way_stop.yaml')
    x, y, h, u = sc.start
    fl = planner(sc, defaults).replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal,
                                      index=0)
    assert fl.ok and fl.outcome == 'nominal'
    assert fl.roles.strict and len(fl.roles.extra) == 1, fl.roles.describe()  # the guard
    assert any(w.startswith('gives way by stopping') for w in fl.result.warnings)
    p = fl.path
    d = flight.brake_distance(u)
    assert d == pytest.approx(75.0)
    assert p[0, 1:3] == pytest.approx([x + d * math.cos(h), y + d * math.sin(h)])
    assert p[0, 0] == 0.0 and p[1, 0] in flight.WAITS_S
    assert p[1, 1:3] == pytest.approx(p[0, 1:3]) and p[1, 4] == 0.0
    assert _wrap(math.atan2(p[2, 2] - p[1, 2], p[2, 1] - p[1, 1]) - h) < 0.0  # to starboard
    # the stop stays through the replans from the commit point while it holds
    fp = planner(sc, defaults)
    first = fp.replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal, index=0)
    again = fp.replan(20.0, [*first.path[0, 1:4], 0.5, 0.0, 0.0], tracks_of(sc, 20.0), None,
                      sc.goal, index=1)
    assert again.ok and again.outcome in ('kept', 'committed'), again.outcome
    stop = again.path[(again.path[:, 0] >= 20.0) & (again.path[:, 0] <= first.path[1, 0])]
    assert len(stop) and np.allclose(stop[:, 1:3], first.path[0, 1:3])
    # without the stop the roles were relaxed and the plan turned to port
    monkeypatch.setattr(flight, 'WAITS_S', ())
    free = planner(sc, defaults).replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal,
                                        index=0)
    assert free.ok and free.roles == fl.roles.relaxed()
    assert _wrap(free.path[2, 3] - h) > math.radians(10.0)


def test_the_simulated_usv_stops_where_the_stop_plan_says_and_waits_there(defaults):
    """The stop of :meth:`FlightPlanner._wait` flown by the simulator: CyberShip II at 5 m/s
    brakes to rest within a few metres of the stop (``brake_distance`` measured so) and is
    still there when the wait ends."""
    from usv_sim.simulation import Simulation
    sc = load_scenario(ROOT / 'test' / 'data' / 'give_way_stop.yaml')
    fl = planner(sc, defaults).replan(0.0, start_state(sc), tracks_of(sc), None, sc.goal,
                                      index=0)
    p = fl.path
    sim = Simulation(sc, load_vessel_params(vessel_params_path(sc)))
    sim.set_plan(p)
    sim.advance(int(round((p[1, 0] - 1.0) / sim.dt)))
    assert math.hypot(*(sim.pose[:2] - p[0, 1:3])) < 10.0
    assert abs(sim.body_velocity[0]) < 0.05
