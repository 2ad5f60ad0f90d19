"""The ship-domain geometry (eq. 10-15, §4.4; SPEC §5): one implementation, used by the
planner's cost, the simulator's judging, ``/plan/markers`` and the figures.

A vessel's domain is an ellipse aligned with its heading, reaching ``fore`` [m] ahead of the
vessel's centre and ``stern`` [m] astern, ``side`` [m] abeam (:func:`ship_domain_axes`). As an
ellipse it has semi-axis ``a = (fore + stern) / 2`` along track, centred ``c = (fore - stern)
/ 2`` ahead of the vessel, and semi-axis ``b = side`` across. The zones are that ellipse
scaled about its own centre: red (scale 1, the domain), blue (``blue_scale``), green
(``green_scale``). :func:`zone_at` scores a point, :func:`domain_outline` draws a zone: both
from the same ``a``, ``c``, ``b``.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from .colregs import role_axes

__all__ = ['V_X', 'V_Y', 'V_VX', 'V_VY', 'V_COS', 'V_SIN', 'V_A', 'V_C', 'V_B', 'V_REACH2',
           'V_REACH', 'V_SPEED', 'N_VESSEL_COLS', 'ship_domain_axes', 'ellipse_of',
           'pack_vessels', 'zone_at', 'domain_outline']

# Column layout of the packed vessel array used by the kernels (see pack_vessels).
V_X, V_Y, V_VX, V_VY, V_COS, V_SIN, V_A, V_C, V_B, V_REACH2, V_REACH, V_SPEED = range(12)
N_VESSEL_COLS = 12


def ship_domain_axes(speed: float, length: float, beam: float, t_sample: float, r_min: float,
                     dislimit: float, usv_sd: float, side_ratio: float = 1.0
                     ) -> tuple[float, float, float]:
    """Fore, stern and side extents [m] of a vessel's domain (eq. 12-14; SPEC §5).

    ``SD_fore`` (eq. 12-13): r_fore = V t below Dislimit, else 2 Dislimit - V t; at least r_min.
    ``SD_stern`` (eq. 14): V t below Dislimit, else r_min. Side (our reading of the unstated
    extent): clamp(side_ratio V t, r_min, Dislimit); ``side_ratio`` 1 is the first reading,
    below 1 makes a fast vessel's domain longer than wide (the paper's "risk ahead is
    larger"). Each extent is measured from the vessel's hull, so half its length (fore/stern)
    or half its beam (side) is added, and the USV's own safety distance SD of eq. 10 on every
    axis. ``TotalSD`` of eq. 15 is ``fore + stern``.
    """
    vt = speed * t_sample
    r_fore = vt if vt < dislimit else 2.0 * dislimit - vt
    sd_fore = r_fore if r_fore >= r_min else r_min
    sd_stern = vt if vt < dislimit else r_min
    side = min(max(side_ratio * vt, r_min), dislimit)
    return (sd_fore + 0.5 * length + usv_sd, sd_stern + 0.5 * length + usv_sd,
            side + 0.5 * beam + usv_sd)


def domain_axes(speed: float, length: float, beam: float, domain, *,
                margin_m: float = 0.0) -> tuple[float, float, float]:
    """:func:`ship_domain_axes` with the parameters of a ``ShipDomain``; ``margin_m`` [m] is
    added to every axis (the planner's hull-and-tracking margin, SPEC §7), and ``speed`` x
    the domain's ``time_margin_s`` to fore and stern (the planner's schedule-slip margin)."""
    fore, stern, side = ship_domain_axes(speed, length, beam, domain.t_sample, domain.r_min,
                                         domain.dislimit, domain.usv_safety_distance,
                                         getattr(domain, 'side_ratio', 1.0))
    slip = abs(speed) * getattr(domain, 'time_margin_s', 0.0)
    return fore + margin_m + slip, stern + margin_m + slip, side + margin_m


def ellipse_of(fore: float, stern: float, side: float) -> tuple[float, float, float]:
    """(a, c, b) [m]: semi-axis along track, offset of the centre ahead of the vessel,
    semi-axis across."""
    return 0.5 * (fore + stern), 0.5 * (fore - stern), side


def pack_vessels(vessels, domain, *, margin_m: float = 0.0) -> np.ndarray:
    """Pack vessels (``Vessel`` or rows x, y, heading, speed, length, beam) for the kernels.

    Columns ``V_*``: position, velocity, heading cos/sin, the ellipse (a, c, b) of
    :func:`ellipse_of`, and the radius (and its square) beyond which the green zone cannot
    reach. Vessels move at constant velocity (the planner's prediction). ``margin_m`` [m] is
    added to every domain axis (:func:`domain_axes`). Row ``i`` is vessel ``i``. A ``Vessel``
    with a COLREG ``role`` (the planner's; rows have none) gets its planning domain
    (:func:`usv_interfaces_py.colregs.role_axes`): a held vessel's own row shrinks, and a
    role's extension is one more row after the vessels' rows, an ellipse moving with the
    vessel (off to its starboard by packing its position there), so that the kernels, the
    reference and every check see the union without knowing of roles.
    """
    rows, extra = [], []
    for v in vessels:
        role = ''
        if hasattr(v, 'heading'):
            x, y, hdg, spd, length, beam = v.x, v.y, v.heading, v.speed, v.length, v.beam
            role = getattr(v, 'role', '')
        else:
            x, y, hdg, spd, length, beam = (float(q) for q in v[:6])
        axes = domain_axes(spd, length, beam, domain, margin_m=margin_m)
        if role:
            axes, ext = role_axes(*axes, role, speed=spd, length=length, beam=beam,
                                  hull_sd=domain.usv_safety_distance + margin_m,
                                  t_sample=domain.t_sample)
            if ext is not None:
                extra.append(_packed_row(x, y, hdg, spd, ext[:3], domain, ext[3]))
        rows.append(_packed_row(x, y, hdg, spd, axes, domain, 0.0))
    out = np.zeros((len(rows) + len(extra), N_VESSEL_COLS))
    for i, r in enumerate(rows + extra):
        out[i] = r
    return out


def _packed_row(x, y, hdg, spd, axes, domain, starboard_shift: float) -> tuple:
    a, c, b = ellipse_of(*axes)
    reach = domain.green_scale * max(a, b) + abs(c)
    ch, sh = math.cos(hdg), math.sin(hdg)
    return (x + starboard_shift * sh, y - starboard_shift * ch, spd * ch, spd * sh, ch, sh,
            a, c, b, reach * reach, reach, abs(spd))


@njit
def zone_at(x, y, t, vessels, zone_p, blue2, green2):
    """Zone of a point at time t (eq. 10 generalised to ellipses; §4.4).

    Returns ``(red, p)``: ``red`` is True inside any vessel's domain (P = 1, infeasible);
    ``p`` is the sum over vessels of the zone probability (blue ``zone_p[1]`` inside
    ``blue_scale`` x the domain, green ``zone_p[2]`` inside ``green_scale`` x the domain).
    """
    p = 0.0
    red = False
    for i in range(vessels.shape[0]):
        dx = x - (vessels[i, V_X] + vessels[i, V_VX] * t)
        dy = y - (vessels[i, V_Y] + vessels[i, V_VY] * t)
        if dx * dx + dy * dy > vessels[i, V_REACH2]:
            continue
        along = ((dx * vessels[i, V_COS] + dy * vessels[i, V_SIN] - vessels[i, V_C])
                 / vessels[i, V_A])
        across = (-dx * vessels[i, V_SIN] + dy * vessels[i, V_COS]) / vessels[i, V_B]
        q = along * along + across * across
        if q <= 1.0:
            red = True
            p += zone_p[0]
        elif q <= blue2:
            p += zone_p[1]
        elif q <= green2:
            p += zone_p[2]
    return red, p


def domain_outline(x: float, y: float, heading: float, axes, scale: float = 1.0, *,
                   n_points: int = 48) -> np.ndarray:
    """Closed outline ``(n_points + 1, 2)`` [m] of a zone: the domain with extents ``axes =
    (fore, stern, side)`` of a vessel at (x, y) with ``heading`` [rad, ENU], scaled by
    ``scale`` about the ellipse's centre (1 red, ``blue_scale``, ``green_scale``), exactly
    the boundary :func:`zone_at` uses."""
    a, c, b = ellipse_of(*(float(q) for q in np.asarray(axes, dtype=np.float64).reshape(3)))
    phi = np.linspace(0.0, 2.0 * np.pi, n_points + 1)
    along = c + scale * a * np.cos(phi)
    across = scale * b * np.sin(phi)
    ch, sh = math.cos(heading), math.sin(heading)
    out = np.empty((n_points + 1, 2))
    out[:, 0] = x + ch * along - sh * across
    out[:, 1] = y + sh * along + ch * across
    out[-1] = out[0]
    return out
