"""From the simulation to the model and back: each run's escape rates fitted
([`granular_clock.analysis.fluxes`][granular_clock.analysis.fluxes]), the fitted model's attractor
measured ([`granular_clock.model.cycles.measure_cycle`][granular_clock.model.cycles.measure_cycle]),
and its regime, period and phase lag set beside the run's own
([`granular_clock.analysis.runs.analyze`][granular_clock.analysis.runs.analyze]).

Units: the model's time is ``k0`` times the simulation's, so its period in
simulation time units is ``T_model / k0``.  Phase lags are of the big discs
behind the small ones, in cycles in ``(-1/2, 1/2]``, for both.  The model's
regime: ``periodic`` when integration finds a limit cycle, else ``asymmetric``
when its fixed point reached has ``|n - 1/2|`` or ``|m - 1/2|`` above
``ASYMMETRY``, else ``homogeneous``. ``A_threshold``: the largest ``A`` at which the model's
symmetric state is unstable at the fitted ``R`` and ``lam`` (the fitted ``A`` must lie below it for
the model to leave the homogeneous state).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

#: Distance of a fixed point's ``n`` or ``m`` from 1/2 that makes it asymmetric.
ASYMMETRY = 0.05


def symmetric_threshold(R: float, lam: float, A_max: float = 20.0) -> float:
    """The largest ``A`` at which the model's symmetric state is unstable (its
    eigenvalue of largest real part crosses zero there: a Hopf point or the
    pitchfork), at ``R``, ``lam``; ``nan`` if it is stable on ``(0.1, A_max)``.
    A scan in ``log A`` and a bisection to 1e-8."""
    from granular_clock.model.equations import SYMMETRIC_STATE, ModelParams
    from granular_clock.model.fixed_points import classify_fixed_point

    def growth(A: float) -> float:
        fp = classify_fixed_point(SYMMETRIC_STATE, ModelParams(A=A, R=max(R, 0.0), lam=lam))
        return float(np.max(np.real(fp.eigenvalues)))

    grid = np.geomspace(0.1, A_max, 120)
    unstable = [A for A in grid if growth(float(A)) > 0]
    if not unstable:
        return math.nan
    lo = float(max(unstable))
    above = grid[grid > lo]
    if not above.size:
        return lo
    hi = float(above[0])
    while hi - lo > 1e-8 * hi:
        mid = 0.5 * (lo + hi)
        if growth(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def model_prediction(fit: Any, *, t_transient: float = 3000.0,
                     t_max: float = 40000.0) -> dict[str, Any]:
    """The attractor of the model with the fitted ``A``, ``R``, ``lam`` reached from
    the paper's start (all small discs left): regime, period (model and
    simulation time), half peak-to-peak amplitudes of ``n`` and ``m``, phase lag."""
    from granular_clock.model.cycles import measure_cycle

    params = fit.params()
    cycle = measure_cycle(params, t_transient=t_transient, t_max=t_max)
    if cycle.periodic:
        regime = "periodic"
    elif max(abs(cycle.mean_n - 0.5), abs(cycle.mean_m - 0.5)) > ASYMMETRY:
        regime = "asymmetric"
    else:
        regime = "homogeneous"
    lag = cycle.phase_lag / (2 * math.pi) if cycle.periodic else math.nan
    return {
        "A": params.A, "R": params.R, "lam": params.lam,
        "A_threshold": symmetric_threshold(params.R, params.lam),
        "regime": regime,
        "period_model": cycle.period,
        "period": cycle.period / fit.k0 if cycle.periodic else math.nan,
        "amplitude_small": cycle.amplitude_n if cycle.periodic else math.nan,
        "amplitude_big": cycle.amplitude_m if cycle.periodic else math.nan,
        "phase_lag_cycles": lag,
        "mean_small": cycle.mean_n, "mean_big": cycle.mean_m,
    }


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def compare_run(path: str | Path, *, t_min: float | None = None, bootstrap: int = 50,
                blocks: int = 10, seed: int = 0) -> dict[str, Any]:
    """One run: its fit, the fitted model's prediction and the simulation's own
    regime, period and phase lag (a JSON-able dict)."""
    from granular_clock.analysis.flux_cli import measure_runs
    from granular_clock.analysis.fluxes import load_run
    from granular_clock.analysis.runs import analyze

    run, crossings = load_run(path)  # (the file read once for both)
    out = measure_runs([(str(path), run, crossings)], t_min=t_min, bootstrap=bootstrap,
                       blocks=blocks, seed=seed)
    fit = out["fit"]
    sim = analyze(run, t_min=t_min)
    names = run.species_names
    small, big = names[0], names[1]
    lag = (sim.get("phase_lag") or {}).get(big) or {}
    simulation = {
        "regime": sim.get("regime"),
        "period": (sim.get("period") or {}).get(small),
        "amplitude_small": (sim.get("oscillation_amplitude") or {}).get(small),
        "amplitude_big": (sim.get("oscillation_amplitude") or {}).get(big),
        "phase_lag_cycles": lag.get("cycles"),
    }
    try:
        model = model_prediction(fit)
    except Exception as exc:  # noqa: BLE001 - a failed integration is a result here
        model = {"regime": f"failed: {exc}"}
    return {"path": str(path), "gamma": run.config.gamma, "fit": fit.to_dict(),
            "simulation": {k: _clean(v) for k, v in simulation.items()},
            "model": {k: _clean(v) for k, v in model.items()}}


def comparison_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a text table (one line a run)."""
    import pandas as pd

    def num(v: Any, digits: int = 3) -> str:
        return "-" if v is None else f"{v:.{digits}g}"

    rows = sorted(rows, key=lambda r: r["gamma"])
    table = pd.DataFrame([{
        "gamma": f"{r['gamma']:g}",
        "A": f"{num(r['fit']['A'])}+-{num(r['fit']['errors']['A'], 2)}",
        "R": f"{num(r['fit']['R'])}+-{num(r['fit']['errors']['R'], 2)}",
        "lam": num(r["fit"]["lam"]),
        "k0": num(r["fit"]["k0"]),
        "regime sim": r["simulation"]["regime"],
        "regime model": r["model"].get("regime"),
        "A threshold": num(r["model"].get("A_threshold")),
        "period sim": num(r["simulation"]["period"], 4),
        "period model": num(r["model"].get("period"), 4),
        "lag sim": num(r["simulation"]["phase_lag_cycles"], 2),
        "lag model": num(r["model"].get("phase_lag_cycles"), 2),
    } for r in rows])
    return table.to_string(index=False)


