"""#10: the cost model's readings, each against a value worked out by hand, with the first
reading still selectable (turn energy, deposits per point, islands' zones, eq. 21's D)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from usv_interfaces_py.domain import V_A, V_C, pack_vessels
from usv_interfaces_py.scenario import TURN_ENERGY_J_PER_DEG, Vessel
from usv_planner import _kernels as K
from usv_planner import cost
from usv_planner.cost import C_ENERGY, C_PICI
from usv_planner.optimizers import Steps, evaluate_steps
from usv_planner.problem import build_problem

from test_kernels_vs_reference import ENERGY, small_scenario


def _steps(problem, moves):
    """Rows from the start: (direction, mode) per step; a stop keeps node and direction."""
    ny = problem.ny
    node, dirs, modes = [int(problem.ip[K.I_START])], [int(problem.ip[K.I_START_DIR])], [2]
    for d, mo in moves:
        if mo == 0:
            node.append(node[-1])
            dirs.append(dirs[-1])
            modes.append(0)
        else:
            node.append(node[-1] + int(problem.offsets[d]))
            dirs.append(d)
            modes.append(mo)
    assert ny > 0
    return Steps(np.array(node), np.array(dirs), np.array(modes))


def test_turns_cost_energy_per_degree_of_heading_change():
    """Item 2: a turn adds turn_energy[mode] x its degrees; with zeros (the first reading)
    the same path's energy is the straight-surge sum."""
    sc = small_scenario(turn_energy=[0.0, 1.0e3, 2.0e3, 3.0e3])
    with_turns = build_problem(sc, energy=ENERGY)
    free = build_problem(sc.with_optimizer(turn_energy=(0.0, 0.0, 0.0, 0.0)), energy=ENERGY)
    # east, then one 26.57-degree step left (direction 1) at mode 2, then back east at mode 3
    steps = _steps(with_turns, [(0, 2), (1, 2), (0, 3), (0, 1)])
    c_turn, _ = evaluate_steps(with_turns, steps)
    c_free, _ = evaluate_steps(free, steps)
    deg = math.degrees(math.atan2(1, 2))
    assert c_turn[C_ENERGY] - c_free[C_ENERGY] == pytest.approx(2.0e3 * deg + 3.0e3 * deg)


def test_default_turn_energy_is_the_measured_table():
    assert TURN_ENERGY_J_PER_DEG[0] == 0.0
    assert all(a < b for a, b in zip(TURN_ENERGY_J_PER_DEG[1:], TURN_ENERGY_J_PER_DEG[2:]))


@pytest.mark.parametrize('per_row, want_node, want_stop', [(False, 1.0, 1.0), (True, 3.0, 2.0)])
def test_deposit_once_per_point(per_row, want_node, want_stop):
    """Item 3: a path that waits two stop rows at point 5 deposits Q there once (per point),
    or three times (per row, the first reading); its (point, stop mode) once or twice."""
    n_nodes = 10
    tau = np.zeros(n_nodes)
    tau_v = np.zeros((n_nodes, 4))
    node = np.array([5, 5, 5, 6, 7])
    modes = np.array([2, 0, 0, 2, 2])
    stamp = np.zeros(n_nodes * 5, dtype=np.int64)
    K.deposit(tau, tau_v, node, modes, 4, 1.0, per_row, stamp, 1, n_nodes)
    assert tau[5] == want_node and tau[6] == 1.0 and tau[7] == 1.0
    assert tau_v[5, 0] == want_stop and tau_v[5, 2] == 1.0 and tau_v[6, 2] == 1.0
    assert tau.sum() == (5.0 if per_row else 3.0)
    # a second deposit with a new count deposits again
    K.deposit(tau, tau_v, node, modes, 4, 1.0, per_row, stamp, 2, n_nodes)
    assert tau[5] == 2 * want_node


