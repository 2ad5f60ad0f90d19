"""``Simulation.advance`` (one compiled loop over many steps) against ``Simulation.step`` /
``Simulation.hold`` called one at a time: every state, figure, event and COLREG sample is
bit-identical (usv_sim/_advance.py computes the Python path's arithmetic, operation for
operation), whatever the block sizes; reactive traffic keeps the per-step path. No rclpy."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.scenario import load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.simulation import Simulation
from usv_sim.traffic import with_traffic

ROOT = Path(__file__).resolve().parent.parent
SC = load_scenario(ROOT / 'config' / 'workspace1.yaml')
PARAMS = load_vessel_params(vessel_params_path(SC))


def _with_vessels(sc, n):
    """The scenario with copies of its vessels, shifted and turned (bench_sim_step.py's)."""
    vs = list(sc.vessels)
    k = 0
    while len(vs) < n:
        v = sc.vessels[k % len(sc.vessels)]
        k += 1
        vs.append(dataclasses.replace(v, id=100 + k, x=v.x + 150.0 * k, y=v.y - 120.0 * k,
                                      heading=v.heading + 0.3 * k, route=()))
    return dataclasses.replace(sc, vessels=tuple(vs[:n]))


def _straight_plan(sc, speed=5.0, k=20):
    (x0, y0), (x1, y1) = sc.start[:2], sc.goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, k)
    return np.column_stack([f * d / speed, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                            np.zeros(k), np.full(k, speed)])


def _winding_plan(sc):
    """Legs at different speeds, a stop (a zero-length segment held for 30 s), a zero-time
    segment (its row's speed is taken), a fillet of short legs (rate feedforward) and a
    sprint; stamps from the legs' speeds."""
    x0, y0 = sc.start[:2]
    pts = [(x0, y0, 0.0), (x0 + 600, y0, 4.0), (x0 + 600, y0, 0.0), (x0 + 1200, y0 + 300, 3.0)]
    for a in np.linspace(0.0, 1.2, 8)[1:]:  # an arc of radius 300 m in 40-odd m steps
        pts.append((x0 + 1200 + 300 * math.sin(a), y0 + 300 + 300 * (1 - math.cos(a)), 2.5))
    pts += [(x0 + 2500, y0 + 1500, 6.0), (x0 + 2600, y0 + 1600, 0.0), (x0 + 4000, y0 + 600, 4.5)]
    rows, t = [], 0.0
    for i, (x, y, v) in enumerate(pts):
        if i:
            px, py, _ = pts[i - 1]
            d = math.hypot(x - px, y - py)
            t += 30.0 if d == 0 else (d / v if v > 0 else 0.0)
        rows.append((t, x, y, 0.0, v if v > 0 else 3.5))
    return np.array(rows)


def _pair(sc, plan, **kw):
    a, b = Simulation(sc, PARAMS, **kw), Simulation(sc, PARAMS, **kw)
    if plan is not None:
        a.set_plan(plan)
        b.set_plan(plan)
    return a, b


def _steps(sim, n, hold=False, stop_at_goal=True):
    """The per-step path: what advance() did before it was compiled."""
    one = sim.hold if hold else sim.step
    for k in range(n):
        one()
        if stop_at_goal and sim.encounters.reached_goal:
            return k + 1
    return n


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


def _assert_same(a, b):
    assert _bits(a.ship.state) == _bits(b.ship.state)
    ea, eb = a.encounters, b.encounters
    for name in ('_S', '_V', '_I'):
        assert _bits(getattr(ea, name)) == _bits(getattr(eb, name)), name
    assert ea.events == eb.events
    ga, gb = a.guidance, b.guidance
    for name in ('segment', 'cross_track_error', 'u_ref', 'r_ref', 'psi_ref', '_i_psi', '_i_u',
                 '_ff_cache', '_ff_exact'):
        assert getattr(ga, name) == getattr(gb, name), name
    assert a.command == b.command
    ja, jb = a.colregs, b.colregs
    assert ja.next_s == jb.next_s and ja._t == jb._t and ja._own == jb._own
    assert len(ja._ves) == len(jb._ves)
    assert all(_bits(p) == _bits(q) for p, q in zip(ja._ves, jb._ves))
    assert _bits(a.vessels()) == _bits(b.vessels())
    assert a.summary() == b.summary()


def _run_both(a, b, blocks, hold=False, stop_at_goal=True):
    for n in blocks:
        assert b.advance(n, hold=hold, stop_at_goal=stop_at_goal) == _steps(
            a, n, hold=hold, stop_at_goal=stop_at_goal)
        _assert_same(a, b)


