"""Limit cycles: period, amplitudes and phase lag, by integration with a Poincaré section.

Definitions (used everywhere in the package and in docs/model.md):

- **Period** ``T``: mean interval between the last successive upward crossings of
  the section ``n = 1/2`` (located to integrator accuracy by event detection),
  after a transient.
- **Amplitude** of ``n`` (of ``m``): half the peak-to-peak ``(max - min)/2`` over
  the last full period.
- **Phase lag** of ``m`` behind ``n``: ``phi_n - phi_m`` in radians, wrapped to
  ``(-pi, pi]``, where ``phi_x`` is the phase of the first Fourier harmonic
  ``int_0^T x(t) exp(-2 pi i t/T) dt`` over the last period.  Positive means
  ``m`` reaches its maximum later than ``n``.

A run counts as *periodic* when the section is crossed at least
``min_crossings`` times in the measuring window, the last periods agree to
``period_rtol`` and the amplitude of ``n`` exceeds ``amplitude_floor``;
otherwise the trajectory is settling on (or at) a fixed point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granular_clock.model.equations import ModelParams, jacobian, rhs
from granular_clock.model.integrate import check_state

AMPLITUDE_FLOOR = 1e-4


@dataclass(frozen=True)
class CycleMeasurement:
    """What integration found at one parameter point.

    Attributes
    ----------
    periodic : bool
        A limit cycle was found (see module docstring for the criterion).
    period : float
        ``T`` in model time units (``nan`` if not periodic).
    amplitude_n, amplitude_m : float
        Half peak-to-peak of ``n``, ``m`` over the last period (or the last window).
    phase_lag : float
        Phase lag of ``m`` behind ``n``, radians (``nan`` if not periodic).
    mean_n, mean_m : float
        Time averages over the last period (window).
    final_state : array, shape (4,)
        State at the end; a good start for a neighbouring parameter.
    periods : array
        The successive measured periods (for convergence checks).
    """

    periodic: bool
    period: float
    amplitude_n: float
    amplitude_m: float
    phase_lag: float
    mean_n: float
    mean_m: float
    final_state: NDArray[np.float64]
    periods: NDArray[np.float64]

    def to_dict(self) -> dict[str, object]:
        def num(x: float) -> float | None:
            return None if not np.isfinite(x) else float(x)

        return {
            "periodic": self.periodic,
            "period": num(self.period),
            "amplitude_n": num(self.amplitude_n),
            "amplitude_m": num(self.amplitude_m),
            "phase_lag": num(self.phase_lag),
            "mean_n": num(self.mean_n),
            "mean_m": num(self.mean_m),
        }


def _section_event(_t: float, y: NDArray[np.float64]) -> float:
    return y[0] - 0.5


_section_event.direction = 1.0  # type: ignore[attr-defined]


def measure_cycle(
    params: ModelParams,
    *,
    y0: ArrayLike | None = None,
    t_transient: float = 2000.0,
    n_periods: int = 6,
    t_max: float = 20000.0,
    period_rtol: float = 1e-3,
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> CycleMeasurement:
    """Integrate past a transient, then measure the attractor reached.

    Parameters
    ----------
    params : ModelParams
    y0 : array-like, shape (4,), optional
        Start (default the Fig. 1a state ``(1, 0, 0, 0)``).
    t_transient : float
        Time discarded before measuring.
    n_periods : int
        Section crossings to collect after the transient.
    t_max : float
        Give up collecting crossings after this much extra time (long periods).
    period_rtol : float
        Relative agreement of the last two periods required to call it periodic.
    """
    from scipy.integrate import solve_ivp

    y = check_state(y0)
    fun = lambda _t, x: rhs(x, params)  # noqa: E731
    jac = lambda _t, x: jacobian(x, params)  # noqa: E731
    if t_transient > 0:
        y = solve_ivp(fun, (0.0, t_transient), y, method="LSODA", jac=jac,
                      rtol=rtol, atol=atol).y[:, -1]
    crossings: list[float] = []
    states: list[NDArray[np.float64]] = []
    t0 = 0.0
    chunk = 500.0
    sol_all = []
    while len(crossings) < n_periods + 1 and t0 < t_max:
        try:
            sol = solve_ivp(fun, (t0, t0 + chunk), y, method="LSODA", jac=jac, rtol=rtol,
                            atol=atol, events=_section_event, dense_output=True)
            found = sol.t_events[0].tolist(), list(sol.y_events[0])
        except ValueError:
            # n at 1/2 to rounding (a trajectory settled on the symmetric state): the
            # event's sign is noise and the root finder gets no bracket; the chunk
            # again without the section (no crossing counted in it)
            sol = solve_ivp(fun, (t0, t0 + chunk), y, method="LSODA", jac=jac, rtol=rtol,
                            atol=atol, dense_output=True)
            found = [], []
        sol_all.append(sol)
        crossings.extend(found[0])
        states.extend(found[1])
        y = sol.y[:, -1]
        t0 += chunk
        if np.ptp(sol.y[0]) < AMPLITUDE_FLOOR and np.linalg.norm(rhs(y, params)) < 1e-9:
            break  # settled on a fixed point: no more crossings will come

    def evaluate(times: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.empty((4, times.size))
        for s in sol_all:
            sel = (times >= s.t[0]) & (times <= s.t[-1])
            if np.any(sel):
                out[:, sel] = s.sol(times[sel])
        return out

    times = np.asarray(crossings)
    periods = np.diff(times)
    periodic = periods.size >= 2 and abs(periods[-1] - periods[-2]) <= period_rtol * periods[-1]
    if periodic:
        T = float(periods[-1])
        grid = np.linspace(times[-2], times[-1], 1024, endpoint=False)
        x = evaluate(grid)
        amp_n = 0.5 * float(np.ptp(x[0]))
        periodic = amp_n > AMPLITUDE_FLOOR
    if periodic:
        amp_m = 0.5 * float(np.ptp(x[1]))
        phase = np.exp(-2j * np.pi * (grid - grid[0]) / T)
        lag = np.angle(np.sum(x[0] * phase)) - np.angle(np.sum(x[1] * phase))
        lag = float((lag + np.pi) % (2 * np.pi) - np.pi)
        if lag == -np.pi:
            lag = np.pi
        return CycleMeasurement(True, T, amp_n, amp_m, lag, float(x[0].mean()),
                                float(x[1].mean()), y, periods)
    last = sol_all[-1]
    window = np.linspace(last.t[0], last.t[-1], 512)
    x = last.sol(window)
    return CycleMeasurement(False, float("nan"), 0.5 * float(np.ptp(x[0])),
                            0.5 * float(np.ptp(x[1])), float("nan"), float(x[0].mean()),
                            float(x[1].mean()), y, periods)


def floquet_multipliers(
    params: ModelParams, y_on_cycle: ArrayLike, *, newton_steps: int = 8
) -> tuple[float, NDArray[np.complex128]]:
    """Period and Floquet multipliers of the cycle through (near) ``y_on_cycle``.

    The point is first put on the section ``n = 1/2`` and refined by Newton
    shooting on the Poincaré map (unknowns ``m, s_L, s_R``), with the monodromy
    matrix from the variational equations ``dM/dt = J(y) M`` (analytic
    Jacobian).  One multiplier is 1 (the flow direction); a stable cycle has the
    others inside the unit circle, and one tending to +1 as a parameter moves
    signals a saddle-node (fold) of cycles.

    Returns
    -------
    period : float
    multipliers : complex array, shape (4,), sorted by decreasing modulus
    """
    from scipy.integrate import solve_ivp

    def first_return(t: float, z: NDArray[np.float64]) -> float:
        return z[0] - 0.5 if t > 1.0 else 1.0

    first_return.direction = 1.0  # type: ignore[attr-defined]
    first_return.terminal = True  # type: ignore[attr-defined]

    def section(_t: float, z: NDArray[np.float64]) -> float:
        return z[0] - 0.5

    section.direction = 1.0  # type: ignore[attr-defined]
    section.terminal = True  # type: ignore[attr-defined]

    def variational(_t: float, z: NDArray[np.float64]) -> NDArray[np.float64]:
        x = z[:4]
        M = z[4:].reshape(4, 4)
        return np.concatenate([rhs(x, params), (jacobian(x, params) @ M).ravel()])

    x = solve_ivp(lambda _t, z: rhs(z, params), (0.0, 1e4), check_state(y_on_cycle),
                  events=section, method="LSODA", rtol=1e-11, atol=1e-13).y_events[0][0]
    T, M = float("nan"), np.eye(4)
    for _ in range(newton_steps):
        s = solve_ivp(variational, (0.0, 1e5), np.concatenate([x, np.eye(4).ravel()]),
                      events=first_return, method="LSODA", rtol=1e-11, atol=1e-13)
        T = float(s.t_events[0][0])
        z = s.y_events[0][0]
        end, M = z[:4], z[4:].reshape(4, 4)
        f_end = rhs(end, params)
        # Derivative of the Poincaré map: project the monodromy along the flow onto n = 1/2.
        P = (np.eye(4) - np.outer(f_end, np.eye(4)[0]) / f_end[0]) @ M
        dx = np.linalg.solve(P[1:, 1:] - np.eye(3), -(end[1:] - x[1:]))
        x = x.copy()
        x[1:] += dx
        if np.linalg.norm(dx) < 1e-11:
            break
    w = np.linalg.eigvals(M)
    return T, w[np.argsort(-np.abs(w))].astype(np.complex128)
