"""The simulator's path following (usv_sim.guidance): the autopilot's speed-dependent rudder
limit, and the weave it removes at speed."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.scenario import load_scenario
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.guidance import GuidanceGains, LOSGuidance
from usv_sim.simulation import Simulation

P = load_vessel_params()
ROOT = Path(__file__).resolve().parent.parent


def test_rudder_limit_is_the_hulls_up_to_the_rudder_speed_then_shrinks_with_speed():
    g = LOSGuidance(P)
    rs = GuidanceGains().rudder_speed
    assert g.rudder_limit(0.0) == P.delta_max
    assert g.rudder_limit(rs) == P.delta_max
    assert g.rudder_limit(-rs) == P.delta_max
    assert g.rudder_limit(2.0 * rs) == pytest.approx(0.5 * P.delta_max)
    assert g.rudder_limit(5.0) == pytest.approx(P.delta_max * rs / 5.0)
    # speeds scale with sqrt(lambda): at model scale the limit speed is rs / sqrt(lambda)
    model = LOSGuidance(P, scale=1.0)
    rs_model = rs / math.sqrt(P.scale_lambda)
    assert model.rudder_limit(rs_model) == P.delta_max
    assert model.rudder_limit(2.0 * rs_model) == pytest.approx(0.5 * P.delta_max)
    assert LOSGuidance(P, gains=GuidanceGains(rudder_speed=math.inf)).rudder_limit(7.5) \
        == P.delta_max
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match='rudder_speed'):
            GuidanceGains(rudder_speed=bad)


def _straight(speed, y0=0.0, heading_deg=0.0, gains=GuidanceGains(), duration=700.0):
    """A straight plan along +x at ``speed``, entered ``y0`` m to the side at ``heading_deg``:
    the largest |heading| [deg] and |offset| [m] over the last 250 s, and the largest rudder
    beyond the autopilot's limit at the speed it had [rad]."""
    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    sc = replace(sc, static_obstacles=np.zeros((0, 3)), vessels=(),
                 start=(0.0, y0, math.radians(heading_deg), speed), goal=(1e5, 0.0))
    sim = Simulation(sc, P, gains=gains)
    length = speed * (duration + 200.0)
    sim.set_plan(np.array([[0.0, 0.0, 0.0, 0.0, speed],
                           [length / speed, length, 0.0, 0.0, speed]]))
    yaw = off = beyond = 0.0
    while sim.time < duration:
        u = float(sim.body_velocity[0])
        sim.step()
        beyond = max(beyond, abs(sim.command.delta_port) - sim.guidance.rudder_limit(u))
        if sim.time > duration - 250.0:
            yaw = max(yaw, abs(math.degrees(sim.pose[2])))
            off = max(off, abs(float(sim.pose[1])))
    return yaw, off, beyond


@pytest.mark.parametrize('speed', [5.0, 7.5])
@pytest.mark.parametrize('y0, heading_deg', [(60.0, 0.0), (0.0, 20.0)])
def test_a_disturbance_at_speed_settles_instead_of_weaving(speed, y0, heading_deg):
    # with the hull's full 35 deg at every speed, each of these grew into a +-60 deg,
    # +-110 m weave at 5 m/s that never decayed: a stand-on USV that swings 60 deg to port
    # and back every minute (the suite's crossing_port_v5)
    yaw, off, beyond = _straight(speed, y0, heading_deg)
    assert yaw < 3.0 and off < 10.0
    assert beyond <= 1e-12


def test_without_the_limit_the_hull_weaves_at_speed():
    # the same check fails with the limit lifted: what the test above guards against
    yaw, off, _ = _straight(5.0, 60.0, gains=GuidanceGains(rudder_speed=1e9))
    assert yaw > 20.0 and off > 30.0


def _arc_rows(radius, turn_deg, speed, spacing=10.0, lead=300.0, tail=600.0):
    """A plan: ``lead`` m east, an arc of ``radius`` turning ``turn_deg`` to port sampled
    every ``spacing`` m, ``tail`` m on: rows (t, x, y, heading, speed)."""
    pts = [(0.0, 0.0), (lead, 0.0)]
    n = max(2, int(math.ceil(math.radians(turn_deg) * radius / spacing)))
    for k in range(1, n + 1):
        a = math.radians(turn_deg) * k / n
        pts.append((lead + radius * math.sin(a), radius * (1.0 - math.cos(a))))
    a = math.radians(turn_deg)
    pts.append((pts[-1][0] + tail * math.cos(a), pts[-1][1] + tail * math.sin(a)))
    return _rows_through(pts, speed)


def _rows_through(pts, speed):
    """Plan rows (t, x, y, heading, speed) through ``pts`` at ``speed``, the first row
    heading along the first leg."""
    rows = [(0.0, *pts[0], math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0]), speed)]
    for p, q in zip(pts, pts[1:]):
        rows.append((rows[-1][0] + math.dist(p, q) / speed, *q,
                     math.atan2(q[1] - p[1], q[0] - p[0]), speed))
    return np.array(rows)


