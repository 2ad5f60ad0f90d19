"""Traffic that behaves like traffic (issue 19, part 3): per-vessel behaviour, colregs vessels
that give way to the USV, the traffic modes, and scenario routes that keep clear of islands.

The USV is driven analytically (a straight line at constant speed) through the real
:class:`usv_sim.traffic.Traffic`, and through the real :class:`usv_sim.simulation.Simulation`
for the plumbing; no mocks.
"""

from __future__ import annotations

import copy
import importlib.util
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.colregs import ColregParams, wrap_pi
from usv_interfaces_py.params import ConfigError
from usv_interfaces_py.scenario import ScenarioError, Vessel, load_scenario, scenario_from_dict
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim import node_config
from usv_sim.node_config import SimulatorConfig
from usv_sim.simulation import Simulation
from usv_sim.traffic import (ALTERATION_DEG, LAND_CLEARANCE_M, TRAFFIC_MODES, Traffic,
                             with_traffic)

ROOT = Path(__file__).resolve().parent.parent


def _load_generator():
    spec = importlib.util.spec_from_file_location('make_scenarios',
                                                  ROOT / 'scripts' / 'make_scenarios.py')
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault('make_scenarios', mod)  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


gen = _load_generator()


# -- helpers ---------------------------------------------------------------------------------

def _drive(vessels, usv_xy, usv_yaw, usv_speed, t_end, dt=0.5):
    """Advance a Traffic with a USV on a straight line; rows (t, ux, uy, states...)."""
    tr = Traffic(vessels)
    c, s = math.cos(usv_yaw), math.sin(usv_yaw)
    rows = []
    for k in range(1, int(round(t_end / dt)) + 1):
        t = k * dt
        ux, uy = usv_xy[0] + usv_speed * c * t, usv_xy[1] + usv_speed * s * t
        tr.advance(t, (ux, uy, usv_yaw), (usv_speed, 0.0, 0.0))
        rows.append((t, ux, uy, tr.states(t)))
    return tr, rows


def _series(rows, i=0):
    t = np.array([r[0] for r in rows])
    u = np.array([(r[1], r[2]) for r in rows])
    st = np.array([r[3][i] for r in rows])
    rng = np.hypot(st[:, 1] - u[:, 0], st[:, 2] - u[:, 1])
    return t, u, st, rng


def _polyline_distance(x, y, pts):
    best = math.inf
    for a, b in zip(pts, pts[1:]):
        a, b = np.asarray(a, float), np.asarray(b, float)
        d = b - a
        f = min(max(np.dot((x, y) - a, d) / np.dot(d, d), 0.0), 1.0)
        best = min(best, float(np.hypot(*((x, y) - (a + f * d)))))
    return best


def _check_gives_way(vessel, usv_xy, usv_yaw, usv_speed, kind, t_end, ref_pts, ref_course,
                     returns=True):
    tr, rows = _drive([vessel], usv_xy, usv_yaw, usv_speed, t_end)
    t, u, st, rng = _series(rows)
    ev = tr.events()
    assert ev and ev[0]['event'] == 'give_way' and ev[0]['kind'] == kind, ev
    resumes = [e for e in ev if e['event'] == 'resume']
    assert resumes, ev
    # the CPA of the encounter: the closest approach before it resumed its route
    first = t <= resumes[0]['t']
    k_cpa = int(np.argmin(np.where(first, rng, np.inf)))
    t_cpa = t[k_cpa]
    assert ev[0]['t'] < t_cpa <= resumes[0]['t']
    # the alteration is to starboard (clockwise: the heading falls) by >= 30 deg before CPA
    dh = np.degrees([wrap_pi(h - ref_course) for h in st[:, 5]])
    before = t < t_cpa
    assert dh[before].min() <= -30.0
    assert dh[before].min() >= -ALTERATION_DEG - 1.0
    assert dh[before].max() <= 1e-9  # never to port before CPA
    # the turn-rate limit: at most 1 deg/s (0.5 deg per 0.5 s step)
    steps = np.abs(np.degrees([wrap_pi(b - a) for a, b in zip(st[:-1, 5], st[1:, 5])]))
    assert steps.max() <= 0.5 + 1e-9
    # it keeps clear (never closer than half the risk range, resuming included), where the
    # passive vessel would have hit the USV
    assert rng.min() > 0.5 * ColregParams().risk_cpa_m
    _, prow = _drive([replace(vessel, behaviour='')], usv_xy, usv_yaw, usv_speed, t_end)
    assert _series(prow)[3].min() < 50.0
    if not returns:
        return tr, t, st, rng
    # past CPA it resumed and returns to its route
    assert [e['event'] for e in ev] == ['give_way', 'resume']
    off = np.array([_polyline_distance(x, y, ref_pts) for x, y in st[:, 1:3]])
    k_res = int(np.searchsorted(t, resumes[0]['t']))
    assert off[k_res] > 500.0  # it was well off its route when it resumed
    assert off[-1] < 0.05 * off[k_res] and off[-1] < 30.0
    return tr, t, st, rng