def test_the_bench_workload_ten_vessels_is_bit_identical_in_blocks_of_any_size():
    sc = _with_vessels(SC, 10)
    a, b = _pair(sc, _straight_plan(sc), goal_tolerance_m=-1.0)
    _run_both(a, b, [1, 2, 7, 1000, 3, 6000, 11, 4000])
    s = b.summary()
    assert s['red_zone_entries'] > 0 and s['events']
    assert b.encounters.exact_hull_tests > 0 and len(b.colregs._t) > 500


def test_a_run_to_the_goal_stops_where_the_steps_stop_and_its_figures_are_identical():
    a, b = _pair(SC, _straight_plan(SC))
    _run_both(a, b, [20000, 20000])  # the goal is reached in the second block
    s = b.summary()
    assert s['reached_goal'] and s['colregs'] and s['groundings'] and s['margin_intrusions']
    assert b.advance(5) == _steps(a, 5) == 1  # past the goal: one step, as before
    _assert_same(a, b)
    _run_both(a, b, [50], stop_at_goal=False)


def test_holds_stops_sprints_fillets_and_a_new_plan_are_identical():
    plan = _winding_plan(SC)
    a, b = _pair(SC, None, goal_tolerance_m=-1.0)
    _run_both(a, b, [1, 40, 159], hold=True)  # waiting for the first plan
    _run_both(a, b, [5], stop_at_goal=False)  # no plan: the guidance holds still
    plan = plan.copy()
    plan[:, 0] += a.time
    a.set_plan(plan)
    b.set_plan(plan)
    _run_both(a, b, [1, 3, 500, 2000, 7, 8000])
    assert a.guidance.segment > 3 and a.guidance._ff_cache  # it went past the stop
    shifted = plan.copy()
    shifted[:, 0] += 100.0
    shifted[:, 2] -= 40.0
    a.set_plan(shifted)
    b.set_plan(shifted)
    _run_both(a, b, [2500, 1, 6000])
    _run_both(a, b, [100], hold=True)


def test_tracker_noise_and_a_dt_of_its_own_change_nothing_of_it():
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    a = Simulation(SC, PARAMS, dt=0.1, rng=rng_a, sigma_pos=5.0, sigma_vel=0.2)
    b = Simulation(SC, PARAMS, dt=0.1, rng=rng_b, sigma_pos=5.0, sigma_vel=0.2)
    for s in (a, b):
        s.set_plan(_straight_plan(SC, speed=4.0))
    for n in (10, 2000, 333):
        _run_both(a, b, [n])
        assert _bits(a.tracks()) == _bits(b.tracks())


@pytest.mark.parametrize('mode', ['compliant', 'mixed'])
def test_reactive_traffic_keeps_the_per_step_path(mode):
    sc = with_traffic(SC, mode)
    a, b = _pair(sc, _straight_plan(sc))
    assert b.traffic.reactive and not b._compiled_ok()
    _run_both(a, b, [3000, 500])


def test_a_logged_ship_or_a_subclass_keeps_the_per_step_path():
    a, b = _pair(SC, _straight_plan(SC), log_capacity=16)
    assert not b._compiled_ok()
    _run_both(a, b, [300])
    assert len(b.ship.log) == 300

    class Mine(Simulation):
        def step(self):
            super().step()

    assert not Mine(SC, PARAMS)._compiled_ok()
    assert Simulation(SC, PARAMS)._compiled_ok()


def test_a_command_that_is_not_finite_raises_as_the_step_does_and_leaves_the_same_state():
    a, b = _pair(SC, _straight_plan(SC))
    _run_both(a, b, [100])
    for s in (a, b):
        s.ship.state[3] = math.nan  # surge speed: the autopilot's propeller command is NaN
    with pytest.raises(ValueError) as ea:
        _steps(a, 10)
    with pytest.raises(ValueError) as eb:
        b.advance(10)
    # the same message but for the numbers' repr: the per-step path's are numpy scalars
    # (np.float64(nan)), advance's Python floats of the same values
    assert str(ea.value).replace('np.float64(', '').replace(')', '') == \
        str(eb.value).replace(')', '')
    assert 'need 5 finite numbers' in str(eb.value)
    assert _bits(a.ship.state) == _bits(b.ship.state)
    ga, gb = a.guidance, b.guidance
    assert (ga.segment, ga.u_ref, ga.psi_ref) == (gb.segment, gb.u_ref, gb.psi_ref)
    assert math.isnan(ga._i_u) == math.isnan(gb._i_u) and ga._i_psi == gb._i_psi
    assert a.command.n_port != a.command.n_port and b.command.n_port != b.command.n_port
