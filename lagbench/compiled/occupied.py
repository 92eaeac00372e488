"""The loops of the fluid-volume measure (lagbench/budgets.py holds the method and its
equations): the particles' concentration and its gradient on a grid, the occupied area read
from them, and the concentration at the particles.

The grid sum runs serially in particle order, so its bits do not depend on the thread count;
a measure taken once per step over a few thousand particles does not need the thread pool.
"""

from __future__ import annotations

import numpy as np
from numba import njit

WENDLAND_2D = 7.0 / (4.0 * np.pi)
"""The normalisation of the 2-D Wendland C2 kernel of support 2h, times h^2."""


@njit(cache=True)
def concentration_grid(position, volume, h, spacing, lower, nx, ny):
    """c and grad c at the nodes lower + spacing (a, b), a < nx, b < ny:
    c(x) = sum_j volume W(|x - x_j|, h), W the 2-D Wendland C2 kernel of support 2h.
    Returns (c, dc/dx, dc/dy), each (nx, ny)."""
    c = np.zeros((nx, ny))
    cx = np.zeros((nx, ny))
    cy = np.zeros((nx, ny))
    support = 2.0 * h
    norm = volume * WENDLAND_2D / (h * h)
    reach = int(np.ceil(support / spacing)) + 1
    for p in range(position.shape[0]):
        x, y = position[p, 0], position[p, 1]
        a0 = int(np.floor((x - lower[0]) / spacing))
        b0 = int(np.floor((y - lower[1]) / spacing))
        for a in range(max(0, a0 - reach), min(nx, a0 + reach + 1)):
            dx = lower[0] + a * spacing - x
            for b in range(max(0, b0 - reach), min(ny, b0 + reach + 1)):
                dy = lower[1] + b * spacing - y
                r = np.sqrt(dx * dx + dy * dy)
                if not r < support:
                    continue
                q = r / support
                m = 1.0 - q
                c[a, b] += norm * m * m * m * m * (1.0 + 4.0 * q)
                if r > 0.0:
                    # dW/dr = -20 q (1 - q)^3 / (2h), along (x_node - x_p) / r.
                    slope = -norm * 20.0 * q * m * m * m / support / r
                    cx[a, b] += slope * dx
                    cy[a, b] += slope * dy
    return c, cx, cy


@njit(cache=True)
def occupied_area(c, cx, cy, spacing, level):
    """The area where c >= level: per node, the fraction of its cell on the inner side of
    the level line, from the linear model c + grad c . s over the cell (exact for a line
    parallel to an axis), times the cell's area; summed in node order."""
    total = 0.0
    for a in range(c.shape[0]):
        for b in range(c.shape[1]):
            spread = (abs(cx[a, b]) + abs(cy[a, b])) * spacing
            if spread > 0.0:
                fraction = 0.5 + (c[a, b] - level) / spread
                total += min(1.0, max(0.0, fraction))
            elif c[a, b] >= level:
                total += 1.0
    return total * spacing * spacing


@njit(cache=True)
def at_points(c, spacing, lower, points):
    """c interpolated bilinearly at ``points`` from the grid's nodes (0 off the grid)."""
    out = np.zeros(points.shape[0])
    nx, ny = c.shape
    for k in range(points.shape[0]):
        u = (points[k, 0] - lower[0]) / spacing
        v = (points[k, 1] - lower[1]) / spacing
        a, b = int(np.floor(u)), int(np.floor(v))
        if a < 0 or b < 0 or a + 1 >= nx or b + 1 >= ny:
            continue
        s, t = u - a, v - b
        out[k] = ((1 - s) * (1 - t) * c[a, b] + s * (1 - t) * c[a + 1, b]
                  + (1 - s) * t * c[a, b + 1] + s * t * c[a + 1, b + 1])
    return out