# -- behaviours in scenario files -----------------------------------------------------------

BASE = {
    'name': 'base',
    'bounds': {'x_min': 0.0, 'x_max': 300.0, 'y_min': 0.0, 'y_max': 300.0},
    'grid_resolution': 10.0,
    'start': {'x': 20.0, 'y': 150.0, 'heading_deg': 0.0, 'speed': 5.0},
    'goal': {'x': 280.0, 'y': 150.0},
    'vessels': [{'id': 1, 'x': 150.0, 'y': 20.0, 'heading_deg': 90.0, 'speed': 3.0,
                 'length': 20.0, 'beam': 5.0}],
    'optimizer': {'population': 10},
}


def _with_vessel(**keys):
    data = copy.deepcopy(BASE)
    data['vessels'][0].update(keys)
    return data


def test_behaviour_is_parsed_and_absent_is_empty():
    assert scenario_from_dict(copy.deepcopy(BASE)).vessels[0].behaviour == ''
    for b in ('straight', 'colregs'):
        assert scenario_from_dict(_with_vessel(behaviour=b)).vessels[0].behaviour == b
    sc = scenario_from_dict(_with_vessel(behaviour='route', route=[[150.0, 200.0]]))
    assert sc.vessels[0].behaviour == 'route' and sc.vessels[0].route == ((150.0, 200.0),)


@pytest.mark.parametrize('keys, words', [
    (dict(behaviour='zigzag'), ['vessels[0].behaviour', "'zigzag'", 'straight', 'colregs']),
    (dict(behaviour=3), ['vessels[0].behaviour', '3']),
    (dict(behaviour=''), ['vessels[0].behaviour', "''"]),
    (dict(behaviour='route'), ['vessels[0].behaviour', 'route', 'needs a route']),
])
def test_bad_behaviour_is_refused_naming_the_field(keys, words):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_with_vessel(**keys), source='bad.yaml')
    assert err.value.field == 'vessels[0].behaviour'
    for w in words:
        assert w in str(err.value)
    assert str(err.value).startswith('bad.yaml: ')


def test_traffic_refuses_an_unknown_behaviour():
    with pytest.raises(ValueError, match="vessel 7 behaviour = 'zigzag'"):
        Traffic([Vessel(7, 0.0, 0.0, 0.0, 1.0, 10.0, 2.0, behaviour='zigzag')])


# -- straight and route vessels: analytic, bit-identical ----------------------------------

def _analytic(v: Vessel, t: float, route=None):
    """The formula of the analytic traffic, written out independently."""
    route = v.route if route is None else route
    s = v.speed * max(t, 0.0)
    if not route:
        h = v.heading
        x, y = v.x + math.cos(h) * s, v.y + math.sin(h) * s
    else:
        pts = [(v.x, v.y)] + list(route)
        x = y = h = None
        acc = 0.0
        for a, b in zip(pts, pts[1:]):
            L = math.hypot(b[0] - a[0], b[1] - a[1])
            h = math.atan2(b[1] - a[1], b[0] - a[0])
            if s < acc + L:
                f = (s - acc) / L
                x, y = a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])
                break
            acc += L
        if x is None:  # beyond the end: along the last leg
            ex = s - acc
            x, y = pts[-1][0] + math.cos(h) * ex, pts[-1][1] + math.sin(h) * ex
    return (v.id, x, y, v.speed * math.cos(h), v.speed * math.sin(h), h, v.speed, v.length,
            v.beam)


