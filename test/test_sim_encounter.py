"""Encounter accounting on hand-built cases, traffic motion, plan validation, no rclpy."""

import json
import math
from dataclasses import replace
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.scenario import ShipDomain, Vessel, load_scenario
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.encounter import (BLUE, GREEN, RED, WHITE, EncounterLog, domain_axes, footprint,
                               rect_circle_distance, rect_corners, rect_edge_distance,
                               rect_rect_distance, rects_overlap, segment_distance, zone_of)
from usv_sim.simulation import PlanError, Simulation, default_goal_tolerance
from usv_sim.traffic import Traffic

ROOT = Path(__file__).resolve().parent.parent
D = ShipDomain()


def _row(x, y, heading=0.0, speed=4.0, length=60.0, beam=12.0, vid=1):
    return np.array([[vid, x, y, speed * math.cos(heading), speed * math.sin(heading),
                      heading, speed, length, beam]])


def test_domain_axes_eq_12_14():
    fore, stern, side = domain_axes(4.0, 60.0, 12.0, D)  # V t = 40 < Dislimit 80
    assert fore == pytest.approx(40 + 30 + 10)
    assert stern == pytest.approx(40 + 30 + 10)
    assert side == pytest.approx(40 + 6 + 10)
    fore, stern, side = domain_axes(10.0, 60.0, 12.0, D)  # V t = 100 >= 80
    assert fore == pytest.approx(2 * 80 - 100 + 40)
    assert stern == pytest.approx(D.r_min + 40)
    assert side == pytest.approx(80 + 16)


def test_zones_along_the_axes():
    fore, _, side = domain_axes(4.0, 60.0, 12.0, D)
    def z(dx, dy):
        return zone_of(dx, dy, 0.0, 4.0, 60.0, 12.0, D)

    assert z(0.9 * fore, 0) == RED
    assert z(1.2 * fore, 0) == BLUE
    assert z(1.8 * fore, 0) == GREEN
    assert z(2.2 * fore, 0) == WHITE
    assert z(0, 0.9 * side) == RED and z(0, 2.1 * side) == WHITE
    # heading rotates the domain
    assert zone_of(0, 0.9 * fore, math.pi / 2, 4.0, 60.0, 12.0, D) == RED


def _log(static=np.zeros((0, 3))):
    return EncounterLog(domain=D, static_obstacles=static, goal=(1000.0, 1000.0),
                        vessel_ids=[1], goal_tolerance_m=10.0, start_xy=(0, 0), start_yaw=0.0)


def test_parked_in_blue_for_10_s():
    fore, _, _ = domain_axes(4.0, 60.0, 12.0, D)
    log = _log()
    for k in range(200):
        log.update(0.05, 0.05 * (k + 1), 0.0, 0.0, 0.0, 0.0, _row(-1.2 * fore, 0.0), 0.0)
    s = log.summary()
    assert s['sum_PiCi'] == pytest.approx(10 * D.p_blue)
    assert s['stop_time_s'] == pytest.approx(10.0)
    assert s['red_zone_entries'] == 0
    assert s['min_distance_m'] == {'1': pytest.approx(1.2 * fore)}


def test_parked_in_red_counts_one_entry():
    log = _log()
    for k in range(100):
        log.update(0.1, 0.1 * (k + 1), 0.0, 0.0, 0.0, 0.0, _row(-10.0, 0.0), 0.0)
    s = log.summary()
    assert s['red_zone_entries'] == 1
    assert s['sum_PiCi'] == pytest.approx(10 * D.p_red)


def test_static_contacts_delta_teta_distance_goal():
    log = _log(static=np.array([[50.0, 0.0, 20.0]]))
    xs = np.arange(1, 101, dtype=float)
    for k, x in enumerate(xs):  # drive along x through the obstacle, then turn 90 deg
        log.update(1.0, k + 1.0, x, 0.0, 0.0, 1.0, np.zeros((0, 9)), 0.0)
    log.update(1.0, 101.0, 100.0, 0.0, math.pi / 2, 1.0, np.zeros((0, 9)), 0.0)
    s = log.summary()
    assert s['static_contacts'] == 1
    assert s['distance_m'] == pytest.approx(100.0)
    assert s['delta_teta'] == pytest.approx(90 / 45)
    assert not s['reached_goal']
    log.goal = (100.0, 5.0)
    log.update(1.0, 102.0, 100.0, 0.0, math.pi / 2, 0.0, np.zeros((0, 9)), 7.0)
    s = log.summary()
    assert s['reached_goal'] and s['travel_time_s'] == 102.0 and s['energy_J'] == 7.0


