"""Each equation of the cost model (§4.2-4.8) against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_interfaces_py import domain
from usv_planner import cost
from usv_planner.cost import C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME
from usv_planner.optimizers import Steps, evaluate_steps
from usv_planner.problem import build_problem
from usv_interfaces_py.scenario import ShipDomain, Vessel, Weights, scenario_from_dict

POWER_W = np.array([50.0, 200.0, 600.0, 1500.0])
ACCEL_J = np.array([[0.0, 100.0, 300.0, 700.0], [0.0, 0.0, 200.0, 600.0],
                    [0.0, 0.0, 0.0, 400.0], [0.0, 0.0, 0.0, 0.0]])
SPEEDS = np.array([0.0, 2.5, 5.0, 7.5])
DOMAIN = ShipDomain(t_sample=10.0, r_min=20.0, dislimit=80.0, blue_scale=1.5, green_scale=2.0,
                    p_red=1.0, p_blue=0.5e-4, p_green=0.25e-4, usv_safety_distance=10.0)


def rows(*steps):
    """Path rows (t, x, y, heading [rad], speed) from (t, x, y, heading_deg, speed) tuples."""
    return np.array([(t, x, y, math.radians(h), v) for t, x, y, h, v in steps], dtype=float)


# ------------------------------------------------------------- ship domain, eq. 12-14

@pytest.mark.parametrize('speed, want', [
    # V t = 30 < Dislimit, >= r_min: fore = stern = side = 30
    (3.0, (30.0, 30.0, 30.0)),
    # V t = 10 < r_min: fore clamps to r_min (eq. 12), stern stays V t (eq. 14), side r_min
    (1.0, (20.0, 10.0, 20.0)),
    # V t = 100 >= Dislimit: r_fore = 2*80 - 100 = 60 (eq. 13), stern = r_min, side = Dislimit
    (10.0, (60.0, 20.0, 80.0)),
    # V t = 150: r_fore = 10 < r_min -> r_min
    (15.0, (20.0, 20.0, 80.0)),
    # at rest: fore and side r_min, stern 0
    (0.0, (20.0, 0.0, 20.0)),
])
def test_ship_domain_axes(speed, want):
    length, beam, sd = 20.0, 6.0, 10.0
    fore, stern, side = domain.ship_domain_axes(speed, length, beam, 10.0, 20.0, 80.0, sd)
    # measured from the hull (half length / half beam) plus the USV's own SD (eq. 10)
    assert fore == pytest.approx(want[0] + 10.0 + sd)
    assert stern == pytest.approx(want[1] + 10.0 + sd)
    assert side == pytest.approx(want[2] + 3.0 + sd)
    # TotalSD of eq. 15 (without the hull and SD additions) = fore + stern
    assert (fore - 10 - sd) + (stern - 10 - sd) == pytest.approx(want[0] + want[1])


def test_pack_vessels_ellipse():
    v = Vessel(id=1, x=5.0, y=-3.0, heading=math.radians(90.0), speed=1.0, length=20.0,
               beam=6.0)
    (row,) = domain.pack_vessels([v], DOMAIN)
    fore, stern = 40.0, 30.0  # 20 + 10 + 10, 10 + 10 + 10 (case speed 1 above)
    assert row[domain.V_A] == pytest.approx((fore + stern) / 2)
    assert row[domain.V_C] == pytest.approx((fore - stern) / 2)
    assert row[domain.V_B] == pytest.approx(20.0 + 3.0 + 10.0)
    assert row[domain.V_VX] == pytest.approx(0.0, abs=1e-12)
    assert row[domain.V_VY] == pytest.approx(1.0)


# ------------------------------------------------------------------- zones, §4.4

def _zone(vessels, x, y, t=0.0):
    zone_p = np.array([DOMAIN.p_red, DOMAIN.p_blue, DOMAIN.p_green])
    return domain.zone_at(x, y, t, vessels, zone_p, DOMAIN.blue_scale ** 2,
                        DOMAIN.green_scale ** 2)


def test_zones_around_a_vessel_heading_north():
    # speed 3: fore = stern = 50 m, side 43 m: an ellipse a = 50, b = 43, centred on the vessel
    v = Vessel(id=1, x=100.0, y=200.0, heading=math.radians(90.0), speed=3.0, length=20.0,
               beam=6.0)
    vp = domain.pack_vessels([v], DOMAIN)
    red, blue, green = DOMAIN.p_red, DOMAIN.p_blue, DOMAIN.p_green
    cases = {
        (100.0, 249.0): (True, red),      # ahead, 49 m < 50
        (100.0, 260.0): (False, blue),    # 60/50 = 1.2 <= 1.5
        (100.0, 290.0): (False, green),   # 1.8 <= 2.0
        (100.0, 310.0): (False, 0.0),     # 2.2: white
        (100.0, 151.0): (True, red),      # astern, 49 m
        (140.0, 200.0): (True, red),      # abeam, 40 m < 43
        (160.0, 200.0): (False, blue),    # 60/43 = 1.40
        (180.0, 200.0): (False, green),   # 1.86
        (190.0, 200.0): (False, 0.0),     # 2.09
        (130.0, 230.0): (True, red),      # (30/50)^2 + (30/43)^2 = 0.85
    }
    for (x, y), (want_red, want_p) in cases.items():
        got_red, got_p = _zone(vp, x, y)
        assert got_red == want_red, (x, y)
        assert got_p == pytest.approx(want_p), (x, y)


def test_zones_offset_ellipse_and_motion():
    # speed 1: fore 40, stern 30 -> a = 35 centred 5 m ahead; heading east
    v = Vessel(id=1, x=0.0, y=0.0, heading=0.0, speed=1.0, length=20.0, beam=6.0)
    vp = domain.pack_vessels([v], DOMAIN)
    assert _zone(vp, 39.0, 0.0)[0]          # (39 - 5) / 35 < 1
    assert _zone(vp, -29.0, 0.0)[0]         # (-29 - 5) / 35 > -1
    assert not _zone(vp, -31.0, 0.0)[0]     # astern beyond 30 m: blue
    assert _zone(vp, -31.0, 0.0)[1] == pytest.approx(DOMAIN.p_blue)
    # 20 s later the vessel is 20 m further east: the point 30 m astern of it is red
    assert _zone(vp, -9.0, 0.0, t=20.0)[0]  # 29 m astern of x = 20
    assert not _zone(vp, -12.0, 0.0, t=20.0)[0]


def test_zone_probabilities_add_over_vessels():
    a = Vessel(id=1, x=0.0, y=0.0, heading=0.0, speed=0.0, length=20.0, beam=6.0)
    b = Vessel(id=2, x=0.0, y=100.0, heading=0.0, speed=0.0, length=20.0, beam=6.0)
    vp = domain.pack_vessels([a, b], DOMAIN)
    # at rest: a = (fore + stern)/2 = (40 + 20)/2 = 30, c = 10, b = 33: (0, 50) is 50/33 =
    # 1.52 across both: q = 2.30 -> green for each
    red, p = _zone(vp, 10.0, 50.0)
    assert not red
    assert p == pytest.approx(2 * DOMAIN.p_green)


# --------------------------------------------------------------- Sigma P_i C_i, eq. 18

def test_sum_pici_parked_in_blue_zone_for_10s():
    v = Vessel(id=1, x=0.0, y=0.0, heading=0.0, speed=0.0, length=20.0, beam=6.0)
    vp = domain.pack_vessels([v], DOMAIN)
    x, y = 0.0, 40.0  # across: 40 / 33 = 1.21 -> blue
    assert _zone(vp, x, y)[1] == pytest.approx(DOMAIN.p_blue)
    r = rows((0.0, x, y, 0.0, 0.0), (10.0, x, y, 0.0, 0.0))
    for substeps in (1, 3, 7):
        pici, red = cost.sum_pici(r, vp, DOMAIN, substeps=substeps)
        assert not red
        assert pici == pytest.approx(10.0 * DOMAIN.p_blue)


def test_sum_pici_green_then_white_and_red_flag():
    v = Vessel(id=1, x=0.0, y=0.0, heading=0.0, speed=0.0, length=20.0, beam=6.0)
    vp = domain.pack_vessels([v], DOMAIN)
    # 5 s parked in green (across 60 / 33 = 1.82), then 8 s far away in white
    r = rows((0.0, 0.0, 60.0, 90.0, 0.0), (5.0, 0.0, 60.0, 90.0, 0.0),
             (5.0 + 1e-9, 0.0, 500.0, 90.0, 0.0), (13.0, 0.0, 500.0, 90.0, 0.0))
    pici, red = cost.sum_pici(r[[0, 1]], vp, DOMAIN)
    assert pici == pytest.approx(5.0 * DOMAIN.p_green) and not red
    pici, red = cost.sum_pici(r[[2, 3]], vp, DOMAIN)
    assert pici == 0.0 and not red
    # crossing the vessel's bow at 5 m/s along x = 20: red
    r = rows((0.0, 20.0, -50.0, 90.0, 5.0), (20.0, 20.0, 50.0, 90.0, 5.0))
    _, red = cost.sum_pici(r, vp, DOMAIN, substeps=10)
    assert red


# ------------------------------------------------------------------ DeltaTeta, eq. 16

def test_delta_teta_hand_values():
    h1 = math.degrees(math.atan2(1, 2))  # 26.565 deg, a knight move
    r = rows((0, 0, 0, 0.0, 5), (1, 10, 0, h1, 5), (2, 20, 5, 45.0, 5))
    assert cost.delta_teta(r) == pytest.approx((26.565051 + 18.434949) / 45.0)
    assert cost.delta_teta(r) == pytest.approx(1.0)
    # wrap-around: 170 deg -> -170 deg is a 20 deg turn
    r = rows((0, 0, 0, 170.0, 5), (1, 0, 0, -170.0, 5))
    assert cost.delta_teta(r) == pytest.approx(20.0 / 45.0)
    # straight path: 0
    assert cost.delta_teta(rows((0, 0, 0, 30.0, 5), (1, 0, 0, 30.0, 5))) == 0.0


# ------------------------------------------------------------------- energy, eq. 4-9

def test_energy_steps_with_power_table_and_accelerations():
    # start at 5 m/s (mode 2); 10 s at 7.5 m/s; 4 s stopped; 2 s at 2.5 m/s
    r = rows((0, 0, 0, 0, 5.0), (10, 75, 0, 0, 7.5), (14, 75, 0, 0, 0.0),
             (16, 80, 0, 0, 2.5))
    want = (1500 * 10 + 400) + (50 * 4 + 0) + (200 * 2 + 100)
    assert cost.energy_J(r, POWER_W, ACCEL_J, SPEEDS) == pytest.approx(want)  # 16100 J
    assert cost.travel_time_s(r) == 16.0
    assert cost.travel_distance_m(r) == pytest.approx(80.0)


def test_stop_time_eq19():
    r = rows((0, 0, 0, 0, 5.0), (2, 10, 0, 0, 5.0), (4, 10, 0, 0, 0.0), (6, 10, 0, 0, 0.0),
             (10, 30, 0, 0, 5.0), (13, 30, 0, 0, 0.0))
    assert cost.stop_time_s(r) == pytest.approx(2 + 2 + 3)
    assert cost.stop_time_s(rows((0, 0, 0, 0, 0.0), (2, 10, 0, 0, 5.0))) == 0.0


# ------------------------------------------------------- normalisation, CF, penalty, OF

def test_normalisation():
    assert cost.normalisation(1000.0, 50.0) == pytest.approx((5e-4, 0.01))


def test_cost_function_penalty_objective():
    w = Weights()  # 0.3, 0.2, 1, 0.1; penalties 1, 0.01
    s1, s2 = cost.normalisation(16100.0, 16.0)  # E and T at their references: S F = 1/2
    cf = cost.cost_function(16100.0, 16.0, 1e-3, 2.0, w, s1, s2)
    assert cf == pytest.approx(0.3 * 0.5 + 0.2 * 0.5 + 1.0 * 1e-3 + 0.1 * 2.0)  # 0.451
    pen = cost.total_penalty(1e-3, 4.0, w)
    assert pen == pytest.approx(1e-3 + 0.01 * 4.0)  # 0.041
    assert cost.objective(16100.0, 16.0, 1e-3, 2.0, 4.0, w, s1, s2) == pytest.approx(0.492)
    w2 = Weights(energy=1.0, time=0.0, collision=0.0, delta_teta=0.0, penalty_collision=0.0,
                 penalty_stop=0.0)
    assert cost.objective(16100.0, 16.0, 1e-3, 2.0, 4.0, w2, s1, s2) == pytest.approx(0.5)


def _open_water(**extra):
    data = {'bounds': {'x_min': 0, 'x_max': 200, 'y_min': -50, 'y_max': 50},
            'grid_resolution': 10.0, 'start': {'x': 0, 'y': 0, 'heading_deg': 0, 'speed': 5.0},
            'goal': {'x': 100, 'y': 0}}
    data.update(extra)
    return scenario_from_dict(data)


def test_problem_normalisation_and_weights():
    p = build_problem(_open_water(), energy=(POWER_W, ACCEL_J))
    # straight line 100 m at 5 m/s: T_ref = 20 s, E_ref = 600 W * 20 s
    assert p.t_ref == pytest.approx(20.0)
    assert p.e_ref == pytest.approx(12000.0)
    assert (p.s1, p.s2) == pytest.approx((1 / 24000.0, 1 / 40.0))
    np.testing.assert_allclose(p.obj_w, [0.3 / 24000.0, 0.2 / 40.0, 1.0, 0.1, 1.0, 0.01])


def test_objective_of_a_straight_path_by_hand():
    """Open water, 8 steps east at 5 m/s into the goal region (a knight step, 22.4 m, from the
    goal): E = 600 W * 16 s, T = 16 s; OF = 0.3 * 9600 / 24000 + 0.2 * 16 / 40 = 0.2."""
    p = build_problem(_open_water(), energy=(POWER_W, ACCEL_J))
    start = p.node_of(0.0, 0.0)
    node = [start + i * p.ny for i in range(9)]
    c, times = evaluate_steps(p, Steps(np.array(node), np.zeros(9, int), np.full(9, 2)))
    assert c[C_FEASIBLE] == 1.0
    assert times[-1] == pytest.approx(16.0)
    assert c[C_ENERGY] == pytest.approx(9600.0)
    assert c[C_TIME] == pytest.approx(16.0)
    assert c[C_PICI] == 0.0 and c[C_DTETA] == 0.0 and c[C_STOP] == 0.0
    assert c[C_OF] == pytest.approx(0.2)
    # with two 2 s stops after the start: + 2 * 2 s * 50 W, + 4 s, + 300 J to restart
    node2 = [start, start, start] + node[1:]
    modes2 = [2, 0, 0] + [2] * 8
    c2, _ = evaluate_steps(p, Steps(np.array(node2), np.zeros(11, int), np.array(modes2)))
    e2 = 9600.0 + 200.0 + 300.0
    assert c2[C_ENERGY] == pytest.approx(e2)
    assert c2[C_STOP] == pytest.approx(4.0)
    assert c2[C_OF] == pytest.approx(0.3 * e2 / 24000 + 0.2 * 20 / 40 + 0.01 * 4.0)