def test_straight_and_route_vessels_are_the_analytic_formula():
    route = ((300.0, 40.0), (300.0, 400.0), (-100.0, 400.0))
    vs = [Vessel(1, 10.0, 20.0, 0.3, 2.5, 60.0, 10.0),
          Vessel(2, 10.0, 20.0, 0.0, 3.0, 60.0, 10.0, route=route),
          Vessel(3, 10.0, 20.0, 0.0, 3.0, 60.0, 10.0, route=route, behaviour='route'),
          Vessel(4, 10.0, 20.0, 1.1, 4.0, 60.0, 10.0, route=route, behaviour='straight')]
    tr = Traffic(vs)
    ts = [0.0, 0.05, 7.3, 100.0, 133.33, 250.0, 1000.0, 4000.0]
    for t in ts:
        got = tr.states(t)
        for i, v in enumerate(vs):
            want = np.array(_analytic(v, t, route=() if v.behaviour == 'straight' else None))
            assert np.allclose(got[i], want, rtol=0, atol=1e-9), (v.id, t)
    # advancing (with a USV right on top of them) changes nothing, bit for bit
    before = [tr.states(t).copy() for t in ts]
    for k in range(1, 200):
        tr.advance(k * 0.5, (100.0, 100.0, 0.0), (2.0, 0.0, 0.0))
    assert all(np.array_equal(b, tr.states(t)) for b, t in zip(before, ts))
    assert not tr.reactive and tr.events() == []


def test_colregs_vessels_leave_the_others_bit_identical():
    others = [Vessel(1, 5000.0, 2000.0, math.pi, 5.0, 200.0, 33.0),
              Vessel(3, 2000.0, -400.0, math.pi / 2, 4.0, 150.0, 25.0,
                     route=((2000.0, 2500.0), (3000.0, 3000.0)))]
    reactive = Vessel(2, 4900.0, 2100.0, math.pi, 5.0, 200.0, 33.0, behaviour='colregs')
    plain = Traffic(others)
    mixed = Traffic([others[0], reactive, others[1]])
    for k in range(1, 2001):
        t = k * 0.5
        mixed.advance(t, (500.0 + 2.5 * t, 2000.0, 0.0), (2.5, 0.0, 0.0))
        a, b = plain.states(t), mixed.states(t)
        assert np.array_equal(a, b[[0, 2]])
    assert mixed.events()  # the reactive one did react


def test_simulation_without_colregs_vessels_matches_analytic_traffic(params):
    sc = load_scenario(ROOT / 'config' / 'encounters' / 'three_ships_v5.yaml')
    sim = Simulation(sc, params)
    ref = Traffic(sc.vessels)
    for _ in range(400):
        sim.hold()
        assert np.array_equal(sim.vessels(), ref.states(sim.time))


# -- colregs vessels give way ---------------------------------------------------------------

def test_head_on_gives_way_to_starboard_and_returns_to_its_route():
    # headon_v2p5: the vessel comes down the USV's line; CPA at t = 600 s when passive; its
    # route bends after the encounter, and it must come back to that route
    route = ((1000.0, 2000.0), (0.0, 1200.0))
    v = Vessel(1, 5000.0, 2000.0, math.pi, 5.0, 200.0, 33.0, route=route, behaviour='colregs')
    tr, t, st, rng = _check_gives_way(v, (500.0, 2000.0), 0.0, 2.5, 'head_on', 2600.0,
                                      [(5000.0, 2000.0), *route, (-1e5, -78800.0)], math.pi)
    # head-on: it passed the USV port to port (the USV on its port side at CPA)
    k = int(np.argmin(rng))
    from usv_interfaces_py.colregs import relative_bearing
    u = (500.0 + 2.5 * t[k], 2000.0)
    assert 180.0 < relative_bearing(st[k, 1], st[k, 2], st[k, 5], *u) < 360.0
    # and it ends on the route's last leg, on its course
    last = math.atan2(1200.0 - 2000.0, 0.0 - 1000.0)
    assert abs(math.degrees(wrap_pi(st[-1, 5] - last))) < 3.0


