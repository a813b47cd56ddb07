"""numba kernels: scalar vector field, fixed-step Heun (noise) and RK4 (grids).

Plain functions on floats and arrays, no configs or files.  They
compute the same field as
[`granular_clock.model.equations.rhs_array`][granular_clock.model.equations.rhs_array]; a test
checks that they agree.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def field4(n, m, sl, sr, A, R, lam, sign):  # noqa: ANN001, ANN201 - numba kernel
    """``dy/dt`` of the model at one state; returns a 4-tuple."""
    fl = math.exp(-(n * n + R * m * m) / A)
    u = 1.0 - n
    v = 1.0 - m
    fr = math.exp(-(u * u + R * v * v) / A)
    return (
        -n * fl * (1.0 - sl) + u * fr * (1.0 - sr),
        -m * fl * (1.0 + sl) + v * fr * (1.0 + sr),
        sign * lam * (n * m - sl),
        sign * lam * (u * v - sr),
    )


@njit(cache=True)
def heun_chunk(x, kicks, dt, stride, A, R, lam, sign, out):  # noqa: ANN001, ANN201
    """Advance ``x`` (r, 4) in place through ``kicks`` (steps, r, 4) with stochastic Heun.

    Every ``stride`` steps the state is written to ``out[:, j]`` (j = 0, 1, ...).
    """
    n_steps = kicks.shape[0]
    r = x.shape[0]
    for i in range(r):
        a0, a1, a2, a3 = x[i, 0], x[i, 1], x[i, 2], x[i, 3]
        j = 0
        for k in range(n_steps):
            w0, w1, w2, w3 = kicks[k, i, 0], kicks[k, i, 1], kicks[k, i, 2], kicks[k, i, 3]
            f0, f1, f2, f3 = field4(a0, a1, a2, a3, A, R, lam, sign)
            p0 = a0 + f0 * dt + w0
            p1 = a1 + f1 * dt + w1
            p2 = a2 + f2 * dt + w2
            p3 = a3 + f3 * dt + w3
            g0, g1, g2, g3 = field4(p0, p1, p2, p3, A, R, lam, sign)
            a0 += 0.5 * (f0 + g0) * dt + w0
            a1 += 0.5 * (f1 + g1) * dt + w1
            a2 += 0.5 * (f2 + g2) * dt + w2
            a3 += 0.5 * (f3 + g3) * dt + w3
            if (k + 1) % stride == 0:
                out[i, j, 0] = a0
                out[i, j, 1] = a1
                out[i, j, 2] = a2
                out[i, j, 3] = a3
                j += 1
        x[i, 0], x[i, 1], x[i, 2], x[i, 3] = a0, a1, a2, a3


@njit(cache=True, parallel=True)
def rk4_grid_summary(y0, A, R, lam, sign, dt, n_steps, n_window, stride):  # noqa: ANN001, ANN201
    """Fixed-step RK4 for many parameter points; statistics of the last window.

    Parameters
    ----------
    y0 : (4,) start, the same for all points
    A, R : (k,) parameters per point; ``lam``, ``sign`` scalars
    dt : step; n_steps : total steps; n_window : the last ``n_window`` steps are
        the measuring window, sampled every ``stride`` steps.

    Returns
    -------
    (k, 6) array: min n, max n, min m, max m, mean n, mean m over the window.
    """
    k = A.shape[0]
    out = np.empty((k, 6))
    for p in prange(k):
        a, rr = A[p], R[p]
        y0_, y1, y2, y3 = y0[0], y0[1], y0[2], y0[3]
        lo_n, hi_n, lo_m, hi_m = 1e300, -1e300, 1e300, -1e300
        s_n = 0.0
        s_m = 0.0
        count = 0
        for step in range(n_steps):
            k1 = field4(y0_, y1, y2, y3, a, rr, lam, sign)
            k2 = field4(y0_ + 0.5 * dt * k1[0], y1 + 0.5 * dt * k1[1],
                        y2 + 0.5 * dt * k1[2], y3 + 0.5 * dt * k1[3], a, rr, lam, sign)
            k3 = field4(y0_ + 0.5 * dt * k2[0], y1 + 0.5 * dt * k2[1],
                        y2 + 0.5 * dt * k2[2], y3 + 0.5 * dt * k2[3], a, rr, lam, sign)
            k4 = field4(y0_ + dt * k3[0], y1 + dt * k3[1], y2 + dt * k3[2], y3 + dt * k3[3],
                        a, rr, lam, sign)
            y0_ += dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            y1 += dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            y2 += dt / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
            y3 += dt / 6.0 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
            if step >= n_steps - n_window and step % stride == 0:
                lo_n = min(lo_n, y0_)
                hi_n = max(hi_n, y0_)
                lo_m = min(lo_m, y1)
                hi_m = max(hi_m, y1)
                s_n += y0_
                s_m += y1
                count += 1
        out[p, 0] = lo_n
        out[p, 1] = hi_n
        out[p, 2] = lo_m
        out[p, 3] = hi_m
        out[p, 4] = s_n / max(count, 1)
        out[p, 5] = s_m / max(count, 1)
    return out