def test_traffic_constant_velocity_route_and_noise():
    v1 = Vessel(1, 0.0, 0.0, 0.0, 2.0, 30.0, 8.0)
    v2 = Vessel(2, 0.0, 0.0, 0.0, 1.0, 30.0, 8.0, route=((10.0, 0.0), (10.0, 10.0)))
    tr = Traffic([v1, v2])
    s = tr.states(15.0)
    assert s[0, 1:3] == pytest.approx([30.0, 0.0])
    assert s[1, 1:3] == pytest.approx([10.0, 5.0]) and s[1, 5] == pytest.approx(math.pi / 2)
    assert tr.states(30.0)[1, 1:3] == pytest.approx([10.0, 20.0])  # continues last leg
    a = Traffic([v1], sigma_pos=5.0, rng=np.random.default_rng(3)).tracks(1.0)
    b = Traffic([v1], sigma_pos=5.0, rng=np.random.default_rng(3)).tracks(1.0)
    assert np.array_equal(a, b) and not np.allclose(a[0, 1:3], [2.0, 0.0])
    with pytest.raises(ValueError, match='rng'):
        Traffic([v1], sigma_pos=1.0)


@pytest.fixture(scope='module')
def scenario():
    return load_scenario(ROOT / 'config' / 'workspace1.yaml').without_vessels()


def _plan(points, speed):
    rows, t = [], 0.0
    for i, (x, y) in enumerate(points):
        if i:
            t += math.hypot(x - points[i - 1][0], y - points[i - 1][1]) / speed
        rows.append((t, x, y, 0.0, speed))
    return np.array(rows), t


def test_follows_straight_path_within_5_m(scenario):
    sim = Simulation(scenario, load_vessel_params())
    rows, t_end = _plan([(500, 5000), (700, 5020), (1150, 5020)], 5.0)
    assert sim.pose[:2].tolist() == rows[0, 1:3].tolist()  # the plan starts at the USV
    sim.set_plan(rows)
    worst = 0.0
    for _ in range(int((t_end - 60) / sim.dt)):
        sim.step()
        if sim.time > 80:  # after settling on the second leg
            worst = max(worst, abs(sim.guidance.cross_track_error))
    assert worst < 5.0  # [m] on a straight leg
    assert sim.body_velocity[0] == pytest.approx(5.0, abs=0.1)


def test_follows_turning_path_within_60_m(scenario):
    """A 90 deg arc of radius 500 m in 40 chords at 5 m/s: |cross-track| < 60 m."""
    sim = Simulation(scenario, load_vessel_params())
    pts = [(500, 5000), (700, 5000)] + [(700 + 500 * math.sin(a),
                                         5000 + 500 * (1 - math.cos(a)))
                                        for a in np.linspace(0, math.pi / 2, 41)[1:]]
    rows, t_end = _plan(pts, 5.0)
    assert sim.pose[:2].tolist() == rows[0, 1:3].tolist()  # the plan starts at the USV
    sim.set_plan(rows)
    worst = 0.0
    for _ in range(int((t_end + 20) / sim.dt)):
        sim.step()
        worst = max(worst, abs(sim.guidance.cross_track_error))
    assert sim.guidance.finished
    assert worst < 60.0


def test_stop_segment_waits_then_goes(scenario):
    sim = Simulation(scenario, load_vessel_params())
    rows = np.array([(0, 500, 5000, 0, 5), (40, 700, 5000, 0, 5), (140, 700, 5000, 0, 0),
                     (180, 900, 5000, 0, 5)], dtype=float)
    assert sim.pose[:2].tolist() == rows[0, 1:3].tolist()  # the plan starts at the USV
    sim.set_plan(rows)
    while sim.time < 130:
        sim.step()
    assert abs(sim.body_velocity[0]) < 0.5 and sim.guidance.segment == 1
    while sim.time < 200:
        sim.step()
    assert sim.guidance.segment >= 2 and sim.summary()['stop_time_s'] > 1.0


def test_straight_line_settles_at_low_speed(scenario):
    """A straight 2.5 m/s plan entered 5 m off settles onto the line (the old gains held a
    +-40 m limit cycle there: bench/bench_tracking.py section 5)."""
    open_water = replace(scenario, static_obstacles=np.zeros((0, 3)), vessels=(),
                         start=(0.0, 5.0, 0.0, 2.5), goal=(1e5, 0.0))
    sim = Simulation(open_water, load_vessel_params())
    sim.set_plan(np.array([[0.0, 0.0, 0.0, 0.0, 2.5], [800.0, 2000.0, 0.0, 0.0, 2.5]]))
    worst = 0.0
    while sim.time < 600:
        sim.step()
        if sim.time > 400:
            worst = max(worst, abs(sim.pose[1]))
    assert worst < 10.0