def test_crossing_give_way_alters_to_starboard_and_returns_to_its_track():
    # crossing_port_v2p5: the vessel comes from the north, the USV on its starboard side
    v = Vessel(1, 2000.0, 3800.0, -math.pi / 2, 3.0, 100.0, 17.0, behaviour='colregs')
    tr, t, st, rng = _check_gives_way(v, (500.0, 2000.0), 0.0, 2.5, 'crossing_give_way',
                                      3000.0, [(2000.0, 3800.0), (2000.0, -1e6)],
                                      -math.pi / 2)
    # Rule 15: it passed astern of the USV (crossed the USV's line behind it)
    k = int(np.argmin(np.abs(st[:, 2] - 2000.0)))
    assert st[k, 1] < 500.0 + 2.5 * t[k]


def test_overtaking_vessel_gives_way():
    # overtaken_v5: a fast vessel comes up from behind on the USV's line
    v = Vessel(1, 500.0, 2000.0, 0.0, 7.5, 120.0, 20.0, behaviour='colregs')
    # (it gains only 1.1 m/s on the USV while altered: it holds on for a long time and
    # meets the USV again when it rejoins its line ahead, so no return check here)
    _check_gives_way(v, (1500.0, 2000.0), 0.0, 5.0, 'overtaking', 2500.0,
                     [(500.0, 2000.0), (1e6, 2000.0)], 0.0, returns=False)


def test_stand_on_vessel_keeps_course_and_speed():
    # crossing_starboard_v2p5: the USV is on the vessel's port side: it stands on, exactly
    # as a vessel without the behaviour
    v = Vessel(1, 2000.0, -400.0, math.pi / 2, 4.0, 150.0, 25.0, behaviour='colregs')
    tr, rows = _drive([v], (500.0, 2000.0), 0.0, 2.5, 1200.0)
    assert tr.events() == []
    _, _, st, rng = _series(rows)
    assert rng.min() < 50.0  # the risk was there all along
    for t, _, _, s in rows[::50]:
        assert np.array_equal(s[0], np.array(_analytic(replace(v, behaviour=''), t)))


def _island_clearance(tr, sc, usv_speed, t_end=4000.0, dt=0.5):
    """Smallest hull-to-island-edge distance [m] of vessel 0 inside the bounds, the USV on
    its straight line."""
    x0, y0, _, _ = sc.start
    worst = math.inf
    for k in range(1, int(t_end / dt) + 1):
        t = k * dt
        tr.advance(t, (x0 + usv_speed * t, y0, 0.0), (usv_speed, 0.0, 0.0))
        s = tr.states(t)[0]
        b = sc.bounds
        if b[0] <= s[1] <= b[1] and b[2] <= s[2] <= b[3]:
            for ox, oy, r in sc.static_obstacles:
                worst = min(worst, math.hypot(s[1] - ox, s[2] - oy) - r - s[7] / 2)
    return worst


@pytest.mark.parametrize('name, usv_speed', [('strait_v2p5', 2.5), ('strait_v5', 5.0)])
def test_colregs_vessel_never_alters_into_land(name, usv_speed):
    sc = with_traffic(load_scenario(ROOT / 'config' / 'encounters' / f'{name}.yaml'),
                      'compliant')
    # told nothing of the islands, the 35 deg alteration and the way back run aground
    blind = Traffic(sc.vessels)
    assert _island_clearance(blind, sc, usv_speed) < 0
    tr = Traffic(sc.vessels, islands=sc.static_obstacles)
    assert _island_clearance(tr, sc, usv_speed) >= LAND_CLEARANCE_M - 5.0
    ev = tr.events()
    gw = [e for e in ev if e['event'] == 'give_way']
    assert gw and gw[0]['kind'] == 'head_on'  # it still gives way, by as much as there is room
    assert math.degrees(wrap_pi(gw[0]['course_deg'] * math.pi / 180 - sc.vessels[0].heading)) \
        <= -10.0 + 1e-9


