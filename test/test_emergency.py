"""The emergency manoeuvre of a replan that finds no plan (usv_planner.emergency, and its use
by FlightPlanner)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.domain import domain_axes
from usv_interfaces_py.scenario import Vessel, load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner.emergency import HORIZON_S, STEP_S, emergency_path, keeps_clear
from usv_planner.flight import FlightParams, FlightPlanner, vessel_defaults
from usv_planner.replanner import Replanner

ROOT = Path(__file__).resolve().parent.parent
HEADON_V5 = ROOT / 'config' / 'encounters' / 'headon_v5.yaml'


@pytest.fixture(scope='module')
def open_water():
    """headon_v5's open water (no islands), its vessel taken out."""
    sc = load_scenario(HEADON_V5)
    return replace(sc, vessels=(), static_obstacles=np.zeros((0, 3)))


def vessel_ahead(x: float, y: float, speed: float = 5.0) -> Vessel:
    """A 200 m vessel at (x, y) heading west (towards a USV heading east)."""
    return Vessel(id=1, x=x, y=y, heading=math.pi, speed=speed, length=200.0, beam=33.0)


def red_distance(sc, rows, vessel) -> float:
    """The smallest normalised distance of the rows from the vessel's red ellipse (its
    symmetric domain), computed here from domain_axes: below 1 inside."""
    fore, stern, side = domain_axes(vessel.speed, vessel.length, vessel.beam, sc.ship_domain)
    a, c = 0.5 * (fore + stern), 0.5 * (fore - stern)
    out = math.inf
    for t, x, y, *_ in rows:
        vx = vessel.x + vessel.speed * math.cos(vessel.heading) * t
        vy = vessel.y + vessel.speed * math.sin(vessel.heading) * t
        dx, dy = x - vx, y - vy
        along = (dx * math.cos(vessel.heading) + dy * math.sin(vessel.heading) - c) / a
        across = (-dx * math.sin(vessel.heading) + dy * math.cos(vessel.heading)) / side
        out = min(out, math.hypot(along, across))
    return out


def test_head_on_in_extremis_keeps_out_of_the_red_zone_to_starboard(open_water):
    """A vessel dead ahead, closing at 10 m/s: the manoeuvre keeps out of its red zone over
    the horizon, and with open water on both sides it is to starboard (the same room to
    port costs more)."""
    v = vessel_ahead(2500.0, 2000.0)
    sc = replace(open_water, vessels=(v,))
    state = [500.0, 2000.0, 0.0, 5.0, 0.0, 0.0]
    straight = np.array([[t, 500.0 + 5.0 * t, 2000.0] for t in np.arange(0.0, 300.0, 5.0)])
    assert red_distance(sc, straight, v) < 1.0  # holding on runs into it
    assert not keeps_clear(sc, straight, 0.0)
    m = emergency_path(sc, state, 0.0, 0.0, turn_radius_m=300.0)
    assert m is not None and m.course_change_deg > 0.0, m.describe()
    assert red_distance(sc, m.rows, v) > 1.0
    assert keeps_clear(sc, m.rows, 0.0)
    assert 'starboard' in m.describe()
    # rows from the USV's state, stamped from now, every STEP_S over the horizon
    assert np.allclose(m.rows[0, :3], [0.0, 500.0, 2000.0])
    assert np.allclose(np.diff(m.rows[:, 0]), STEP_S)
    assert m.rows[-1, 0] == pytest.approx(HORIZON_S)


def test_an_island_to_starboard_turns_it_to_port(open_water):
    """The same meeting with an island on the starboard side: the manoeuvre keeps off the
    island's safety margin, so it goes to port."""
    v = vessel_ahead(2500.0, 2000.0)
    sc = replace(open_water, vessels=(v,),
                 static_obstacles=np.array([[900.0, 1450.0, 420.0]]))
    m = emergency_path(sc, [500.0, 2000.0, 0.0, 5.0, 0.0, 0.0], 0.0, 0.0,
                       turn_radius_m=300.0)
    assert m is not None and m.course_change_deg < 0.0, m.describe()
    sd = sc.ship_domain.usv_safety_distance
    assert np.all(np.hypot(m.rows[:, 1] - 900.0, m.rows[:, 2] - 1450.0) > 420.0 + sd)
    assert keeps_clear(sc, m.rows, 0.0)


def test_vessel_times_are_honoured(open_water):
    """The vessels' positions are at ``vessels_s``: the same vessel known 100 s earlier,
    500 m further east, is the same meeting (the same manoeuvre)."""
    sc_now = replace(open_water, vessels=(vessel_ahead(2500.0, 2000.0),))
    sc_before = replace(open_water, vessels=(vessel_ahead(3000.0, 2000.0),))
    state = [500.0, 2000.0, 0.0, 5.0, 0.0, 0.0]
    a = emergency_path(sc_now, state, 100.0, 100.0, turn_radius_m=300.0)
    b = emergency_path(sc_before, state, 100.0, 0.0, turn_radius_m=300.0)
    assert a.course_change_deg == b.course_change_deg and a.speed == b.speed
    assert np.allclose(a.rows, b.rows)
    assert a.rows[0, 0] == 100.0


def test_nothing_to_judge(open_water):
    assert emergency_path(open_water, [500.0, 2000.0, 0.0, 5.0], 0.0, 0.0,
                          turn_radius_m=300.0) is None
    sc = replace(open_water, vessels=(vessel_ahead(2500.0, 2000.0),))
    assert emergency_path(sc, [500.0, 2000.0, math.nan, 5.0], 0.0, 0.0,
                          turn_radius_m=300.0) is None


def test_flight_planner_flies_the_emergency_when_nothing_keeps_clear():
    """A USV already inside a head-on vessel's red zone, no escape planning
    (``escape_scale`` 0): the replan finds no plan, and with no plan in force it flies the
    emergency manoeuvre (outcome ``emergency``, said in the result's warnings); it keeps no
    plan in force, so the next replan plans from the state."""
    sc = load_scenario(HEADON_V5)
    margin, radius = vessel_defaults(load_vessel_params(vessel_params_path(sc)))
    v = vessel_ahead(1300.0, 2000.0)
    sc = replace(sc, vessels=(v,))
    rp = Replanner(sc, iterations_per_replan=10, seed=0, margin_m=margin, escape_scale=0.0)
    fp = FlightPlanner(rp, FlightParams(turn_radius_m=radius, colregs=False))
    track = np.array([[v.x, v.y, -v.speed, 0.0, v.length, v.beam, v.id]])
    fl = fp.replan(0.0, [500.0, 2000.0, 0.0, 5.0, 0.0, 0.0], track, None, sc.goal, index=0)
    assert not fl.result.ok  # nothing was planned
    assert fl.ok and fl.outcome == 'emergency', (fl.outcome, fl.error)
    assert any(w.startswith('emergency manoeuvre') for w in fl.result.warnings)
    assert fl.path[0, 0] == 0.0 and np.allclose(fl.path[0, 1:3], [500.0, 2000.0])
    assert fp.current is None