def test_stopping_does_not_back_away(scenario):
    """With no plan the USV stops from 5 m/s and stays stopped: it does not reverse (the
    speed integrator used to wind up and back it 40 m away)."""
    sim = Simulation(scenario, load_vessel_params())
    x_max = -math.inf
    while sim.time < 150:
        sim.step()
        x_max = max(x_max, sim.pose[0])
    assert abs(sim.body_velocity[0]) < 0.05
    assert sim.pose[0] > x_max - 1.0


def test_default_goal_tolerance_is_one_hull_length():
    params = load_vessel_params()
    length = params.length * params.scale_lambda
    assert default_goal_tolerance(params) == pytest.approx(length)  # 87.9 m at 1:70


def test_plan_validation(scenario):
    sim = Simulation(scenario, load_vessel_params())
    good = np.array([(0, 500, 5000, 0, 5), (10, 550, 5000, 0, 5)], dtype=float)
    sim.set_plan(good)
    for bad, words in (([], 'empty'), ([(0, 1, 2, 0, float('nan'))], 'speed'),
                       ([(5, 1, 2, 0, 1), (4, 1, 2, 0, 1)], 'back in time'),
                       ([(0, 1, 2)], 'shape')):
        with pytest.raises(PlanError, match=words):
            sim.set_plan(bad)
    assert sim.plan is not None and np.array_equal(sim.plan, good)  # last good plan kept


def test_no_plan_holds_still(scenario):
    sim = Simulation(scenario, load_vessel_params())
    sim.run(300.0)
    assert abs(sim.body_velocity[0]) < 0.05


def test_no_rclpy_imported():
    code = ('import sys, usv_sim, usv_sim.simulation, usv_sim.energy\n'
            'from usv_interfaces_py.scenario import load_scenario\n'
            'from usv_interfaces_py.vessel import load_vessel_params\n'
            f'sc = load_scenario({str(ROOT / "config" / "workspace1.yaml")!r})\n'
            'sim = usv_sim.simulation.Simulation(sc, load_vessel_params())\n'
            'sim.run(5.0)\n'
            'usv_sim.energy.speed_mode_energy(load_vessel_params())\n'
            'assert "rclpy" not in sys.modules, "rclpy was imported"\n')
    subprocess.run([sys.executable, '-c', code], check=True, cwd=ROOT)


# --- hull judging (SPEC §7) --------------------------------------------------------------
def test_rect_corners_and_side_by_side_gap():
    a = footprint(0.0, 0.0, 0.0, 10.0, 4.0)
    assert rect_corners(a) == pytest.approx(np.array([[5, 2], [-5, 2], [-5, -2], [5, -2]]))
    assert rect_corners(footprint(0, 0, math.pi / 2, 10, 4)) == pytest.approx(
        np.array([[-2, 5], [-2, -5], [2, -5], [2, 5]]))
    beside = footprint(0.0, 7.0, 0.0, 10.0, 4.0)  # y in [5, 9]: a 3 m gap abeam
    assert not rects_overlap(a, beside) and rect_rect_distance(a, beside) == pytest.approx(3.0)
    touching = footprint(0.0, 4.0, math.pi, 10.0, 4.0)
    assert rects_overlap(a, touching) and rect_rect_distance(a, touching) == 0.0
    corner = footprint(13.0, 7.0, 0.0, 10.0, 4.0)  # corner (8, 5) to corner (5, 2)
    assert rect_rect_distance(a, corner) == pytest.approx(3 * math.sqrt(2))
    # vectorised over the second argument, symmetric
    many = np.stack([beside, touching, corner])
    assert rect_rect_distance(a, many) == pytest.approx([3.0, 0.0, 3 * math.sqrt(2)])
    assert rect_rect_distance(many, a) == pytest.approx([3.0, 0.0, 3 * math.sqrt(2)])