def test_tracks_noise_works_for_colregs_vessels():
    v = Vessel(1, 5000.0, 2000.0, math.pi, 5.0, 200.0, 33.0, behaviour='colregs')
    trs = [Traffic([v], sigma_pos=5.0, sigma_vel=0.2, rng=np.random.default_rng(4))
           for _ in range(2)]
    for tr in trs:
        for k in range(1, 400):
            tr.advance(k * 0.5, (500.0 + 1.25 * k, 2000.0, 0.0), (2.5, 0.0, 0.0))
    a, b = trs[0].tracks(199.5), trs[1].tracks(199.5)
    truth = trs[0].states(199.5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:, 1:5], truth[:, 1:5])
    assert np.allclose(a[:, 1:3], truth[:, 1:3], atol=30.0)
    assert abs(truth[0, 5] - math.pi) > math.radians(30)  # it is turning away


# -- traffic modes -----------------------------------------------------------------------------

def test_with_traffic_modes():
    sc = load_scenario(ROOT / 'config' / 'workspace2.yaml')
    sc = replace(sc, vessels=tuple(replace(v, behaviour='colregs') if v.id == 4 else v
                                   for v in sc.vessels))
    assert with_traffic(sc, 'passive') is sc
    comp = with_traffic(sc, 'compliant')
    assert [v.behaviour for v in comp.vessels] == ['colregs'] * len(sc.vessels)
    mixed = with_traffic(sc, 'mixed')
    assert [v.behaviour for v in mixed.vessels] == \
        ['colregs' if v.id % 2 else '' for v in sc.vessels]
    # only the behaviour changes (routes, poses kept)
    assert [replace(v, behaviour='') for v in mixed.vessels] == \
        [replace(v, behaviour='') for v in sc.vessels]
    with pytest.raises(ValueError, match="traffic mode 'rogue'.*passive, compliant, mixed"):
        with_traffic(sc, 'rogue')
    assert node_config.TRAFFIC_MODES == TRAFFIC_MODES


def test_simulator_node_traffic_parameter():
    assert SimulatorConfig.defaults().traffic == 'passive'
    assert SimulatorConfig.from_values({'traffic': 'mixed'}).traffic == 'mixed'
    with pytest.raises(ConfigError) as err:
        SimulatorConfig.from_values({'traffic': 'rogue'})
    assert 'traffic' in str(err.value) and "'rogue'" in str(err.value)


def test_simulator_node_builds_its_simulation_with_the_traffic_mode():
    from usv_sim.node import build_simulation
    path = str(ROOT / 'config' / 'encounters' / 'three_ships_v5.yaml')
    for mode, want in (('passive', ['', '', '']), ('compliant', ['colregs'] * 3),
                       ('mixed', ['colregs', '', 'colregs'])):
        sim = build_simulation(SimulatorConfig.from_values({'scenario': path, 'traffic': mode}))
        assert [v.behaviour for v in sim.scenario.vessels] == want
        assert sim.traffic.reactive == (mode != 'passive')


@pytest.fixture(scope='module')
def params():
    return load_vessel_params(ROOT / 'config' / 'cybership2.yaml')


def test_simulation_plumbs_the_usv_into_compliant_traffic(params):
    # the USV holds at its start (frozen, heading east); the head-on vessel gives way to it
    sc = with_traffic(load_scenario(ROOT / 'config' / 'encounters' / 'headon_v5.yaml'),
                      'compliant')
    sim = Simulation(sc, params)
    for _ in range(int(120 / sim.dt)):
        sim.hold()
    ev = sim.traffic.events()
    # (it starts 5000 m off, at the edge of stage 1: it acts at its next decision, 1 s on)
    assert ev and ev[0]['kind'] == 'head_on' and ev[0]['t'] < 1.0 + 2 * sim.dt
    v = sim.vessels()[0]
    assert math.degrees(wrap_pi(v[5] - math.pi)) == pytest.approx(-ALTERATION_DEG)
    assert v[2] > 2000.0 + 200.0  # turned to its starboard (north, for a vessel heading west)