def test_along_a_fillet_the_derivative_term_expects_the_fillets_yaw_rate():
    """On the samples of an arc the autopilot's reference yaw rate is the feedforward gain x
    speed / radius (to port: positive); on a straight leg, at a corner between long legs and
    with the feedforward off it is 0."""
    rows = _arc_rows(200.0, 90.0, 2.5)
    k = GuidanceGains().rate_feedforward
    g = LOSGuidance(P)
    g.set_path(rows)
    g.command(0.0, (0.0, 0.0, 0.0), (2.5, 0.0, 0.0), 0.05)
    assert g.r_ref == 0.0  # the straight lead, 300 m before the arc
    mid = len(rows) // 2
    x, y = rows[mid, 1:3]
    g.set_path(rows, (x, y))
    g.command(0.0, (x, y, rows[mid, 3]), (2.5, 0.0, 0.0), 0.05)
    assert g.r_ref == pytest.approx(k * 2.5 / 200.0, rel=0.02)
    off = LOSGuidance(P, gains=GuidanceGains(rate_feedforward=0.0))
    off.set_path(rows, (x, y))
    off.command(0.0, (x, y, rows[mid, 3]), (2.5, 0.0, 0.0), 0.05)
    assert off.r_ref == 0.0
    # a corner between two 500 m legs: a point turn, nothing to feed forward
    corner = np.array([[0.0, 0.0, 0.0, 0.0, 2.5], [200.0, 500.0, 0.0, 0.0, 2.5],
                       [400.0, 500.0, 500.0, math.pi / 2, 2.5]])
    g.set_path(corner)
    g.command(0.0, (0.0, 0.0, 0.0), (2.5, 0.0, 0.0), 0.05)
    assert g.r_ref == 0.0
    for bad in (-0.1, 1.5, math.nan):
        with pytest.raises(ValueError, match='rate_feedforward'):
            GuidanceGains(rate_feedforward=bad)


def test_the_los_intercept_angle_is_capped():
    """200 m off a straight path (atan(200 / 150) = 53 deg uncapped) the autopilot asks
    ``max_intercept_deg`` across it, towards it."""
    rows = np.array([[0.0, 0.0, 0.0, 0.0, 2.5], [2000.0, 5000.0, 0.0, 0.0, 2.5]])
    cap = GuidanceGains().max_intercept_deg
    for y, sign in ((200.0, -1.0), (-200.0, 1.0), (20.0, -1.0)):
        g = LOSGuidance(P)
        g.set_path(rows)
        g.command(0.0, (100.0, y, 0.0), (2.5, 0.0, 0.0), 0.05)
        want = min(cap, math.degrees(math.atan(abs(y) / GuidanceGains().lookahead_m)))
        assert math.degrees(g.psi_ref) == pytest.approx(sign * want)
    free = LOSGuidance(P, gains=GuidanceGains(max_intercept_deg=math.inf))
    free.set_path(rows)
    free.command(0.0, (100.0, 200.0, 0.0), (2.5, 0.0, 0.0), 0.05)
    assert math.degrees(free.psi_ref) == pytest.approx(-math.degrees(math.atan(200 / 150)))
    for bad in (0.0, -5.0, math.nan):
        with pytest.raises(ValueError, match='max_intercept_deg'):
            GuidanceGains(max_intercept_deg=bad)


def _overshoot(turn_deg, speed, gains):
    """[deg] How far past its new course the ship swings flying the planner's fillet of a
    single port turn (the judge counts a stand-on's port turn of 15 deg)."""
    from usv_planner.flight import vessel_defaults
    from usv_planner.smoothing import smooth_path
    _, radius = vessel_defaults(P)
    a = math.radians(turn_deg)
    pts = [(0.0, 0.0), (600.0, 0.0), (600.0 + 2000.0 * math.cos(a), 2000.0 * math.sin(a))]
    plan = smooth_path(_rows_through(pts, speed), radius)
    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    x0, y0 = 500.0, 500.0
    plan[:, 1] += x0
    plan[:, 2] += y0
    sc = replace(sc, static_obstacles=np.zeros((0, 3)), vessels=(),
                 start=(x0, y0, 0.0, speed), goal=tuple(plan[-1, 1:3]))
    sim = Simulation(sc, P, gains=gains)
    sim.set_plan(plan)
    most = -math.inf
    while sim.time < plan[-1, 0] - 20.0:
        sim.step()
        most = max(most, math.degrees(sim.pose[2]) - turn_deg)
    return most


@pytest.mark.parametrize('turn_deg', [45.0, 90.0])
def test_a_port_turn_ends_within_the_judges_15_deg_of_its_new_course(turn_deg):
    """The plan's own heading never goes past its new course; the ship's stays within the
    COLREG judge's 15 deg (a stand-on's port turn), where the autopilot without the
    feedforward and the intercept cap swung 26-34 deg past (bench_tracking.py section 8)."""
    assert _overshoot(turn_deg, 2.5, GuidanceGains()) < 15.0
    old = GuidanceGains(rate_feedforward=0.0, max_intercept_deg=math.inf)
    assert _overshoot(turn_deg, 2.5, old) > 20.0


def test_a_plan_that_holds_a_stop_now_starts_with_the_stop():
    """A new plan whose stop holds at the time it is set starts there (the USV brakes and
    waits wherever the braking ends), also when the USV is nearer the leg after it; without
    the time, or after the stop, the nearest segment."""
    rows = np.array([[0.0, 100.0, 0.0, 0.0, 0.0], [120.0, 100.0, 0.0, 0.0, 0.0],
                     [200.0, 100.0, -200.0, -math.pi / 2, 2.5]])
    usv = (60.0, -40.0)  # 57 m from the stop, 40 m from the leg after it
    g = LOSGuidance(P)
    g.set_path(rows, usv, t=10.0)
    assert g.segment == 0
    _, u_ref = g._reference(10.0, usv[0], usv[1], 0.0)
    assert u_ref == 0.0
    for t in (None, 130.0):
        g.set_path(rows, usv, t=t)
        assert g.segment == 1