def test_rects_crossing_at_90_deg_and_rotated():
    a = footprint(0.0, 0.0, 0.0, 20.0, 2.0)
    cross = footprint(0.0, 0.0, math.pi / 2, 20.0, 2.0)  # a plus sign: no corner inside
    assert rects_overlap(a, cross) and rect_rect_distance(a, cross) == 0.0
    assert rect_edge_distance(a, cross) == 0.0  # its edges cross
    beyond = footprint(15.0, 0.0, math.pi / 2, 20.0, 2.0)  # x in [14, 16] vs a's [-10, 10]
    assert not rects_overlap(a, beyond) and rect_rect_distance(a, beyond) == pytest.approx(4.0)
    # a diamond whose bounding box overlaps the square: only its own axes separate them
    sq = footprint(0.0, 0.0, 0.0, 2.0, 2.0)
    diamond = footprint(2.0, 2.0, math.pi / 4, 2.0, 2.0)  # edge x + y = 4 - sqrt 2
    assert not rects_overlap(sq, diamond)
    assert rect_rect_distance(sq, diamond) == pytest.approx(math.sqrt(2) - 1)
    assert rects_overlap(sq, footprint(1.3, 1.3, math.pi / 4, 2.0, 2.0))
    # a point is a footprint: inside or not
    assert rects_overlap(a, footprint(9.0, 0.5, 0.0, 0.0, 0.0))
    assert rect_rect_distance(a, footprint(12.0, 0.0, 1.0, 0.0, 0.0)) == pytest.approx(2.0)
    assert not rects_overlap(footprint(0, 0, 0, 0, 0), footprint(1e-6, 0, 0, 0, 0))


def test_rect_rect_distance_is_the_least_edge_segment_distance():
    rng = np.random.default_rng(7)
    a = footprint(rng.uniform(-50, 50, 400), rng.uniform(-50, 50, 400),
                  rng.uniform(-4, 4, 400), rng.uniform(0, 60, 400), rng.uniform(0, 20, 400))
    b = footprint(0.0, 0.0, 0.3, 40.0, 10.0)
    d = rect_rect_distance(a, b)
    apart = ~rects_overlap(a, b)
    assert 50 < apart.sum() < 400
    assert d[apart] == pytest.approx(rect_edge_distance(a, b)[apart], abs=1e-9)
    assert np.all(d[~apart] == 0.0) and np.all(d[apart] > 0.0)
    assert segment_distance([0, 0], [2, 2], [0, 2], [2, 0]) == 0.0  # an X
    assert segment_distance([0, 0], [2, 0], [1, 1], [1, 3]) == pytest.approx(1.0)  # a T


def test_rect_circle_distance_side_and_corner():
    a = footprint(0.0, 0.0, 0.0, 10.0, 4.0)
    circles = np.array([[0.0, 6.0, 1.0],  # abeam: 6 - 2 - 1
                        [8.0, 6.0, 1.0],  # off the corner (5, 2): hypot(3, 4) - 1
                        [1.0, 1.0, 0.5],  # centre inside
                        [7.0, 0.0, 2.0]])  # touching the bow
    assert rect_circle_distance(a, circles) == pytest.approx([3.0, 4.0, 0.0, 0.0])
    turned = footprint(0.0, 0.0, math.pi / 2, 10.0, 4.0)
    assert rect_circle_distance(turned, [0.0, 9.0, 1.0]) == pytest.approx(3.0)
    assert rect_circle_distance(turned, [6.0, 0.0, 1.0]) == pytest.approx(3.0)


L_USV, B_USV = 80.0, 20.0  # the USV's hull in the hand-fed cases [m]


def _hull_log(static=np.zeros((0, 3)), goal=(1000.0, 1000.0), ids=(1,)):
    return EncounterLog(domain=D, static_obstacles=static, goal=goal, vessel_ids=list(ids),
                        goal_tolerance_m=10.0, start_xy=None, start_yaw=None,
                        usv_length=L_USV, usv_beam=B_USV)


def test_abeam_pass_at_5_m_is_no_collision():
    y = 5.0 + B_USV / 2 + 12.0 / 2  # hull to hull 5 m abeam of a 60 x 12 m vessel
    log = _hull_log(goal=(300.0, y))
    for k, x in enumerate(np.arange(-300.0, 300.5, 0.5)):
        log.update(0.1, 0.1 * (k + 1), x, y, 0.0, 5.0, _row(0.0, 0.0, speed=0.0), 0.0)
    s = log.summary()
    assert s['reached_goal'] and s['collisions'] == 0 and s['collision_time_s'] == 0.0
    cpa = s['cpa']['1']
    assert cpa['hull_m'] == pytest.approx(5.0) and cpa['centre_m'] == pytest.approx(y)
    assert cpa['centre_t_s'] == pytest.approx(0.1 * 601)  # at x = 0
    assert cpa['hull_t_s'] < cpa['centre_t_s']  # 5 m as soon as the hulls overlap in x
    assert s['min_distance_m']['1'] == pytest.approx(y)
    # 21 m from its centre is inside the vessel's domain: a red-zone entry, so not safe
    assert s['red_zone_entries'] == 1 and s['red_zone_time_s'] > 0
    assert [e['kind'] for e in s['events']] == ['red_zone']
    assert not s['safe'] and not s['safe_except_goal']


