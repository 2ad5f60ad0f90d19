"""usv_planner.smoothing: fillets on grid paths, clearance re-check, grid-corner fallback."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from usv_interfaces_py.domain import pack_vessels
from usv_planner.grid import DIR_ANGLE, DIRS
from usv_planner.smoothing import (clearance_ok, fillet_radii, flyable_path, min_turn_radius,
                                   smooth_path, turn_radii)

NO_VESSELS = np.zeros((0, 12))
ZONE_P = np.array([1.0, 0.5e-4, 0.25e-4])


def grid_path(dirs, speeds, res=100.0, stops=(), stop_s=30.0, t0=0.0):
    """A 16-grid path from direction indices; ``stops``: step indices preceded by a stop."""
    rows = [(t0, 0.0, 0.0, DIR_ANGLE[dirs[0]], 5.0)]
    for k, (d, s) in enumerate(zip(dirs, speeds)):
        t, x, y, h, _ = rows[-1]
        if k in stops:
            rows.append((t + stop_s, x, y, h, 0.0))
            t = rows[-1][0]
        dx, dy = DIRS[d] * res
        rows.append((t + math.hypot(dx, dy) / s, x + dx, y + dy, DIR_ANGLE[d], s))
    return np.array(rows)


def polyline(points, speed=5.0, t0=0.0):
    p = np.asarray(points, dtype=float)
    rows = [(t0, p[0, 0], p[0, 1], 0.0, speed)]
    for a, b in zip(p[:-1], p[1:]):
        L = math.hypot(*(b - a))
        rows.append((rows[-1][0] + L / speed, b[0], b[1], math.atan2(*(b - a)[::-1]), speed))
    return np.array(rows)


def random_grid_path(seed, n=60, res=100.0, stops=()):
    rng = np.random.default_rng(seed)
    d = [int(rng.integers(16))]
    for _ in range(n - 1):
        d.append(int((d[-1] + rng.integers(-1, 2)) % 16))
    return grid_path(d, rng.choice([2.5, 5.0, 7.5], n), res=res, stops=stops)


def dist_to_polyline(p, rows):
    best = math.inf
    for a, b in zip(rows[:-1, 1:3], rows[1:, 1:3]):
        ab = b - a
        L2 = ab @ ab
        f = 0.0 if L2 == 0 else min(1.0, max(0.0, (p - a) @ ab / L2))
        best = min(best, math.hypot(*(a + f * ab - p)))
    return best


def corner_turns(rows):
    """Heading change at each interior row between two moving legs."""
    seg = np.diff(rows[:, 1:3], axis=0)
    psi = np.arctan2(seg[:, 1], seg[:, 0])
    moving = np.hypot(seg[:, 0], seg[:, 1]) > 1e-6
    out = np.zeros(rows.shape[0])
    for j in range(1, rows.shape[0] - 1):
        if moving[j - 1] and moving[j]:
            out[j] = (psi[j] - psi[j - 1] + math.pi) % (2 * math.pi) - math.pi
    return out


def test_full_radius_where_legs_allow():
    R = 212.0
    g = random_grid_path(1, res=1000.0)  # legs >= 1 km: every fillet fits
    radii = fillet_radii(g, R)
    turns = corner_turns(g)
    assert np.all(radii[np.abs(turns) > 1e-6] == pytest.approx(R))
    assert np.all(np.isinf(radii[np.abs(turns) <= 1e-6]))
    out = smooth_path(g, R)
    assert min_turn_radius(out) >= R * (1 - 1e-9)
    assert np.sum(np.isclose(turn_radii(out), R, rtol=1e-9)) > 5 * np.sum(np.abs(turns) > 1e-6)


def test_radius_shrinks_only_as_the_legs_demand():
    R = 400.0
    g = random_grid_path(2)  # 100 m cells: some fillets must shrink
    radii = fillet_radii(g, R)
    turns = corner_turns(g)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(g[:, 1:3], axis=0).T))))
    brk = np.flatnonzero((np.abs(turns) > 1e-6) | (np.arange(len(g)) % (len(g) - 1) == 0))
    shrunk = 0
    for j in np.flatnonzero(np.abs(turns) > 1e-6):
        k = np.searchsorted(brk, j)
        room = 0.5 * min(s[j] - s[brk[k - 1]], s[brk[k + 1]] - s[j])
        expect = min(R, room / math.tan(0.5 * abs(turns[j])))
        assert radii[j] == pytest.approx(expect, rel=1e-9)
        shrunk += expect < R
    assert 0 < shrunk < len(brk) - 2
    out = smooth_path(g, R)
    finite = np.isfinite(radii)
    assert min_turn_radius(out) >= radii[finite].min() * (1 - 1e-9)


@pytest.mark.parametrize('seed', [3, 4, 5])
def test_stays_near_the_grid_polyline(seed):
    R = 212.0
    g = random_grid_path(seed)
    radii = fillet_radii(g, R)
    turns = corner_turns(g)
    bound = max(r * (1 / math.cos(0.5 * abs(d)) - 1)
                for r, d in zip(radii, turns) if math.isfinite(r))
    out = smooth_path(g, R, spacing_m=7.0)
    dev = max(dist_to_polyline(p, g) for p in out[:, 1:3])
    assert 0.2 * bound < dev <= bound + 1e-6


def test_start_goal_and_times():
    g = random_grid_path(6, stops=(10, 30))
    g[:, 0] += 1000.0
    out, leg = smooth_path(g, 212.0, return_index=True)
    assert np.array_equal(out[0, :3], g[0, :3]) and out[0, 3] == g[0, 3]
    assert np.array_equal(out[-1, 1:3], g[-1, 1:3])
    dt = np.diff(out[:, 0])
    assert np.all(dt >= 0)
    chord = np.hypot(*np.diff(out[:, 1:3], axis=0).T)
    moving = chord > 1e-6
    assert np.allclose(chord[moving] / dt[moving], out[1:, 4][moving], rtol=1e-9)
    # each segment runs at a speed of the grid leg(s) it lies on
    assert np.all(np.diff(leg) >= 0) and leg[0] == 0 and leg[-1] == len(g) - 1
    legs_speed = g[leg[1:], 4]
    assert np.array_equal(out[1:, 4][moving], legs_speed[moving])
    # smoothing shortens the path, so it arrives no later than the grid path
    assert out[-1, 0] <= g[-1, 0] + 1e-9


def test_stops_are_kept():
    g = grid_path([0, 1, 2, 2, 3, 4, 4], [5.0] * 7, stops=(3, 5), stop_s=42.0)
    out, leg = smooth_path(g, 212.0, return_index=True)
    stops = np.flatnonzero(np.all(np.diff(g[:, 1:3], axis=0) == 0, axis=1)) + 1
    assert len(stops) == 2
    for k in stops:
        m = np.flatnonzero(leg == k)
        assert len(m) == 1, 'a stop is one row'
        m = int(m[0])
        assert np.array_equal(out[m, 1:3], g[k, 1:3])
        assert np.array_equal(out[m - 1, 1:3], g[k, 1:3])  # arrived at the point itself
        assert out[m, 0] - out[m - 1, 0] == pytest.approx(42.0)
        assert out[m, 4] == 0.0
    # no fillet next to a stop
    radii = fillet_radii(g, 212.0)
    for k in stops:
        assert np.isinf(radii[k - 1]) and np.isinf(radii[k])


def test_leg_index_cuts_at_grid_rows():
    R = 212.0
    g = random_grid_path(7)
    out, leg = smooth_path(g, R, return_index=True)
    radii = fillet_radii(g, R)
    turns = corner_turns(g)
    for k in range(len(g)):
        last = out[leg <= k][-1]
        if math.isinf(radii[k]):
            assert np.allclose(last[1:3], g[k, 1:3])
        else:  # the arc midpoint, R (sec - 1) from the corner
            d = math.hypot(*(last[1:3] - g[k, 1:3]))
            assert d == pytest.approx(radii[k] * (1 / math.cos(0.5 * abs(turns[k])) - 1),
                                      rel=1e-6)


def test_headings_continuous():
    R, spacing = 212.0, 10.0
    g = random_grid_path(8, res=500.0)
    out = smooth_path(g, R, spacing_m=spacing)
    dpsi = np.abs((np.diff(out[:, 3]) + math.pi) % (2 * math.pi) - math.pi)
    assert dpsi.max() <= spacing / R + 1e-9
    # and the heading is the tangent: the chord direction is within half a piece of it
    seg = np.diff(out[:, 1:3], axis=0)
    chord = np.arctan2(seg[:, 1], seg[:, 0])
    err = np.abs((chord - out[1:, 3] + math.pi) % (2 * math.pi) - math.pi)
    assert err.max() <= 0.5 * spacing / R + 1e-9


def test_keeping_every_corner_gives_the_grid_path():
    g = random_grid_path(9, stops=(5,))
    out = smooth_path(g, 212.0, keep_corners=range(len(g)))
    assert out.shape == g.shape
    assert np.allclose(out[:, :3], g[:, :3])
    assert np.allclose(out[:, 4], g[:, 4])


def test_fillet_into_an_island_keeps_the_grid_corner():
    # two left corners; an island just inside the first corner: clear of both legs
    # (100 m > 50 + 20) but the 300 m fillet's midpoint, 124 m inside the corner, is in it.
    g = polyline([(0, 0), (1000, 0), (1000, 1000), (0, 1000)])
    island = np.array([[900.0, 100.0, 50.0]])
    R = 300.0
    assert np.all(clearance_ok(g, island, 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0))
    smooth = smooth_path(g, R)
    assert not np.all(clearance_ok(smooth, island, 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0))
    out, kept, leg = flyable_path(g, R, island, 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0,
                                  return_index=True)
    assert kept == 1
    assert np.all(clearance_ok(out, island, 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0))
    assert np.allclose(out[leg <= 1][-1, 1:3], (1000, 0))  # the grid corner itself
    radii = turn_radii(out)
    assert np.sum(np.isclose(radii, R)) > 5  # the second corner is still a fillet
    dpsi = np.abs((np.diff(out[:, 3]) + math.pi) % (2 * math.pi) - math.pi)
    assert np.sum(dpsi > 10 / R + 1e-9) == 1 and dpsi.max() == pytest.approx(math.pi / 2)
    # without the island nothing is kept
    out2, kept2 = flyable_path(g, R, np.zeros((0, 3)), 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0)
    assert kept2 == 0 and np.array_equal(out2, smooth)


def _domain():
    return SimpleNamespace(t_sample=10.0, r_min=50.0, dislimit=200.0, usv_safety_distance=20.0,
                           blue_scale=1.5, green_scale=2.0)


def test_clearance_sees_vessels_at_the_path_time():
    # a vessel northbound on x = 500 at 5 m/s, at y = -500 at time 0
    packed = pack_vessels([(500.0, -500.0, math.pi / 2, 5.0, 100.0, 20.0)], _domain())
    g = polyline([(0, 0), (1000, 0)], speed=5.0)  # at x = 500 at t = 100 s, as is the vessel
    blue2, green2 = 1.5 ** 2, 2.0 ** 2
    assert not clearance_ok(g, np.zeros((0, 3)), 0.0, packed, ZONE_P, blue2, green2)[0]
    # the same path stamped 200 s later is clear, unless the packed positions refer to
    # t = 200 s (t_offset), which puts the vessel back at the crossing
    late = g.copy()
    late[:, 0] += 200.0
    assert clearance_ok(late, np.zeros((0, 3)), 0.0, packed, ZONE_P, blue2, green2)[0]
    assert not clearance_ok(late, np.zeros((0, 3)), 0.0, packed, ZONE_P, blue2, green2,
                            t_offset=200.0)[0]
    # a stop in the vessel's way is seen while the path waits there
    wait = np.array([[0.0, 500.0, 0.0, 0.0, 0.0], [300.0, 500.0, 0.0, 0.0, 0.0]])
    assert not clearance_ok(wait, np.zeros((0, 3)), 0.0, packed, ZONE_P, blue2, green2)[0]


def test_flyable_path_keeps_vessel_clearance():
    """A vessel crosses just behind the grid path's timing; smoothing makes the USV earlier
    by cutting corners, which may bring it into the red zone; the result must be clear."""
    R = 212.0
    g = grid_path([2, 2, 1, 0, 0, 0, 0, 0, 0, 0], [5.0] * 10)
    blue2, green2 = 2.25, 4.0
    base = smooth_path(g, R)
    # find a crossing vessel that the grid path clears but the smoothed path does not; the
    # search's first hit on this tree (dt_lead 42 s, t_cross 92 s, the 2957th pair) is tried
    # first, so that the whole range is searched only when the code has changed
    found = None
    pairs = [(42.0, 92.0)] + [(dt_lead, t_cross) for dt_lead in np.arange(0.0, 60.0, 1.0)
                              for t_cross in np.arange(60.0, 200.0, 2.0)]
    for dt_lead, t_cross in pairs:
        x_cross = np.interp(t_cross, g[:, 0], g[:, 1])
        v = [(x_cross, 0.0 - 5.0 * (t_cross + dt_lead) + 600.0, math.pi / 2, 5.0, 60.0,
              12.0)]
        packed = pack_vessels(v, _domain())
        if (np.all(clearance_ok(g, np.zeros((0, 3)), 0, packed, ZONE_P, blue2, green2))
                and not np.all(clearance_ok(base, np.zeros((0, 3)), 0, packed, ZONE_P,
                                            blue2, green2))):
            found = packed
            break
    assert found is not None, 'no such crossing in the search range'
    out, kept = flyable_path(g, R, np.zeros((0, 3)), 0.0, found, ZONE_P, blue2, green2)
    assert kept >= 1
    assert np.all(clearance_ok(out, np.zeros((0, 3)), 0.0, found, ZONE_P, blue2, green2))


def test_rejects_bad_input():
    with pytest.raises(ValueError, match='radius'):
        smooth_path(polyline([(0, 0), (1, 0)]), 0.0)
    with pytest.raises(ValueError, match='spacing'):
        smooth_path(polyline([(0, 0), (1, 0)]), 10.0, spacing_m=-1.0)
    with pytest.raises(ValueError, match='rows'):
        smooth_path(np.zeros((3, 4)), 10.0)
    one = np.array([[5.0, 1.0, 2.0, 0.3, 0.0]])
    assert np.array_equal(smooth_path(one, 10.0), one)


def test_a_grid_leg_that_fails_reverts_nothing():
    # an island on the second leg's straight part: the grid path fails there too, so no
    # fillet is undone for it (only fillets that break clearance themselves are)
    g = polyline([(0, 0), (1000, 0), (1000, 1000), (0, 1000)])
    island = np.array([[1000.0, 500.0, 30.0]])
    assert not np.all(clearance_ok(g, island, 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0))
    out, kept = flyable_path(g, 300.0, island, 20.0, NO_VESSELS, ZONE_P, 2.25, 4.0)
    assert kept == 0
    assert np.array_equal(out, smooth_path(g, 300.0))