def test_islands_zones_price_a_grazing_path():
    """Item 5: a path in an island's blue ring (R + SD < d <= R + 1.5 SD) pays p_blue per
    second there; without island zones (the first reading) nothing."""
    sc = small_scenario()
    sc = replace(sc, vessels=(), static_obstacles=np.array([[150.0, 100.0, 40.0]]),
                 ship_domain=replace(sc.ship_domain, usv_safety_distance=8.0))
    on = build_problem(sc, energy=ENERGY)
    off = build_problem(sc.with_optimizer(island_zones=False), energy=ENERGY)
    # the start row y = 150 runs east: 50 m from the island's centre = R + 10 m (blue: <= 52)
    steps = _steps(on, [(0, 2)] * 25)
    c_on, times = evaluate_steps(on, steps)
    c_off, _ = evaluate_steps(off, steps)
    assert c_off[C_PICI] == 0.0
    assert c_on[C_PICI] > 0.0
    xs = on.px[steps.node]
    ys = on.py[steps.node]
    rows = np.column_stack([times, xs, ys, np.zeros_like(xs), np.full_like(xs, 5.0)])
    want = cost.island_pici(rows, sc.static_obstacles, sc.ship_domain, sc.optimizer.substeps)
    assert c_on[C_PICI] == pytest.approx(want, rel=1e-12)
    # hand value: samples (x = 20 + 10 j / 3) within 52 m of (150, 100) are blue, within 56
    # m green; each stands for 2 s / 3 at 5 m/s on 10 m steps
    xs_s = np.array([20.0 + 10.0 * j / 3.0 for j in range(1, 76)])
    d = np.hypot(xs_s - 150.0, 50.0) - 40.0
    p = np.where(d <= 12.0, 0.5e-4, np.where(d <= 16.0, 0.25e-4, 0.0))
    assert c_on[C_PICI] == pytest.approx(p.sum() * 2.0 / 3.0, rel=1e-12)


def test_eq21_clearance_includes_the_predicted_vessels():
    """Item 6: D is the distance to the nearest domain boundary at the step's time."""
    sc = small_scenario()
    v = Vessel(id=1, x=0.0, y=0.0, heading=0.0, speed=2.0, length=20.0, beam=5.0)
    (row,) = pack_vessels([v], sc.ship_domain)
    packed = row[None, :]
    # at t = 10 s the vessel is at x = 20; its ellipse's far end ahead is x = 20 + C + A
    far = 20.0 + row[V_C] + row[V_A]
    assert K.vessel_clearance(packed, far + 30.0, 0.0, 10.0, math.inf) == pytest.approx(30.0)
    assert K.vessel_clearance(packed, far + 30.0, 0.0, 10.0, 12.0) == 12.0  # islands nearer
    assert K.vessel_clearance(packed, 20.0, 0.0, 10.0, math.inf) == 1e-6  # inside
    assert K.vessel_clearance(np.zeros((0, packed.shape[1])), 5.0, 5.0, 0.0, 7.0) == 7.0


def test_ls_clearance_changes_out_teta():
    """With the vessels in D (default) and without, ACOLS Out Teta builds different
    neighbours on the small scenario (whose vessels cross the straight line)."""
    from usv_planner.optimizers import plan
    a = build_problem(small_scenario(), energy=ENERGY)
    b = build_problem(small_scenario(ls_clearance='islands'), energy=ENERGY)
    ra = [plan(a, 'acols_out_teta', iterations=20, seed=s).convergence[-1] for s in range(4)]
    rb = [plan(b, 'acols_out_teta', iterations=20, seed=s).convergence[-1] for s in range(4)]
    assert ra != rb


def test_unknown_readings_are_refused():
    from usv_interfaces_py.scenario import ScenarioError
    with pytest.raises(ScenarioError, match='optimizer.deposit'):
        small_scenario(deposit='twice')
    with pytest.raises(ScenarioError, match='optimizer.ls_clearance'):
        small_scenario(ls_clearance='vessels')


def test_escape_outward_plans_out_of_a_red_zone():
    """A start inside a vessel's red zone has no plan (every first move is red); with
    ``escape_outward`` the plan leaves the zone, each red step deeper out than the last,
    and pays P_red for the time inside."""
    from usv_interfaces_py.domain import zone_at
    from usv_planner.optimizers import plan
    sc = small_scenario()
    v = Vessel(id=1, x=30.0, y=150.0, heading=math.pi / 2, speed=1.0, length=20.0, beam=5.0)
    sc = replace(sc, vessels=(v,) + sc.vessels)
    stuck = build_problem(sc, energy=ENERGY)
    free = build_problem(sc.with_optimizer(escape_outward=True), energy=ENERGY)
    assert not any(plan(stuck, 'aco', iterations=5, seed=s).feasible for s in range(3))
    r = plan(free, 'aco', iterations=5, seed=0)
    assert r.feasible
    packed = free.vessels[:1]
    q = []
    for t, x, y, _h, _v in r.path:
        red, _ = zone_at(x, y, t, packed, np.array([1.0, 0.0, 0.0]), 2.25, 4.0)
        q.append(red)
    assert q[0] and not q[-1]
    first_out = q.index(False)
    assert not any(q[first_out:])  # once out, never back in
    assert r.sum_PiCi >= 1.0 * (r.path[first_out - 1, 0] - r.path[0, 0]) / 3