def test_head_on_through_pass_is_one_collision():
    log = _hull_log()
    dt, first = 0.1, None
    for k in range(1, 800):  # USV east at 5 m/s from x = -200, vessel west at 4 m/s from 200
        t = dt * k
        xu, xv = -200.0 + 5.0 * t, 200.0 - 4.0 * t
        log.update(dt, t, xu, 0.0, 0.0, 5.0, _row(xv, 0.0, heading=math.pi), 0.0)
        if first is None and xv - xu <= (L_USV + 60.0) / 2:
            first = (t, xu)
    s = log.summary()
    assert s['collisions'] == 1
    # overlapping while |xv - xu| <= 70 m: from t = 330/9 to 470/9 s
    assert s['collision_time_s'] == pytest.approx(140 / 9, abs=dt)
    hits = [e for e in s['events'] if e['kind'] == 'collision']
    assert len(hits) == 1 and hits[0]['id'] == 1
    assert hits[0]['t_s'] == pytest.approx(first[0]) and hits[0]['x'] == pytest.approx(first[1])
    assert hits[0]['y'] == 0.0
    assert s['cpa']['1']['hull_m'] == 0.0 and s['cpa']['1']['centre_m'] < 5.0
    assert not s['safe'] and not s['safe_except_goal']


def _pass_island(y, radius=50.0):
    log = _hull_log(static=np.array([[0.0, 0.0, radius]]), goal=(400.0, y), ids=())
    for k, x in enumerate(np.arange(-400.0, 401.0, 1.0)):
        log.update(0.2, 0.2 * (k + 1), x, y, 0.0, 5.0, np.zeros((0, 9)), 0.0)
    return log.summary()


def test_island_margin_intrusion_and_grounding():
    sd = D.usv_safety_distance
    s = _pass_island(50.0 + B_USV / 2 + 0.5 * sd)  # clearance 0.5 SD abeam
    assert s['reached_goal'] and s['margin_intrusions'] == 1 and s['groundings'] == 0
    assert s['static_contacts'] == 0  # the centre stays outside radius + SD (eq. 11)
    assert 0 < s['margin_time_s'] < 100 and s['grounding_time_s'] == 0.0
    (ev,) = s['events']
    assert ev['kind'] == 'margin' and ev['id'] == 0 and -L_USV / 2 - 50 < ev['x'] < 0
    assert not s['safe'] and not s['safe_except_goal']
    # the hull's side touches the island's top (0, 50) while |x| <= L / 2: 81 steps of 1 m
    s = _pass_island(50.0 + B_USV / 2)
    assert s['groundings'] == 1 and s['margin_intrusions'] == 1
    assert s['grounding_time_s'] == pytest.approx(81 * 0.2)
    assert [e['kind'] for e in s['events']] == ['margin', 'grounding']
    assert s['events'][1]['x'] == -L_USV / 2 and not s['safe']
    s = _pass_island(50.0 + B_USV / 2 + 1.5 * sd)  # clear of the margin
    assert s['margin_intrusions'] == 0 and s['groundings'] == 0 and s['safe']


def test_clean_arrival_is_safe_and_points_still_work():
    log = _hull_log(static=np.array([[0.0, 500.0, 50.0]]), goal=(300.0, 0.0))
    for k, x in enumerate(np.arange(-300.0, 301.0, 1.0)):
        log.update(0.2, 0.2 * (k + 1), x, 0.0, 0.0, 5.0, _row(0.0, -900.0), 0.0)
    s = log.summary()
    assert s['reached_goal'] and s['safe'] and s['safe_except_goal'] and s['events'] == []
    assert s['cpa']['1']['centre_m'] == pytest.approx(900.0)
    assert s['cpa']['1']['hull_m'] == pytest.approx(900.0 - 6.0 - 10.0)
    json.dumps(s)  # the summary file is JSON
    # old callers: the USV is a point (its default hull), the same head-on pass collides
    # only when the centre enters the vessel's footprint
    log = _log()
    log.update(0.1, 0.1, 0.0, 0.0, 0.0, 5.0, _row(25.0, 0.0), 0.0)
    log.update(0.1, 0.2, 0.0, 0.0, 0.0, 5.0, _row(35.0, 0.0), 0.0)
    s = log.summary()
    assert s['collisions'] == 1 and s['cpa']['1']['hull_m'] == 0.0
    assert s['collision_time_s'] == pytest.approx(0.1)


