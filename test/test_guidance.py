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
    assert yaw > 20.0 and off > 50.0