def write_comparison(rows: list[dict[str, Any]], out: str | Path) -> None:
    """``model_from_rates.json`` (every row in full) and ``model_from_rates.csv`` (the
    table's numbers) into the folder ``out``."""
    import json

    import pandas as pd

    out = Path(out)
    (out / "model_from_rates.json").write_text(json.dumps(rows, indent=1, sort_keys=True,
                                                          default=lambda v: None) + "\n")
    flat = []
    for r in rows:
        row: dict[str, Any] = {"path": r["path"], "gamma": r["gamma"]}
        for key in ("A", "R", "k0", "beta", "lam"):
            row[key] = r["fit"][key]
            row[f"{key}_error"] = r["fit"]["errors"].get(key)
        row["escapes"] = r["fit"]["escapes"]
        for part in ("simulation", "model"):
            for key, value in r[part].items():
                row[f"{part}_{key}"] = value
        flat.append(row)
    pd.DataFrame(flat).to_csv(out / "model_from_rates.csv", index=False)


def plot_comparison(rows: list[dict[str, Any]], path: str | Path | None = None):
    """Fitted ``A``, ``R``, ``lam`` against ``gamma`` (bootstrap error bars), and the
    period and phase lag of the simulation beside the fitted model's.  Where the fitted
    model has no cycle at any ``gamma`` (homogeneous everywhere: no period, no lag) it
    gets no line and no legend entry; the panel's title says so."""
    import matplotlib.pyplot as plt

    from granular_clock.plots.style import PERIOD

    rows = sorted(rows, key=lambda r: r["gamma"])
    g = np.array([r["gamma"] for r in rows])

    def col(part: str, key: str) -> np.ndarray:
        return np.array([np.nan if r[part].get(key) is None else r[part][key] for r in rows],
                        dtype=float)

    def err(key: str) -> np.ndarray:
        return np.array([np.nan if r["fit"]["errors"].get(key) is None
                         else r["fit"]["errors"][key] for r in rows], dtype=float)

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6), constrained_layout=True)
    for ax, key, label in ((axes[0], "A", "A"), (axes[0], "R", "R"), (axes[1], "lam", "lam")):
        ax.errorbar(g, col("fit", key), yerr=err(key), fmt="o-", ms=4, capsize=2, label=label)
    axes[0].plot(g, col("model", "A_threshold"), "k:",
                 label="model's instability threshold A")
    axes[0].set_title("fitted A and R")
    axes[0].legend(frameon=False, fontsize=8, loc="upper right")
    axes[0].set_ylim(bottom=0)
    axes[1].set_title("fitted lam (model time)")
    for ax, key, title in ((axes[2], "period", "period (simulation time)"),
                           (axes[3], "phase_lag_cycles", "phase lag of the big discs (cycles)")):
        ax.plot(g, col("simulation", key), "o-", label="simulation")
        model = col("model", key)
        if np.any(np.isfinite(model)):
            ax.plot(g, model, "s--", label="fitted model")
        else:  # no legend entry for a line with nothing drawn: say it in the title
            title += "\nfitted model: no cycle at any gamma"
        ax.set_title(title)
        ax.legend(frameon=False)
    axes[2].set_ylabel(PERIOD)
    for ax in axes:
        ax.set_xlabel(r"$\gamma$")
    escapes = [r["fit"]["escapes"] for r in rows]
    fig.suptitle(f"{len(rows)} runs, one a gamma; {min(escapes)}-{max(escapes)} escapes a run; "
                 "error bars: bootstrap over time blocks", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
