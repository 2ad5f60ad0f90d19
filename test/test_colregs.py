"""COLREGs: the shared classification geometry, the role-dependent planning domains, the
judge on hand-built tracks (violations that must and must not be flagged) and the planner's
stable roles (SPEC §8)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py import colregs as C
from usv_interfaces_py.domain import pack_vessels, zone_at
from usv_interfaces_py.scenario import ShipDomain, Vessel
from usv_planner.colregs import RoleKeeper
from usv_sim.colregs_judge import ColregJudge, count_violations, range_score

DOMAIN = ShipDomain(t_sample=60.0, r_min=150.0, dislimit=500.0, usv_safety_distance=50.0,
                    side_ratio=0.5)
ROOT_CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'encounters'
TAGS = np.array([1.0, 0.0, 0.0])


# --- classification ------------------------------------------------------------------------
@pytest.mark.parametrize('target, kind', [
    ((3000.0, 0.0, math.pi, 5.0), C.HEAD_ON),                 # dead ahead, reciprocal
    ((3000.0, 300.0, math.pi - 0.05, 5.0), C.HEAD_ON),       # nearly so
    ((2000.0, -2000.0, math.pi / 2, 4.5), C.GIVE_WAY),       # from starboard, heading north
    ((2000.0, 2000.0, -math.pi / 2, 4.5), C.STAND_ON),       # from port, heading south
    ((1000.0, 0.0, 0.0, 1.0), C.OVERTAKING),                 # slower, ahead, same course
    ((-1000.0, 0.0, 0.0, 6.0), C.OVERTAKEN),                 # faster, astern
    ((-1000.0, -300.0, 0.2, 6.0), C.OVERTAKEN),              # astern on the starboard quarter
    ((3000.0, 0.0, math.radians(140.0), 5.0), C.GIVE_WAY),   # ahead but not reciprocal
])
def test_classify(target, kind):
    assert C.classify(0.0, 0.0, 0.0, 2.5, *target) == kind


def test_relative_bearing_is_clockwise_from_the_bow():
    assert C.relative_bearing(0, 0, 0.0, 0, -1) == pytest.approx(90.0)   # starboard
    assert C.relative_bearing(0, 0, 0.0, 0, 1) == pytest.approx(270.0)   # port
    assert C.relative_bearing(0, 0, math.pi / 2, 1, 0) == pytest.approx(90.0)


def test_cpa():
    t, d = C.cpa(0, 0, 2.5, 0, 3000, 300, -5, 0)
    assert t == pytest.approx(400.0)
    assert d == pytest.approx(300.0)
    t, d = C.cpa(0, 0, 2.5, 0, -3000, 0, -5, 0)  # opening: past
    assert t < 0 and d == pytest.approx(3000.0)


# --- planning domains ----------------------------------------------------------------------
def _red(v, x, y):
    return zone_at(x, y, 0.0, pack_vessels([v], DOMAIN), TAGS, 2.25, 4.0)[0]


def _vessel(role):
    # heading north at (0, 0): starboard is +x, ahead is +y
    return Vessel(1, 0.0, 0.0, math.pi / 2, 5.0, 200.0, 33.0, role=role)


def test_head_on_domain_grows_to_starboard_only():
    from usv_interfaces_py.domain import domain_axes
    fore, stern, side = domain_axes(5.0, 200.0, 33.0, DOMAIN)
    sym, ho = _vessel(''), _vessel(C.HEAD_ON)
    # abeam to starboard, beyond the symmetric side extent: red only with the role
    assert not _red(sym, side + 50.0, 0.0) and _red(ho, side + 50.0, 0.0)
    assert _red(ho, side + C.HEAD_ON_STARBOARD_FACTOR * side - 20.0, 0.0)
    edge = side + C.HEAD_ON_STARBOARD_FACTOR * side
    assert not _red(ho, edge + 20.0, 0.0)
    # wide: at least HEAD_ON_STARBOARD_REACH_M off its track, no starboard-to-starboard pass
    # inside the judge's risk range; to port the same edge
    wide = _vessel(C.ROLE_HEAD_ON_WIDE)
    reach = max(edge, C.HEAD_ON_STARBOARD_REACH_M)
    assert C.HEAD_ON_STARBOARD_REACH_M > C.ColregParams().risk_cpa_m and reach > edge
    assert _red(wide, reach - 20.0, 0.0) and not _red(wide, reach + 20.0, 0.0)
    assert _red(wide, -(side - 5.0), 0.0) and not _red(wide, -(side + 5.0), 0.0)
    # abeam to port: the edge stays where it was
    assert _red(ho, -(side - 5.0), 0.0) and not _red(ho, -(side + 5.0), 0.0)


def test_give_way_domain_reaches_ahead_not_astern():
    from usv_interfaces_py.domain import domain_axes
    fore, stern, side = domain_axes(5.0, 200.0, 33.0, DOMAIN)
    sym, gw = _vessel(''), _vessel(C.GIVE_WAY)
    ahead = fore + 0.8 * C.BOW_EXTENSION_SPEED * C.BOW_EXTENSION * 60.0
    assert not _red(sym, 0.0, ahead) and _red(gw, 0.0, ahead)
    assert _red(gw, 0.0, -(stern - 5.0)) and not _red(gw, 0.0, -(stern + 5.0))


def test_stand_on_act_domain_reaches_astern():
    from usv_interfaces_py.domain import domain_axes
    fore, stern, side = domain_axes(5.0, 200.0, 33.0, DOMAIN)
    act = _vessel(C.ROLE_STAND_ON_ACT)
    assert _red(act, 0.0, -(stern + 0.8 * 5.0 * C.BOW_EXTENSION * 60.0))
    assert not _red(act, 0.0, fore + 5.0)


def test_overtaken_vessel_domain_reaches_far_astern_not_ahead():
    from usv_interfaces_py.domain import domain_axes
    fore, stern, side = domain_axes(5.0, 200.0, 33.0, DOMAIN)
    sym, ot = _vessel(''), _vessel(C.OVERTAKING)
    astern = stern + 0.9 * C.OVERTAKE_REACH * 60.0
    assert not _red(sym, 0.0, -astern) and _red(ot, 0.0, -astern)
    assert not _red(ot, 0.0, -(stern + 1.1 * C.OVERTAKE_REACH * 60.0))
    # ahead and abeam the edge stays where the symmetric domain has it
    assert _red(ot, 0.0, fore - 5.0) and not _red(ot, 0.0, fore + 5.0)
    assert not _red(ot, side + 5.0, 0.0)


def test_hold_domain_is_the_hull_and_safety_distance():
    hold = _vessel(C.ROLE_HOLD)
    assert _red(hold, 0.0, 100.0 + 45.0) and not _red(hold, 0.0, 100.0 + 55.0)
    assert not _red(hold, 16.5 + 60.0, 0.0)


@pytest.mark.parametrize('role', [C.HEAD_ON, C.GIVE_WAY, C.ROLE_STAND_ON_ACT, C.OVERTAKING])
def test_planning_domains_contain_the_symmetric_one(role):
    from usv_interfaces_py.domain import domain_outline, domain_axes
    axes = domain_axes(5.0, 200.0, 33.0, DOMAIN)
    outline = domain_outline(0.0, 0.0, math.pi / 2, axes, 0.98)
    v = _vessel(role)
    assert all(_red(v, x, y) for x, y in outline)


# --- the judge on hand-built tracks --------------------------------------------------------
def _fly(judge, own_turns, target, *, t_end=1400.0, speed=2.5):
    """USV from (0, 0) heading east at ``speed``; ``own_turns``: [(t_from, yaw)] (yaw held
    from t_from on); ``target``: (x, y, heading, speed) at t = 0, straight on."""
    x = y = 0.0
    yaw = 0.0
    tx, ty, th, ts = target
    for k in range(int(t_end) + 1):
        t = float(k)
        for t0, y0 in own_turns:
            if t >= t0:
                yaw = y0
        vx, vy = speed * math.cos(yaw), speed * math.sin(yaw)
        px, py = tx + ts * math.cos(th) * t, ty + ts * math.sin(th) * t
        row = [[1, px, py, ts * math.cos(th), ts * math.sin(th), th, ts, 200.0, 33.0]]
        judge.update(t, x, y, yaw, vx, vy, np.array(row))
        x += vx
        y += vy
    return judge.evaluate()


def _judge():
    return ColregJudge(88.0, 20.0)


HEAD_ON_TARGET = (4500.0, 0.0, math.pi, 5.0)


def test_head_on_port_to_port_is_clean():
    (e,) = _fly(_judge(), [(60.0, math.radians(-35.0)), (400.0, 0.0)], HEAD_ON_TARGET)
    assert e['kind'] == C.HEAD_ON and e['risk']
    assert e['passed'] == 'port' and e['first_alteration'] == 'starboard'
    assert e['violations'] == [] and e['score'] > 0.8


def test_head_on_to_port_is_starboard_to_starboard():
    (e,) = _fly(_judge(), [(60.0, math.radians(35.0)), (400.0, 0.0)], HEAD_ON_TARGET)
    assert e['violations'] == ['sts', 'port_first'] and e['score'] < 0.5


def test_give_way_crossing_ahead_is_flagged_and_astern_is_not():
    target = (2000.0, -2000.0, math.pi / 2, 4.5)  # crosses at (2000, 0) at t = 444 s
    (ahead,) = _fly(_judge(), [], target, speed=5.0)  # at 5 m/s the USV is there at 400 s
    assert ahead['kind'] == C.GIVE_WAY and ahead['risk']
    assert 'ahead' in ahead['violations'] and ahead['crossed'] == 'ahead'
    (astern,) = _fly(_judge(), [(30.0, math.radians(-45.0)), (420.0, math.radians(20.0))],
                     target)
    assert astern['crossed'] == 'astern' and astern['violations'] == []


def test_stand_on_port_turn_is_flagged_keeping_course_is_not():
    target = (2000.0, 2000.0, -math.pi / 2, 4.5)
    (keep,) = _fly(_judge(), [], target, speed=5.0)
    assert keep['kind'] == C.STAND_ON and keep['violations'] == []
    assert keep['scores']['P_hold'] == 0.0
    (port,) = _fly(_judge(), [(250.0, math.radians(40.0))], target, speed=5.0)
    assert port['violations'] == ['stand_on_port'] and port['score'] == 0.0


def test_no_risk_no_violation():
    # head-on but 3 km abeam: the same port turn is no violation
    (e,) = _fly(_judge(), [(60.0, math.radians(35.0))], (4500.0, -3000.0, math.pi, 5.0))
    assert not e['risk'] and e['violations'] == [] and e['score'] is None
    assert count_violations([e]) == 0


def test_range_score_points():
    p = C.ColregParams()
    assert range_score(p.preferred_m + 1, p) == 1.0
    assert range_score(p.minimum_m, p) == pytest.approx(0.8)
    assert range_score(p.collision_m, p) == 0.0


# --- the planner's roles -------------------------------------------------------------------
def _track(x, y, heading, speed, vid=1):
    return np.array([[x, y, speed * math.cos(heading), speed * math.sin(heading), 200.0, 33.0,
                      vid]])


def test_roles_are_stable_and_released_after_cpa():
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    state = [0.0, 0.0, 0.0, 2.5, 0.0, 0.0]
    assert keeper.update(0.0, state, _track(4500.0, 0.0, math.pi, 5.0)) == {1: C.ROLE_HEAD_ON_WIDE}
    # the USV has turned 40 deg to starboard: the geometry alone no longer says head-on
    turned = [500.0, -300.0, math.radians(-40.0), 2.5, 0.0, 0.0]
    assert C.classify(500.0, -300.0, math.radians(-40.0), 2.5, 2500.0, 0.0, math.pi, 5.0) \
        != C.HEAD_ON
    assert keeper.update(200.0, turned, _track(2500.0, 0.0, math.pi, 5.0)) \
        == {1: C.ROLE_HEAD_ON_WIDE}
    # past CPA and 1 km apart: released
    assert keeper.update(800.0, [1500.0, -300.0, 0.0, 2.5, 0.0, 0.0],
                         _track(500.0, 0.0, math.pi, 5.0)) == {}


def test_no_role_without_risk():
    keeper = RoleKeeper(DOMAIN)
    assert keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(4500.0, -2500.0, math.pi, 5.0)) == {}


def test_stand_on_holds_then_acts_when_the_give_way_vessel_does_not():
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    state = [0.0, 0.0, 0.0, 2.5, 0.0, 0.0]
    far = _track(2000.0, 3500.0, -math.pi / 2, 4.5)  # from port, on a collision course
    assert keeper.update(0.0, state, far) == {1: C.ROLE_HOLD}
    # 2 km off and still on a collision course: act
    near = [[1000.0, 0.0, 0.0, 2.5, 0.0, 0.0], _track(2000.0, 1500.0, -math.pi / 2, 4.5)]
    assert keeper.update(400.0, *near) == {1: C.ROLE_STAND_ON_ACT}


def test_stand_on_keeps_holding_when_the_give_way_vessel_acts():
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    state = [0.0, 0.0, 0.0, 2.5, 0.0, 0.0]
    keeper.update(0.0, state, _track(2000.0, 3500.0, -math.pi / 2, 4.5))
    # it altered 40 deg to starboard (heading south-west): the CPA opens past its domain
    gave_way = _track(2000.0, 1500.0, -math.pi / 2 - math.radians(40.0), 4.5)
    assert keeper.update(400.0, [1000.0, 0.0, 0.0, 2.5, 0.0, 0.0], gave_way) == {1: C.ROLE_HOLD}


def test_one_meeting_one_role():
    """Once an encounter is over, the vessel gets no second role until it has been beyond
    stage 1 (a USV manoeuvring past it can see the CPA pass and come back)."""
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    assert keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(4500.0, 0.0, math.pi, 5.0)) \
        == {1: C.ROLE_HEAD_ON_WIDE}
    # opening, 1 km apart: over
    assert keeper.update(600.0, [1000.0, -400.0, 0.0, 2.5, 0, 0],
                         _track(0.0, 0.0, math.pi, 5.0)) == {}
    # the USV turns back towards it: closing again, but the same meeting
    assert keeper.update(620.0, [1000.0, -400.0, math.pi, 2.5, 0, 0],
                         _track(-100.0, 0.0, 0.0, 5.0)) == {}
    # beyond stage 1, then a new approach: a new encounter
    keeper.update(2000.0, [0, 0, 0, 2.5, 0, 0], _track(-6000.0, 0.0, math.pi, 5.0))
    assert keeper.update(2100.0, [0, 0, 0, 2.5, 0, 0], _track(4500.0, 0.0, math.pi, 5.0)) \
        == {1: C.ROLE_HEAD_ON_WIDE}


def test_stand_on_returning_to_course_is_no_port_turn():
    """A stand-on USV that turned to starboard (e.g. for another vessel) and comes back to
    its course in the close stage has not altered to port for the vessel on its port side."""
    target = (2000.0, 2000.0, -math.pi / 2, 4.5)
    (back,) = _fly(_judge(), [(30.0, math.radians(-30.0)), (250.0, math.radians(0.0))],
                   target, speed=5.0)
    assert back['kind'] == C.STAND_ON and 'stand_on_port' not in back['violations']


def test_stand_on_acts_while_giving_way_to_another():
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    tracks = np.vstack([_track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=1),   # from port
                        _track(4500.0, 0.0, math.pi, 5.0, vid=2)])         # head-on
    assert keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], tracks) == {1: C.ROLE_STAND_ON_ACT,
                                                                  2: C.HEAD_ON}


def test_stand_on_turn_behind_a_vessel_already_to_starboard_is_no_port_turn():
    """Once the crossing vessel has passed ahead to the USV's starboard side, a port turn
    behind it is not "for a vessel on her own port side"."""
    target = (2000.0, 2000.0, -math.pi / 2, 4.5)  # crosses y = 0 at t = 444 s
    (e,) = _fly(_judge(), [(470.0, math.radians(40.0))], target, speed=3.0)
    assert e['kind'] == C.STAND_ON and e['risk']
    assert 'stand_on_port' not in e['violations'], e


def test_an_encounter_that_begins_close_keeps_the_symmetric_domain():
    """No role (the symmetric domain), but the port guard and the speed cap, which take the
    vessel no room."""
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    near = _track(1200.0, -1200.0, math.pi / 2, 4.5)  # from starboard, 1.7 km off
    assert keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], near) == {}
    assert keeper.encounters[1].kind == C.GIVE_WAY and keeper.encounters[1].close
    roles = keeper.planning_roles()
    assert roles.by_id == {} and len(roles.extra) == 1 and roles.max_mode == 1


# --- the give-way's port guard and speed cap ------------------------------------------------
GIVE_WAY_TARGET = (2000.0, -2000.0, math.pi / 2, 4.5)  # from starboard, both at (2000, 0)


def test_the_port_guard_outlasts_a_port_turn_and_ends_with_a_starboard_one():
    """Laid anew at every update beside the USV: after a gentle port turn (12 deg, more than
    the judge's detectable 10) a plan heading on to port still runs into it; a starboard
    turn of 10 deg ends it."""
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    x, y, h, v = GIVE_WAY_TARGET
    keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(x, y, h, v))
    (g,) = keeper.planning_roles().plain  # the strip along the course (not the turned one)
    assert not _inside(g, 0.0, 0.0) and not any(_inside(g, d, 0.0) for d in (300.0, 900.0))
    assert _inside(g, 800.0, 200.0)  # a knight step to port
    yaw = math.radians(12.0)  # 100 s later, turned to port and moved 250 m along
    ux, uy = 250.0 * math.cos(yaw), 250.0 * math.sin(yaw)
    keeper.update(100.0, [ux, uy, yaw, 2.5, 0, 0], _track(x, y + 450.0, h, v))
    (g,) = keeper.planning_roles().plain
    assert not _inside(g, ux, uy)  # never over the USV
    ahead = 700.0
    assert _inside(g, ux + ahead * math.cos(yaw), uy + ahead * math.sin(yaw))  # on to port
    assert not _inside(g, ux + ahead, uy)  # back on the course it had
    yaw = math.radians(-10.5)  # now to starboard of its course at the start
    keeper.update(140.0, [ux + 100.0, uy - 10.0, yaw, 2.5, 0, 0], _track(x, y + 630.0, h, v))
    assert keeper.planning_roles().extra == ()


def test_a_head_on_port_guard_asks_an_apparent_starboard_alteration():
    """Head-on (Rule 14(a)), the guard's line lies 25 deg to starboard of the USV's course:
    a plan held on that course runs into it within a few hundred metres, one altered 30 deg
    to starboard does not; it ends, like the give-way's, once the USV has altered by 10 deg.
    A head-on vessel met inside the close stage keeps the guard along the course."""
    from usv_planner.colregs import GUARD_TURN_DEG
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(*HEAD_ON_TARGET))
    (g,) = keeper.planning_roles().extra
    assert not _inside(g, 0.0, 0.0)
    assert _inside(g, 600.0, 0.0)  # held on its course
    off = math.radians(-(GUARD_TURN_DEG + 5.0))
    assert not any(_inside(g, d * math.cos(off), d * math.sin(off)) for d in (300.0, 900.0))
    # where the turn leaves no plan (a strait), the guard along the course comes first
    roles = keeper.planning_roles()
    (plain,) = roles.plain
    assert not _inside(plain, 600.0, 0.0) and _inside(plain, 600.0, 250.0)
    first, guards, none = roles.looser()
    assert first.extra == roles.plain and first.by_id == roles.by_id and first.plain == ()
    assert guards.extra == roles.plain and guards.by_id == {} and none == roles.relaxed()
    yaw = math.radians(-10.5)
    keeper.update(40.0, [95.0, -10.0, yaw, 2.5, 0, 0], _track(4200.0, 0.0, math.pi, 5.0))
    assert keeper.planning_roles().extra == ()
    close = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    close.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(1800.0, 0.0, math.pi, 5.0))
    assert close.encounters[1].close
    (g,) = close.planning_roles().extra
    assert not _inside(g, 600.0, 0.0) and _inside(g, 600.0, 250.0)
    # nor while a vessel crosses from port: the USV would have to come back past it
    both = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    both.update(0.0, [0, 0, 0, 2.5, 0, 0], np.vstack([
        _track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=1), _track(*HEAD_ON_TARGET, vid=2)]))
    roles = both.planning_roles()
    assert roles.by_id[2] == C.HEAD_ON and roles.plain == ()
    (g,) = roles.extra
    assert not _inside(g, 600.0, 0.0) and _inside(g, 600.0, 250.0)


def test_a_give_way_crossing_port_guard_asks_an_apparent_starboard_alteration_early():
    """A crossing give-way encounter that begins outside the close stage turns its port
    guard 25 deg to starboard like a head-on one (Rules 8 and 16: early, readily apparent):
    the course held runs into it, 30 deg to starboard does not; it ends once the USV has
    altered by 10 deg. Met inside the close stage, while the USV overtakes another vessel,
    or while a vessel within 5 km crosses from port, the guard lies along the course."""
    from usv_planner.colregs import GUARD_TURN_DEG
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(*GIVE_WAY_TARGET))
    roles = keeper.planning_roles()
    assert roles.by_id == {1: C.GIVE_WAY} and not keeper.encounters[1].close
    (g,) = roles.extra
    assert not _inside(g, 0.0, 0.0) and _inside(g, 600.0, 0.0)  # held on its course
    off = math.radians(-(GUARD_TURN_DEG + 5.0))
    assert not any(_inside(g, d * math.cos(off), d * math.sin(off)) for d in (300.0, 900.0))
    (plain,) = roles.plain
    assert not _inside(plain, 600.0, 0.0) and _inside(plain, 600.0, 250.0)
    keeper.update(40.0, [95.0, -10.0, math.radians(-10.5), 2.5, 0, 0],
                  _track(2000.0, -1820.0, math.pi / 2, 4.5))
    assert keeper.planning_roles().extra == ()
    # met inside the close stage: along the course
    close = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    close.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(1400.0, -1400.0, math.pi / 2, 4.5))
    assert close.encounters[1].kind == C.GIVE_WAY and close.encounters[1].close
    (g,) = close.planning_roles().extra
    assert not _inside(g, 600.0, 0.0) and close.planning_roles().plain == ()
    # while the USV overtakes a vessel ahead: along the course
    over = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    over.update(0.0, [0, 0, 0, 2.5, 0, 0], np.vstack([
        _track(*GIVE_WAY_TARGET, vid=1), _track(2500.0, 100.0, 0.0, 1.0, vid=2)]))
    assert {e.kind for e in over.encounters.values()} == {C.GIVE_WAY, C.OVERTAKING}
    (g,) = over.planning_roles().extra
    assert not _inside(g, 600.0, 0.0) and over.planning_roles().plain == ()
    # while a vessel within stage 1 crosses from port, even with no risk (no role) yet
    port = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    port.update(0.0, [0, 0, 0, 2.5, 0, 0], np.vstack([
        _track(*GIVE_WAY_TARGET, vid=1), _track(3000.0, 3500.0, -math.pi / 2, 1.0, vid=2)]))
    assert set(port.encounters) == {1} and port.entry[2][0] == C.STAND_ON
    (g,) = port.planning_roles().extra
    assert not _inside(g, 600.0, 0.0) and port.planning_roles().plain == ()


@pytest.mark.parametrize('speed, mode', [(2.5, 1), (5.0, 2)])
def test_a_give_way_crossing_caps_the_plans_speed(speed, mode):
    """The fastest mode is the one the USV had when the crossing began (at least the 2.5 m/s
    cruise); the optimizer gives the faster modes no ant; relaxed roles drop the cap."""
    from usv_interfaces_py.scenario import load_scenario
    from usv_planner.colregs import cap_prior
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    keeper.update(0.0, [0, 0, 0, speed, 0, 0], _track(*GIVE_WAY_TARGET))
    roles = keeper.planning_roles()
    assert roles.by_id == {1: C.GIVE_WAY} and roles.max_mode == mode and roles.strict
    sc = load_scenario(ROOT_CONFIG / 'crossing_starboard_v2p5.yaml')
    capped = roles.apply(sc).optimizer.speed_prior
    assert capped == cap_prior(sc.optimizer.speed_prior, mode)
    assert all(p == 0.0 for p in capped[mode + 1:]) and capped[:mode + 1] == \
        sc.optimizer.speed_prior[:mode + 1]
    assert roles.relaxed().max_mode is None and roles.relaxed().extra == ()
    assert roles.relaxed().by_id == {}  # the symmetric domains
    assert roles.relaxed().apply(sc).optimizer.speed_prior == sc.optimizer.speed_prior
    # looser roles, in order: the guard along the course (not turned), the guards alone
    # (symmetric domains, no cap), then none
    along, guards, none = roles.looser()
    assert along.extra == roles.plain and along.by_id == roles.by_id and along.max_mode == mode
    assert guards.extra == roles.plain and len(guards.extra) == 1 and guards.by_id == {}
    assert guards.max_mode is None and guards.speed_mode is None and guards.strict
    assert none == roles.relaxed() and not none.strict and none.looser() == ()
    assert guards.looser() == (none,)  # nothing between the guards alone and none
    # head-on and stand-on: no cap
    for target in (HEAD_ON_TARGET, (2000.0, 2000.0, -math.pi / 2, 4.5)):
        other = RoleKeeper(DOMAIN, margin_m=119.0)
        other.update(0.0, [0, 0, 0, speed, 0, 0], _track(*target))
        assert other.planning_roles().max_mode is None


# --- the stand-on's speed hold (Rule 17(a)(i): keep course *and* speed) -----------------------
def test_a_held_stand_on_keeps_the_speed_mode_it_began_with():
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    # from port, on a collision course with a USV at 5 m/s (both at (2000, 0) at t = 400 s)
    keeper.update(0.0, [0.0, 0.0, 0.0, 5.0, 0.0, 0.0], _track(2000.0, 1800.0, -math.pi / 2, 4.5))
    roles = keeper.planning_roles()
    assert roles.by_id == {1: C.ROLE_HOLD} and roles.speed_mode == 2  # 5 m/s
    # slowed a little since (the plan in force decelerates): the mode it began with stays
    keeper.update(20.0, [100.0, 0.0, 0.0, 3.2, 0.0, 0.0],
                  _track(2000.0, 1710.0, -math.pi / 2, 4.5))
    assert keeper.planning_roles().by_id == {1: C.ROLE_HOLD}
    assert keeper.planning_roles().speed_mode == 2
    # acting (1.4 km off, still on a collision course): any speed
    keeper.update(200.0, [1000.0, 0.0, 0.0, 5.0, 0.0, 0.0],
                  _track(2000.0, 900.0, -math.pi / 2, 4.5))
    assert keeper.planning_roles().by_id == {1: C.ROLE_STAND_ON_ACT}
    assert keeper.planning_roles().speed_mode is None


def test_no_speed_hold_while_giving_way_or_stopped():
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    tracks = np.vstack([_track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=1),   # from port
                        _track(4500.0, 0.0, math.pi, 5.0, vid=2)])         # head-on
    keeper.update(0.0, [0, 0, 0, 5.0, 0, 0], tracks)
    assert keeper.planning_roles().speed_mode is None  # it gives way to vessel 2
    stopped = RoleKeeper(DOMAIN, margin_m=119.0)
    stopped.update(0.0, [0, 0, 0, 0.0, 0, 0], _track(0.0, 3500.0, -math.pi / 2, 4.5))
    assert stopped.planning_roles().by_id == {1: C.ROLE_HOLD}
    assert stopped.planning_roles().speed_mode is None


def test_speed_hold_is_the_optimizers_speed_prior():
    from usv_interfaces_py.scenario import load_scenario
    from usv_planner.colregs import Roles, hold_prior
    sc = load_scenario(ROOT_CONFIG / 'crossing_port_v2p5.yaml')
    held = Roles({1: C.ROLE_HOLD}, (), 2).apply(sc)
    assert held.optimizer.speed_prior == hold_prior(2) == (0.0, 0.0, 1.0, 0.0)
    assert [v.role for v in held.vessels] == [C.ROLE_HOLD]
    free = Roles({1: C.ROLE_HOLD}, (), 2).relaxed().apply(sc)
    assert free.optimizer.speed_prior == sc.optimizer.speed_prior


def test_an_encounter_is_classified_when_it_starts_as_the_judge_does():
    """A vessel that comes within stage 1 crossing from port keeps that kind when the risk
    shows later, after the USV turned to starboard (it then sees the vessel abaft its beam:
    classified then, it would have been 'overtaken', with no Rule 17(c) geometry)."""
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    # within 5 km, from port, heading south, passing well ahead: no risk yet
    assert keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(1000.0, 4000.0, -math.pi / 2, 4.5)) \
        == {}
    # the USV has turned 70 deg to starboard; the vessel, now abaft its port beam, closes
    yaw = math.radians(-70.0)
    state = [300.0, -100.0, yaw, 2.5, 0.0, 0.0]
    later = _track(1200.0, 1300.0, math.radians(-100.0), 4.5)
    assert C.classify(300.0, -100.0, yaw, 2.5, 1200.0, 1300.0, math.radians(-100.0), 4.5) \
        == C.OVERTAKEN
    keeper.update(100.0, state, later)
    assert keeper.encounters[1].kind == C.STAND_ON


def _inside(vessel, x, y):
    packed = pack_vessels([vessel], DOMAIN)
    red, _ = zone_at(x, y, 0.0, packed, TAGS, 2.25, 4.0)
    return red


def test_a_stand_on_that_acts_gets_a_side_guard_against_port_turns():
    """Acting on a vessel from port (or keeping clear of it while giving way to another), the
    USV gets a still strip to port of its course at the start: a plan heading to port of that
    course runs into it, one along it or to starboard does not (Rule 17(c))."""
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    tracks = np.vstack([_track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=1),   # from port
                        _track(4500.0, 0.0, math.pi, 5.0, vid=2)])         # head-on
    keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], tracks)
    roles = keeper.planning_roles()
    assert roles.by_id[1] == C.ROLE_STAND_ON_ACT and len(roles.side) == 1
    (g,) = roles.side
    assert g.id < 0 and all(g.id != v.id for v in roles.extra)
    assert not _inside(g, 0.0, 0.0) and not _inside(g, 0.0, 50.0)
    assert not any(_inside(g, d, 0.0) for d in (200.0, 600.0, 1000.0))      # on course
    assert not any(_inside(g, d, -0.4 * d) for d in (200.0, 600.0, 1000.0))  # to starboard
    # to port of the course: 26.6 deg (a knight step) within a few hundred metres
    assert _inside(g, 400.0, 200.0) and _inside(g, 1000.0, 300.0)
    # the USV has turned 60 deg to starboard and moved: the strip follows it to starboard
    keeper.update(100.0, [200.0, -350.0, math.radians(-60.0), 2.5, 0, 0],
                  np.vstack([_track(2000.0, 3050.0, -math.pi / 2, 4.5, vid=1),
                             _track(4000.0, 0.0, math.pi, 5.0, vid=2)]))
    (g,) = keeper.planning_roles().side
    assert not _inside(g, 200.0, -350.0) and _inside(g, 600.0, -150.0)
    # without a vessel to give way to, and far off, the stand-on holds: no side guard
    held = RoleKeeper(DOMAIN, margin_m=119.0)
    held.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(2000.0, 3500.0, -math.pi / 2, 4.5))
    assert held.planning_roles().side == () and held.planning_roles().relaxed().side == ()
    assert roles.relaxed().side == () and roles.relaxed().speed_mode is None


def test_a_side_guard_lets_the_plan_back_to_its_route_under_the_judges_angle():
    """From a starboard detour, a plan may head back up to SIDE_GUARD_ALLOW_DEG (10 deg) to
    port of its course at the start, not more (the judge counts 15 deg)."""
    from usv_planner.colregs import SIDE_GUARD_ALLOW_DEG
    assert SIDE_GUARD_ALLOW_DEG < C.ColregParams().stand_on_port_deg
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    tracks = np.vstack([_track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=1),   # from port
                        _track(4500.0, 0.0, math.pi, 5.0, vid=2)])         # head-on
    keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], tracks)
    (g,) = keeper.planning_roles().side
    for deg, inside in ((5.0, False), (8.0, False), (20.0, True), (30.0, True)):
        a = math.radians(deg)
        hits = [_inside(g, d * math.cos(a), d * math.sin(a)) for d in (600.0, 1200.0, 1800.0)]
        assert any(hits) == inside, (deg, hits)



def test_a_give_way_that_also_stands_on_plans_in_a_lane():
    """Giving way to a vessel from starboard while standing on for one from port, the USV
    plans between its port guard and a strip to starboard of the same line: its give-way
    action is a change of speed, so that it never has to come back to port past the vessel on
    its port side. The first looser tier drops the strip; alone, or with a head-on vessel,
    the give-way vessel gets no lane."""
    from_port = _track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=1)
    from_starboard = _track(2000.0, -2000.0, math.pi / 2, 4.5, vid=2)
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], np.vstack([from_port, from_starboard]))
    assert {e.kind for e in keeper.encounters.values()} == {C.STAND_ON, C.GIVE_WAY}
    roles = keeper.planning_roles()
    assert len(roles.extra) == 2 and len(roles.plain) == 1
    assert roles.by_id == {2: C.GIVE_WAY} and len(roles.side) == 1  # from port: symmetric
    assert roles.describe().endswith('+1 port guard +1 lane guard +1 side guard at most 2.5 m/s')

    def hit(guards, x, y):
        return any(_inside(g, x, y) for g in guards)

    for d, side in ((300.0, 150.0), (800.0, 250.0)):
        assert not hit(roles.extra, d, 0.0)                        # along the course: free
        assert hit(roles.extra, d, side) and hit(roles.extra, d, -side)  # a turn either way
    (looser, *_) = roles.looser()
    assert looser.extra == roles.plain and not hit(looser.extra, 800.0, -480.0)
    # the vessel from starboard alone: its port guard, no lane
    alone = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    alone.update(0.0, [0, 0, 0, 2.5, 0, 0], from_starboard)
    assert len(alone.planning_roles().extra) == 1 and len(alone.planning_roles().plain) == 1
    assert not hit(alone.planning_roles().extra, 800.0, -480.0)  # 31 deg to starboard
    # with a vessel head-on too (it must turn to starboard for that one): no lane
    busy = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    busy.update(0.0, [0, 0, 0, 2.5, 0, 0], np.vstack([
        from_port, from_starboard, _track(4500.0, 0.0, math.pi, 5.0, vid=3)]))
    assert C.HEAD_ON in {e.kind for e in busy.encounters.values()}
    assert not hit(busy.planning_roles().extra, 800.0, -480.0)


def test_with_the_grid_a_port_guard_is_laid_just_clear_of_the_start_node():
    """Told the planner's grid, the port guard's edge lies 10 m to port of the grid node the
    plan starts at (or of the USV): a first grid leg 24 deg to port of the USV's heading
    (a random start heading between two of the planner's 16 directions) runs into it,
    while 55 m off the USV it passed inside."""
    from usv_interfaces_py.grid import Grid
    from usv_planner.colregs import GUARD_NODE_CLEARANCE_M
    grid = Grid((0.0, 10000.0, 0.0, 10000.0), 100.0)
    yaw = math.radians(156.0)
    x, y = 1850.0, 5070.0  # between nodes; the start node is (1800, 5100) or (1900, 5100)
    c, s = math.cos(yaw), math.sin(yaw)
    target = (x + 1500.0 * c + 900.0 * s, y + 1500.0 * s - 900.0 * c, yaw + math.pi / 2, 4.0)
    loose = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    tight = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0, grid=grid)
    for keeper in (loose, tight):
        keeper.update(0.0, [x, y, yaw, 2.5, 0, 0], _track(*target))
        assert keeper.encounters[1].kind == C.GIVE_WAY
    (g_loose,) = loose.planning_roles().extra
    (g_tight,) = tight.planning_roles().extra
    nx, ny = grid.snap(x, y)
    assert not _inside(g_tight, nx, ny) and not _inside(g_tight, x, y)
    leg = math.radians(180.0)  # the planner's west leg: 24 deg to port of 156 deg
    end = (nx + 100.0 * math.cos(leg), ny + 100.0 * math.sin(leg))
    assert _inside(g_tight, *end) and not _inside(g_loose, *end)
    ahead = (nx + 100.0 * c, ny + 100.0 * s)  # along the heading: clear
    assert not _inside(g_tight, *ahead)
    assert GUARD_NODE_CLEARANCE_M < 0.55 * 100.0


def test_a_vessel_the_intended_track_runs_into_gets_its_role():
    """Dead ahead 3.5 km, crossing from starboard to port, a vessel passes 1.6 km clear of
    the USV's present course: no risk, no role (:meth:`RoleKeeper.update`). A plan that
    turns 90 deg to port towards its route runs to 400 m of it: the vessel gets its
    give-way role and a port guard at once (``admit_intended``), as the judge, which
    classifies the encounter at its start, sees it. A plan that keeps its course admits
    nothing."""
    state = [0.0, 0.0, 0.0, 2.5, 0.0, 0.0]
    vessel = _track(3500.0, 0.0, math.radians(135.0), 4.0)
    ts = np.arange(0.0, 2000.0, 20.0)
    north = np.column_stack([ts, 0.0 * ts, 2.5 * ts, 0.0 * ts + math.pi / 2, 0.0 * ts + 2.5])
    east = np.column_stack([ts, 2.5 * ts, 0.0 * ts, 0.0 * ts, 0.0 * ts + 2.5])
    for path, admitted in ((east, []), (north, [1])):
        keeper = RoleKeeper(DOMAIN, margin_m=119.0)
        assert keeper.update(0.0, state, vessel) == {}
        assert keeper.admit_intended(0.0, state, vessel, path) == admitted
        assert keeper.roles() == ({1: C.GIVE_WAY} if admitted else {})
        assert len(keeper.planning_roles().extra) == len(admitted)
        # admitted once: kept by the next updates, not admitted again
        assert keeper.admit_intended(0.0, state, vessel, path) == []
    keeper.update(20.0, [0.0, 50.0, math.pi / 2, 2.5, 0.0, 0.0],
                  _track(3500.0 - 56.6, 56.6, math.radians(135.0), 4.0))
    assert keeper.roles() == {1: C.GIVE_WAY}


def test_the_intended_track_admits_a_stand_on_acting_and_only_this_meeting():
    """Nearly the same vessel mirrored, crossing from port: admitted by the intended track (a
    starboard turn towards it), the stand-on encounter is acted on at once (the USV is
    turning, not keeping its course). A track that meets the vessel only after it has been
    beyond stage 1 of it (a later meeting) admits nothing."""
    state = [0.0, 0.0, 0.0, 2.5, 0.0, 0.0]
    vessel = _track(3500.0, 300.0, math.radians(-135.0), 4.0)  # 5 deg to port of the bow
    assert C.classify(0.0, 0.0, 0.0, 2.5, 3500.0, 300.0, math.radians(-135.0), 4.0) \
        == C.STAND_ON
    ts = np.arange(0.0, 2000.0, 20.0)
    south = np.column_stack([ts, 0.0 * ts, -2.5 * ts, 0.0 * ts - math.pi / 2, 0.0 * ts + 2.5])
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    assert keeper.update(0.0, state, vessel) == {}
    assert keeper.admit_intended(0.0, state, vessel, south) == [1]
    assert keeper.roles() == {1: C.ROLE_STAND_ON_ACT}
    # a later meeting: the intended track leaves the vessel beyond stage 1 first (the
    # USV waits, stopped, while the vessel runs 5.3 km off), then runs into it
    vx, vy = 4.0 * math.cos(math.radians(-135.0)), 4.0 * math.sin(math.radians(-135.0))
    ts = np.arange(0.0, 3000.0, 20.0)
    wait = np.column_stack([ts, 0.0 * ts, 0.0 * ts, 0.0 * ts, 0.0 * ts])
    meet = np.column_stack([ts + 3000.0, 3500.0 + vx * (ts + 3000.0),
                            600.0 + vy * (ts + 3000.0), 0.0 * ts, 0.0 * ts + 4.0])
    later = np.vstack([wait, meet])
    gap = np.hypot(3500.0 + vx * later[:, 0] - later[:, 1],
                   300.0 + vy * later[:, 0] - later[:, 2])
    assert gap.max() > C.ColregParams().stage1_m and gap[-1] < C.ColregParams().risk_cpa_m
    keeper = RoleKeeper(DOMAIN, margin_m=119.0)
    keeper.update(0.0, state, vessel)
    assert keeper.admit_intended(0.0, state, vessel, later) == []


def test_a_vessel_overtaken_keeps_its_symmetric_domain_while_the_usv_stands_on():
    """Overtaking alone, the vessel ahead gets its role (its domain reaching far astern: the
    USV draws out early); while the USV also stands on for a vessel crossing from port, no
    role: an early turn to pass it would bring the USV back to port past that vessel."""
    ahead = _track(2600.0, 0.0, 0.0, 1.0, vid=1)   # 2.6 km ahead at 1 m/s, same heading
    from_port = _track(2000.0, 3500.0, -math.pi / 2, 4.5, vid=2)
    alone = RoleKeeper(DOMAIN, margin_m=119.0)
    assert alone.update(0.0, [0, 0, 0, 2.5, 0, 0], ahead) == {1: C.OVERTAKING}
    both = RoleKeeper(DOMAIN, margin_m=119.0)
    roles = both.update(0.0, [0, 0, 0, 2.5, 0, 0], np.vstack([ahead, from_port]))
    assert {vid: e.kind for vid, e in both.encounters.items()} == {1: C.OVERTAKING,
                                                                  2: C.STAND_ON}
    assert 1 not in roles and 2 in roles


def test_a_port_guard_lies_along_the_course_the_usv_had_when_the_vessel_came_within_range():
    """The judge counts the first alteration from the course at the start of the encounter
    (within stage 1); a role that begins later, once a gentle port turn has brought on the
    risk, lays its port guard along that first course: a plan held on the new heading runs
    into it, one back on the first course does not."""
    keeper = RoleKeeper(DOMAIN, margin_m=119.0, grid_resolution=100.0)
    vessel = (2800.0, -2800.0, math.pi / 2, 4.5)  # from starboard, 4 km off
    assert keeper.update(0.0, [0, 0, 0, 2.5, 0, 0], _track(*vessel)) == {}  # CPA 1.09 km
    assert keeper.entry[1][0] == C.GIVE_WAY
    yaw = math.radians(8.0)  # 40 s later, turned 8 deg to port: CPA under 1 km now
    ux, uy = 100.0 * math.cos(yaw), 100.0 * math.sin(yaw)
    x, y, h, v = vessel
    assert keeper.update(40.0, [ux, uy, yaw, 2.5, 0, 0], _track(x, y + 180.0, h, v)) \
        == {1: C.GIVE_WAY}
    assert keeper.encounters[1].guard_from[2] == 0.0
    (g,) = keeper.planning_roles().plain
    assert _inside(g, ux + 600.0 * math.cos(yaw), uy + 600.0 * math.sin(yaw))
    assert not _inside(g, ux + 600.0, uy) and not _inside(g, ux, uy)
