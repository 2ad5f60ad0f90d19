"""The rules checked on the plan (usv_planner.compliance): the predicted hard flags on
hand-built tracks, flagged and not, and the rule-keeping manoeuvre."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.colregs import GIVE_WAY, HEAD_ON, STAND_ON, relative_bearing
from usv_interfaces_py.scenario import Vessel, load_scenario
from usv_planner.compliance import Watch, predicted_flags, rule_keeping_manoeuvre

ROOT = Path(__file__).resolve().parent.parent
NORTH = math.pi / 2  # ENU yaw of a USV heading north


def track(legs, x=0.0, y=0.0, step=5.0) -> np.ndarray:
    """Rows (t, x, y, heading, speed) from (x, y) at t = 0 along ``legs`` of (compass course
    [deg], speed [m/s], duration [s])."""
    rows, t = [(0.0, x, y, NORTH, 0.0)], 0.0
    for course, speed, duration in legs:
        yaw = math.radians(90.0 - course)
        for _ in range(int(round(duration / step))):
            x += speed * step * math.cos(yaw)
            y += speed * step * math.sin(yaw)
            t += step
            rows.append((t, x, y, yaw, speed))
    return np.array(rows)


def watch(kind, x, y, compass_deg, speed, first=None) -> Watch:
    yaw = math.radians(90.0 - compass_deg)
    return Watch(1, kind, NORTH, x, y, speed * math.cos(yaw), speed * math.sin(yaw), 0.0,
                 first)


def flags(rows, w) -> list[str]:
    return predicted_flags(rows, 0.0, [w]).get(1, [])


def test_head_on_straight_on_passes_starboard_to_starboard():
    """A head-on vessel 300 m to starboard of the USV's line: holding on passes it on the
    starboard side (sts); a 45 deg alteration to starboard early passes it port to port."""
    w = watch(HEAD_ON, 300.0, 4000.0, 180.0, 2.5)
    assert flags(track([(0.0, 2.5, 1200.0)]), w) == ['sts']
    assert flags(track([(0.0, 2.5, 100.0), (45.0, 2.5, 600.0), (0.0, 2.5, 600.0)]), w) == []


def test_a_first_alteration_to_port_is_flagged_only_while_none_was_seen():
    w = watch(HEAD_ON, -600.0, 4000.0, 180.0, 2.5)
    port = track([(0.0, 2.5, 100.0), (330.0, 2.5, 1100.0)])
    assert 'port_first' in flags(port, w)
    assert 'port_first' not in flags(port, replace(w, first='starboard'))
    # a small weave below the detectable 10 deg is no alteration
    weave = track([(0.0, 2.5, 100.0), (355.0, 2.5, 100.0), (5.0, 2.5, 100.0),
                   (0.0, 2.5, 900.0)])
    assert 'port_first' not in flags(weave, w)


def test_give_way_crossing_ahead_and_astern():
    """A vessel from starboard crossing west: the USV crosses its track line ahead of it
    when it gets there first (ahead), astern when the vessel has passed (no flag)."""
    late = watch(GIVE_WAY, 3000.0, 1500.0, 270.0, 3.0)  # at x = 0 at t = 1000 s
    early = watch(GIVE_WAY, 1000.0, 1500.0, 270.0, 5.0)  # at x = 0 at t = 200 s
    north = track([(0.0, 2.0, 1000.0)])  # at y = 1500 at t = 750 s
    assert flags(north, late) == ['ahead']
    assert flags(north, early) == []
    # slowed so the vessel passes first: no crossing ahead
    assert flags(track([(0.0, 1.0, 1000.0)]), late) == []


def test_stand_on_port_turn_in_the_close_stage():
    """A vessel crossing from port (heading east): holding course raises nothing; a turn of
    30 deg to port inside the close stage while it is on the port side is Rule 17(c)'s
    wrong; a turn to starboard is not flagged."""
    w = watch(STAND_ON, -2000.0, 1600.0, 90.0, 2.5)
    assert flags(track([(0.0, 2.5, 1200.0)]), w) == []
    assert flags(track([(0.0, 2.5, 200.0), (330.0, 2.5, 1000.0)]), w) == ['stand_on_port']
    assert flags(track([(0.0, 2.5, 200.0), (30.0, 2.5, 1000.0)]), w) == []


def test_a_stand_on_turned_to_starboard_does_not_turn_back_to_its_course_in_the_close_stage():
    """Heading 40 deg (compass), 40 deg to starboard of its reference north, a vessel from
    port in the close stage: turning back onto north is flagged (the hull swings past it),
    back to 20 deg is not; measured from the heading given, a track already on north is not
    turning at all."""
    w = watch(STAND_ON, -1500.0, 800.0, 90.0, 2.5)
    back = track([(40.0, 2.5, 60.0), (0.0, 2.5, 1000.0)])
    part = track([(40.0, 2.5, 60.0), (20.0, 2.5, 1000.0)])
    ne = math.radians(90.0 - 40.0)
    assert predicted_flags(back, 0.0, [w], heading=ne) == {1: ['stand_on_port']}
    assert predicted_flags(part, 0.0, [w], heading=ne) == {}
    assert predicted_flags(track([(0.0, 2.5, 1000.0)]), 0.0, [w], heading=NORTH) == {}


@pytest.fixture(scope='module')
def open_water():
    sc = load_scenario(ROOT / 'config' / 'encounters' / 'headon_v5.yaml')
    return replace(sc, vessels=(), static_obstacles=np.zeros((0, 3)))


def test_rule_keeping_manoeuvre_passes_a_head_on_vessel_port_to_port(open_water):
    """Head-on, the vessel fine on the starboard bow: the fan's manoeuvre raises no flag
    (the vessel passes on the USV's port side at CPA), turns to starboard, keeps out of
    the red zone, and is the smallest such change from the plan's own course (north)."""
    x0, y0 = 2000.0, 1000.0
    v = Vessel(id=1, x=x0 + 200.0, y=y0 + 4000.0, heading=-NORTH, speed=2.5, length=100.0,
               beam=16.0)
    sc = replace(open_water, vessels=(v,))
    w = Watch(1, HEAD_ON, NORTH, v.x, v.y, 0.0, -2.5, 0.0)
    straight = track([(0.0, 2.5, 1200.0)], x0, y0)
    assert predicted_flags(straight, 0.0, [w]) == {1: ['sts']}
    m = rule_keeping_manoeuvre(sc, [x0, y0, NORTH, 2.5, 0.0, 0.0], 0.0, 0.0, [w],
                               plan_course=NORTH, plan_speed=2.5, turn_radius_m=300.0)
    assert m is not None
    rows, course, speed = m
    compass = (90.0 - math.degrees(course)) % 360.0
    assert 0.0 < compass < 90.0 and speed == pytest.approx(2.5)
    assert predicted_flags(rows, 0.0, [w]) == {}
    # at the rows' end the vessel is on the port side or astern, never to starboard ahead
    t, x, y, yaw = rows[-1, :4]
    beta = relative_bearing(x, y, yaw, v.x, v.y - 2.5 * t)
    assert beta > 90.0


def test_no_manoeuvre_when_every_course_breaks_a_rule_or_a_red_zone(open_water):
    """Boxed in by islands on all sides the fan has nothing clear: None (the plan stays)."""
    x0, y0 = 2000.0, 1000.0
    islands = np.array([[x0 + 500.0 * math.cos(a), y0 + 500.0 * math.sin(a), 200.0]
                        for a in np.radians(np.arange(0.0, 360.0, 30.0))])
    sc = replace(open_water, static_obstacles=islands)
    w = Watch(1, HEAD_ON, NORTH, x0 + 200.0, y0 + 4000.0, 0.0, -2.5, 0.0)
    assert rule_keeping_manoeuvre(sc, [x0, y0, NORTH, 2.5, 0.0, 0.0], 0.0, 0.0, [w],
                                  plan_course=NORTH, plan_speed=2.5,
                                  turn_radius_m=300.0) is None


def test_flight_planner_replaces_a_plan_that_breaks_a_rule():
    """A head-on vessel met inside the close stage, fine on the USV's starboard bow: the
    FlightPlanner's plan raises no predicted flag, and a plan that holds on past it
    starboard to starboard (the optimizer's, were the domain all there is) is replaced by
    the ``rule_keeping`` manoeuvre, which passes it port to port; no plan is in force
    after it (the next replan plans from the USV's state and is checked again)."""
    from usv_interfaces_py.scenario import vessel_params_path
    from usv_interfaces_py.vessel import load_vessel_params
    from usv_planner.flight import COMMITTED, FlightParams, FlightPlanner, vessel_defaults
    from usv_planner.replanner import Replanner

    sc = load_scenario(ROOT / 'config' / 'encounters' / 'headon_v2p5.yaml')
    margin, radius = vessel_defaults(load_vessel_params(vessel_params_path(sc)))
    v = Vessel(id=1, x=2300.0, y=1850.0, heading=math.pi, speed=5.0, length=200.0,
               beam=33.0)
    sc = replace(sc, vessels=(v,))
    rp = Replanner(sc, iterations_per_replan=20, seed=0, margin_m=margin)
    fp = FlightPlanner(rp, FlightParams(turn_radius_m=radius))
    tracks = np.array([[v.x, v.y, -v.speed, 0.0, v.length, v.beam, v.id]])
    state = [500.0, 2000.0, 0.0, 2.5, 0.0, 0.0]
    fl = fp.replan(0.0, state, tracks, None, sc.goal, index=0)
    assert fl.ok and fp.role_keeper.encounters[1].kind == HEAD_ON
    w = Watch(1, HEAD_ON, 0.0, v.x, v.y, -v.speed, 0.0, 0.0)
    assert predicted_flags(fl.path, 0.0, [w]) == {}, (fl.outcome, fl.result.warnings)
    # the straight line to the goal, east at 2.5 m/s: the vessel passes on the starboard side
    east = np.array([[t, 500.0 + 2.5 * t, 2000.0, 0.0, 2.5] for t in np.arange(0.0, 2001.0, 10.0)])
    assert predicted_flags(east, 0.0, [w]) == {1: ['sts']}
    out = fp._keep_rules(replace(fl, path=east, outcome=COMMITTED), 0.0, state, tracks, 0.0)
    assert out.outcome == 'rule_keeping'
    assert predicted_flags(out.path, 0.0, [w]) == {}
    assert any(m.startswith('rule keeping: the plan would raise V1 sts')
               for m in out.result.warnings)
    assert out.path[0, 0] == 0.0 and np.allclose(out.path[0, 1:3], state[:2])
    assert fp.current is None


def test_the_fans_allowance_for_the_hull_swing_flags_a_small_port_turn():
    """A give-way track 6 deg to port of the reference: below the judge's 10 deg, so not
    flagged as planned, but flagged with the hull's swing allowed for (the fan's check)."""
    w = watch(GIVE_WAY, 3000.0, 1500.0, 270.0, 5.0)
    small = track([(354.0, 2.5, 1000.0)])
    assert 'port_first' not in flags(small, w)
    got = predicted_flags(small, 0.0, [w], swing_deg=7.5).get(1, [])
    assert 'port_first' in got
    assert 'port_first' not in predicted_flags(track([(6.0, 2.5, 1000.0)]), 0.0, [w],
                                               swing_deg=7.5).get(1, [])


def test_a_stopped_usv_still_has_a_starboard_side():
    """Stopped heading north, a head-on vessel passing 300 m to its east passes starboard to
    starboard (the side is the heading's where the track stands still); 300 m to its west,
    port to port."""
    stopped = track([(0.0, 0.0, 1200.0)])
    assert flags(stopped, watch(HEAD_ON, 300.0, 3000.0, 180.0, 5.0)) == ['sts']
    assert flags(stopped, watch(HEAD_ON, -300.0, 3000.0, 180.0, 5.0)) == []