# -- scenario routes keep clear of islands -----------------------------------------------------

def test_track_check_catches_a_track_through_an_island():
    islands = [(6000.0, 5150.0, 400.0)]
    bounds = (0.0, 10000.0, 0.0, 10000.0)
    through = [(11150.0, 5000.0), (1150.0, 5000.0)]
    with pytest.raises(AssertionError, match='island 0'):
        gen.check_track_clear('w', 1, through, 250.0, islands, bounds)
    # 100 m short of the clearance also fails; just clear passes, with its clearance
    edge = 5150.0 - 400.0
    near = [(11150.0, edge - 125.0 - 99.0), (1150.0, edge - 125.0 - 99.0)]
    with pytest.raises(AssertionError):
        gen.check_track_clear('w', 1, near, 250.0, islands, bounds)
    ok = [(11150.0, edge - 125.0 - 101.0), (1150.0, edge - 125.0 - 101.0)]
    assert gen.check_track_clear('w', 1, ok, 250.0, islands, bounds) == pytest.approx(101.0)
    # outside the bounds it does not count
    assert gen.track_clearance(through, 250.0, islands, (0.0, 5000.0, 0.0, 10000.0))[0] > 100
    # a route's bend: the second leg goes through
    bend = [(1000.0, 1000.0), (6000.0, 1000.0), (6000.0, 9000.0)]
    assert gen.track_clearance(bend, 250.0, islands, bounds)[1] == 0


def test_generator_routes_go_round_islands_after_the_meeting():
    w = gen.workspace1()
    gen.place(w)
    v1 = next(s for s in w.ships if s.id == 1)
    assert v1.route  # it used to sail through island 4 after its encounter
    straight = gen.truncate(gen.polyline(replace(v1, route=[])), v1.speed * gen.T_RUN)
    assert gen.track_clearance(straight, v1.length, w.islands, w.bounds)[0] < 0
    assert gen.check_track_clear(w.name, 1, gen.run_track(v1), v1.length, w.islands,
                                 w.bounds) >= gen.TRACK_CLEARANCE
    # the route leaves the line only after the meeting point
    h = math.radians(v1.heading_deg)
    first = v1.route[0]
    along = (first[0] - v1.x) * math.cos(h) + (first[1] - v1.y) * math.sin(h)
    assert along >= v1.speed * v1.t_meet + gen.AFTER_MEET_M - 1e-6


@pytest.mark.parametrize('name', ['workspace1', 'workspace2'])
def test_scenario_files_tracks_clear_islands_in_the_simulator(name):
    """The files as the simulator sails them (usv_sim.traffic, sampled every 5 s over the
    run): every hull stays TRACK_CLEARANCE off every island while inside the bounds, and
    each vessel is still at its meeting point on time (from the file's header)."""
    sc = load_scenario(ROOT / 'config' / f'{name}.yaml')
    tr = Traffic(sc.vessels)
    x0, x1, y0, y1 = sc.bounds
    L = {v.id: v.length for v in sc.vessels}
    for t in np.arange(0.0, gen.T_RUN + 1.0, 5.0):
        for row in tr.states(float(t)):
            x, y = row[1], row[2]
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                continue
            for ox, oy, r in sc.static_obstacles:
                d = math.hypot(x - ox, y - oy) - r - L[int(row[0])] / 2
                assert d >= gen.TRACK_CLEARANCE - 1.0, (name, int(row[0]), float(t), d)
    assert sum(bool(v.route) for v in sc.vessels) >= 2
    w = {'workspace1': gen.workspace1, 'workspace2': gen.workspace2}[name]()
    gen.place(w)
    for s in w.ships:
        row = tr.states(s.t_meet)[list(tr.ids).index(s.id)]
        assert math.hypot(row[1] - s.meet[0], row[2] - s.meet[1]) < 1.0
