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

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from dualarm.config import PathConfig


class PathSample(NamedTuple):
    """Reference samples: positions, velocities, accelerations, each shape (n, 3)."""

    p: np.ndarray  # [m]
    v: np.ndarray  # [m/s]
    a: np.ndarray  # [m/s^2]


@njit(cache=True)
def _timing(t, total, lap_time, s, sd, sdd):
    """Compiled core of :func:`timing_law`: fills s, sd, sdd (n,) at times t (n,)."""
    for k in range(t.shape[0]):
        inside = 0.0 <= t[k] <= lap_time
        u = min(max(t[k] / lap_time, 0.0), 1.0)
        s[k] = total * (10.0 * u**3 - 15.0 * u**4 + 6.0 * u**5)
        sd[k] = total * (30.0 * u**2 - 60.0 * u**3 + 30.0 * u**4) / lap_time if inside else 0.0
        sdd[k] = total * (60.0 * u - 180.0 * u**2 + 120.0 * u**3) / lap_time**2 if inside else 0.0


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
    t = np.ascontiguousarray(np.atleast_1d(t), dtype=np.float64)
    s, sd, sdd = np.empty_like(t), np.empty_like(t), np.empty_like(t)
    _timing(t, float(total), float(lap_time), s, sd, sdd)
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


def _segment_arrays(cfg: PathConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The segments as arrays for :func:`_geometry`: kind (0 line, 1 arc), length [m], data (4 each)."""
    segs = _segments(cfg)
    kind = np.array([0 if k == "line" else 1 for k, _, _ in segs], dtype=np.int64)
    length = np.array([float(length) for _, length, _ in segs])
    data = np.array([[float(v) for v in d] for _, _, d in segs])
    return kind, length, data


@njit(cache=True)
def _geometry(kind, length, data, s, pos, tan, curv):
    """Compiled core of :func:`geometry`: fills pos, tan, curv (n, 3) for arc lengths s (n,).

    Segment i covers ``[start_i, start_i + length_i)``, the last one its end too.
    """
    nseg = kind.shape[0]
    for k in range(s.shape[0]):
        sk = s[k]
        start = 0.0
        i = 0
        while i < nseg - 1 and sk >= start + length[i]:
            start += length[i]
            i += 1
        ls = sk - start
        pos[k, 2] = 0.0
        tan[k, 2] = 0.0
        curv[k, 2] = 0.0
        if kind[i] == 0:
            pos[k, 0] = data[i, 0] + data[i, 2] * ls
            pos[k, 1] = data[i, 1] + data[i, 3] * ls
            tan[k, 0] = data[i, 2]
            tan[k, 1] = data[i, 3]
            curv[k, 0] = 0.0
            curv[k, 1] = 0.0
        else:
            rad = data[i, 2]
            phi = data[i, 3] + ls / rad
            c = math.cos(phi)
            sn = math.sin(phi)
            pos[k, 0] = data[i, 0] + rad * c
            pos[k, 1] = data[i, 1] + rad * sn
            tan[k, 0] = -sn
            tan[k, 1] = c
            curv[k, 0] = -c / rad
            curv[k, 1] = -sn / rad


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
    s = np.ascontiguousarray(s, dtype=np.float64)
    n = s.shape[0]
    pos = np.empty((n, 3))
    tan = np.empty((n, 3))
    curv = np.empty((n, 3))
    _geometry(*_segment_arrays(cfg), s, pos, tan, curv)
    return pos, tan, curv


@njit(cache=True)
def _sample(kind, length, data, total, lap_time, center, t, p, v, a):
    """Compiled core of :func:`sample`: fills p, v, a (n, 3) at times t (n,)."""
    n = t.shape[0]
    s = np.empty(n)
    sd = np.empty(n)
    sdd = np.empty(n)
    _timing(t, total, lap_time, s, sd, sdd)
    for k in range(n):
        s[k] = min(max(s[k], 0.0), total)
    _geometry(kind, length, data, s, p, v, a)  # p <- position, v <- tangent, a <- curvature
    for k in range(n):
        for c in range(3):
            tangent = v[k, c]
            v[k, c] = tangent * sd[k]
            a[k, c] = tangent * sdd[k] + a[k, c] * sd[k] * sd[k]
            p[k, c] += center[c]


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
    t = np.ascontiguousarray(np.atleast_1d(t), dtype=np.float64)
    n = t.shape[0]
    p, v, a = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    center = np.asarray(cfg.center, dtype=np.float64)
    _sample(*_segment_arrays(cfg), path_length(cfg), float(cfg.lap_time), center, t, p, v, a)
    return PathSample(p, v, a)
