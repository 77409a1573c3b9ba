"""Desired paths of the object's centre: t -> (p, pd, pdd) in the world frame (MODEL §4).

Both paths are horizontal closed curves parametrised by arc length ``s``; the arc length
follows a quintic rest-to-rest timing law over one lap, ``s(t) = S sigma(t / T)`` with
``sigma(u) = 10 u^3 - 15 u^4 + 6 u^5``, so position, velocity and acceleration are
analytic and the path starts and ends at rest. After the lap the reference holds.

- ``circle``: radius R, starting at centre + (R, 0, 0), counter-clockwise from above.
- ``square``: side a with corners rounded to radius rc, starting at the middle of its
  +x side, counter-clockwise. Curvature jumps from 0 to 1/rc where straights meet
  arcs, so the reference acceleration steps there (the paper's corner deviations).

Units: metres, seconds.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dualarm.config import PathConfig


class PathSample(NamedTuple):
    """Reference samples: positions, velocities, accelerations, each shape (n, 3)."""

    p: np.ndarray  # [m]
    v: np.ndarray  # [m/s]
    a: np.ndarray  # [m/s^2]


def timing_law(t: np.ndarray, total: float, lap_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic rest-to-rest law: path parameter and its first two derivatives.

    Parameters
    ----------
    t : array_like
        Times [s], shape (n,).
    total : float
        Parameter value at the end of the lap (arc length [m]).
    lap_time : float
        Duration T of the lap [s]; the parameter holds at ``total`` after it.

    Returns
    -------
    s, sd, sdd : numpy.ndarray
        Shape (n,) each.
    """
    u = np.clip(np.asarray(t, dtype=np.float64) / lap_time, 0.0, 1.0)
    inside = (np.asarray(t) >= 0) & (np.asarray(t) <= lap_time)
    s = total * (10 * u**3 - 15 * u**4 + 6 * u**5)
    sd = np.where(inside, total * (30 * u**2 - 60 * u**3 + 30 * u**4) / lap_time, 0.0)
    sdd = np.where(inside, total * (60 * u - 180 * u**2 + 120 * u**3) / lap_time**2, 0.0)
    return s, sd, sdd


def _segments(cfg: PathConfig) -> list[tuple]:
    """Pieces of the path as (kind, length, data) in order, in the path's plane (x, y)."""
    if cfg.kind == "circle":
        return [("arc", 2 * np.pi * cfg.radius, (0.0, 0.0, cfg.radius, 0.0))]
    half = cfg.side / 2
    rc = cfg.corner_radius
    b = half - rc  # half length of each straight
    segs: list[tuple] = []
    # Start at (half, 0) heading +y. Sides in CCW order: +x, +y, -x, -y.
    directions = [(0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)]
    starts = [(half, -b), (b, half), (-half, b), (-b, -half)]
    centres = [(b, b), (-b, b), (-b, -b), (b, -b)]
    for k in range(4):
        d = directions[k]
        p0 = starts[k]
        segs.append(("line", 2 * b, (p0[0], p0[1], d[0], d[1])))
        if rc > 0:
            segs.append(("arc", 0.5 * np.pi * rc, (centres[k][0], centres[k][1], rc, k * 0.5 * np.pi)))
    # Rotate the list so that the path starts at the middle of the +x side.
    first = segs[0]
    segs[0] = ("line", b, (first[2][0], 0.0, first[2][2], first[2][3]))
    segs.append(("line", b, (first[2][0], -b, first[2][2], first[2][3])))
    return segs


def path_length(cfg: PathConfig) -> float:
    """Total arc length of one lap [m]."""
    return float(sum(seg[1] for seg in _segments(cfg)))


def geometry(cfg: PathConfig, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, unit tangent and curvature vector at arc lengths s.

    Parameters
    ----------
    cfg : PathConfig
    s : array_like
        Arc lengths [m], shape (n,), in [0, path_length].

    Returns
    -------
    pos, tangent, curv : numpy.ndarray
        Shape (n, 3) each: position relative to the centre [m], unit tangent [-], and
        curvature vector d(tangent)/ds [1/m].
    """
    s = np.asarray(s, dtype=np.float64)
    n = s.shape[0]
    pos = np.zeros((n, 3))
    tan = np.zeros((n, 3))
    curv = np.zeros((n, 3))
    start = 0.0
    segs = _segments(cfg)
    for i, (kind, length, data) in enumerate(segs):
        last = i == len(segs) - 1
        mask = (s >= start) & ((s <= start + length) if last else (s < start + length))
        ls = s[mask] - start
        if kind == "line":
            x0, y0, dx, dy = data
            pos[mask, 0] = x0 + dx * ls
            pos[mask, 1] = y0 + dy * ls
            tan[mask, 0] = dx
            tan[mask, 1] = dy
        else:
            cx, cy, rad, phi0 = data
            phi = phi0 + ls / rad
            pos[mask, 0] = cx + rad * np.cos(phi)
            pos[mask, 1] = cy + rad * np.sin(phi)
            tan[mask, 0] = -np.sin(phi)
            tan[mask, 1] = np.cos(phi)
            curv[mask, 0] = -np.cos(phi) / rad
            curv[mask, 1] = -np.sin(phi) / rad
        start += length
    return pos, tan, curv


def sample(cfg: PathConfig, t: np.ndarray) -> PathSample:
    """The object's desired position, velocity and acceleration at times t.

    Parameters
    ----------
    cfg : PathConfig
    t : array_like
        Times [s], shape (n,).

    Returns
    -------
    PathSample
        World-frame p [m], v [m/s], a [m/s^2], each shape (n, 3). With
        ``v = tangent sd`` and ``a = tangent sdd + curvature sd^2``.
    """
    total = path_length(cfg)
    s, sd, sdd = timing_law(t, total, cfg.lap_time)
    pos, tan, curv = geometry(cfg, np.clip(s, 0.0, total))
    p = pos + np.asarray(cfg.center)
    v = tan * sd[:, None]
    a = tan * sdd[:, None] + curv * (sd**2)[:, None]
    return PathSample(p, v, a)