def test_simulation_judges_the_full_scale_hull(scenario):
    params = load_vessel_params()
    sim = Simulation(scenario, params)
    enc = sim.encounters
    assert enc.usv_length == pytest.approx(params.length * params.scale_lambda)
    assert enc.usv_beam == pytest.approx(params.beam * params.scale_lambda)
    sim.run(1.0)
    s = sim.summary()
    for key in ('collisions', 'collision_time_s', 'groundings', 'grounding_time_s',
                'margin_intrusions', 'margin_time_s', 'red_zone_time_s', 'cpa', 'events',
                'safe', 'safe_except_goal'):
        assert key in s, key


def test_hull_figures_match_an_exact_test_every_step():
    """The skipped exact tests change no figure: cpa and collisions against a brute-force
    vectorised rect_rect_distance at every step, with turning, crossing traffic."""
    rng = np.random.default_rng(11)
    n, dt = 6, 0.5
    p0 = rng.uniform(-400, 400, (n, 2))
    h = rng.uniform(-math.pi, math.pi, n)
    v = rng.uniform(1, 8, n)
    rate = rng.uniform(-0.02, 0.02, n)  # [rad/s] turning vessels
    size = np.column_stack([rng.uniform(20, 150, n), rng.uniform(5, 30, n)])
    log = _hull_log(ids=range(1, n + 1))
    best = np.full(n, np.inf)
    best_t = np.zeros(n)
    entries, was = 0, np.zeros(n, dtype=bool)
    for k in range(1, 400):
        t = dt * k
        heads = h + rate * t
        xy = p0 + (v * t)[:, None] * np.column_stack([np.cos(h), np.sin(h)])
        x, y, yaw = 3.0 * t - 300, 100 * math.sin(0.01 * t), 0.3 * math.cos(0.01 * t)
        rows = np.column_stack([np.arange(1, n + 1), xy, np.zeros((n, 2)), heads, v, size])
        log.update(dt, t, x, y, yaw, 3.0, rows, 0.0)
        hull = rect_rect_distance(footprint(x, y, yaw, L_USV, B_USV),
                                  footprint(xy[:, 0], xy[:, 1], heads, size[:, 0], size[:, 1]))
        better = hull < best
        best[better], best_t[better] = hull[better], t
        entries += int(np.count_nonzero((hull <= 0) & ~was))
        was = hull <= 0
    s = log.summary()
    assert [s['cpa'][str(i + 1)]['hull_m'] for i in range(n)] == pytest.approx(best, abs=1e-9)
    assert [s['cpa'][str(i + 1)]['hull_t_s'] for i in range(n)] == pytest.approx(best_t)
    assert s['collisions'] == entries and entries > 0
    calls = log.exact_hull_tests  # counted by the compiled judging
    print(f'{calls} exact hull tests in {399 * n} vessel-steps')
    assert 0 < calls < 0.8 * 399 * n  # the skips happen


def test_compiled_hypot_and_remainder_are_cpythons():
    """The compiled judging's hypot is CPython's math.hypot bit for bit (the C library's,
    which numba and numpy call, differs in the last bit for ~0.5 % of arguments), and its
    remainder is math.remainder: the figures are the pure-Python update's."""
    from usv_sim import _judge
    rng = np.random.default_rng(5)
    a = rng.normal(0.0, 300.0, 20000) * rng.choice([1.0, 1e-3, 1e-9], 20000)
    b = rng.normal(0.0, 300.0, 20000)
    assert [_judge.py_hypot(x, y) for x, y in zip(a.tolist(), b.tolist())] == \
        [math.hypot(x, y) for x, y in zip(a.tolist(), b.tolist())]
    for x in (0.0, -0.0, math.pi, -math.pi, 3 * math.pi, 1e-300, 7.5, -12.0, math.tau):
        assert _judge.py_remainder(x, math.tau) == math.remainder(x, math.tau)
    assert _judge.py_hypot(0.0, 0.0) == 0.0 and _judge.py_hypot(5e-320, 3e-320) == \
        math.hypot(5e-320, 3e-320)
