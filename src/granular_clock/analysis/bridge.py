"""From the simulation to the model and back: each run's escape rates fitted
(`granular_clock.analysis.fluxes`, `granular_clock.analysis.rate_laws`),
the fitted models run -- the paper's law deterministically
(`granular_clock.model.cycles.measure_cycle`, `model_prediction`) and
every candidate law as the Markov process of the run's disc numbers
(`markov_prediction`) -- and their regime, period, phase lag and spectrum
set beside the run's own (`granular_clock.analysis.runs.analyze`,
`compare_run`; ``docs/rates.md``).

Units: the deterministic model's time is ``k0`` times the simulation's, so its
period in simulation time units is ``T_model / k0``; the Markov candidates run in
simulation time.  Phase lags are of the big discs behind the small ones, in
cycles in ``(-1/2, 1/2]``, for all.  The deterministic model's regime:
``periodic`` when integration finds a limit cycle, else ``asymmetric`` when its
fixed point reached has ``|n - 1/2|`` or ``|m - 1/2|`` above `ASYMMETRY`,
else ``homogeneous``; the Markov candidates' regimes are the classifier's, as for
the run.  ``A_threshold``: the largest ``A`` at which the model's symmetric state
is unstable at the fitted ``R`` and ``lam`` (the fitted ``A`` must lie below it
for the model to leave the homogeneous state).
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


#: The stochastic candidates: (rate law, segregation dynamics).  ``paper``: the
#: model's own ``s = beta sigma``; ``measured``: ``sigma = offset + slope s``.
MARKOV_CANDIDATES = {
    "markov-paper": ("shared", "paper"),
    "markov-shared": ("shared", "measured"),
    "markov-species": ("species", "measured"),
    "markov-surface": ("surface", "measured"),
}
#: Relative tolerance of the period in the test of a model (``docs/rates.md``).
PERIOD_TOLERANCE = 0.2


def _spectrum_summary(t: np.ndarray, x: np.ndarray, t_min: float | None) -> tuple[
        dict[str, Any], dict[str, np.ndarray]]:
    """Peak period, quality factor, height above background and the 95 % band at the
    peak of the spectrum of ``x`` from ``t_min`` on; and the arrays (for figures)."""
    from granular_clock.analysis.spectrum import Spectrum

    keep = t >= (t[0] if t_min is None else t_min)
    spectrum = Spectrum().compute(t[keep], x[keep])
    lower, upper = spectrum.confidence_band(0.95)
    f = spectrum.frequency
    peak = spectrum.peak_frequency
    band = [math.nan, math.nan]
    if math.isfinite(peak):
        i = int(np.argmin(np.abs(f - peak)))
        band = [float(lower[i]), float(upper[i])]
    summary = {"peak_period": spectrum.peak_period, "quality_factor": spectrum.quality_factor,
               "peak_to_background": spectrum.peak_to_background,
               "peak_power": spectrum.peak_power, "peak_band_95": band,
               "dof": spectrum.dof}
    return summary, {"frequency": f, "power": spectrum.power, "lower": lower, "upper": upper}


def _signal_summary(result: dict[str, Any], small: str, big: str) -> dict[str, Any]:
    lag = (result.get("phase_lag") or {}).get(big) or {}
    return {
        "regime": result.get("regime"),
        "period": (result.get("period") or {}).get(small),
        "amplitude_small": (result.get("oscillation_amplitude") or {}).get(small),
        "amplitude_big": (result.get("oscillation_amplitude") or {}).get(big),
        "phase_lag_cycles": lag.get("cycles"),
        "t_min": (result.get("stationary") or {}).get("t_min"),
    }


#: Lag of the sparse regression's drift, time units (``analysis/sparse_fit.py``).
SPARSE_WINDOW = 25.0


def _sparse(t: np.ndarray, n_left: np.ndarray, t_min: float | None) -> dict[str, Any]:
    """The sparse regression's cross-check of ``(n, m)``: its linear part's growth
    rate and period and the share of the drift explained (``r2``)."""
    from granular_clock.analysis.sparse_fit import sparse_dynamics
    from granular_clock.errors import UserInputError

    try:
        fit = sparse_dynamics(t, n_left, window=SPARSE_WINDOW, t_min=t_min)
    except UserInputError as exc:
        return {"why": str(exc)}
    return {key: fit[key] for key in ("growth_rate", "linear_period", "r2", "coefficients")}


def _agrees(simulation: dict[str, Any], model: dict[str, Any]) -> bool:
    """The test of a model: the run's regime, and where periodic its period within
    `PERIOD_TOLERANCE`."""
    if model.get("regime") != simulation.get("regime"):
        return False
    if simulation.get("regime") != "periodic":
        return True
    ps, pm = simulation.get("period"), model.get("period")
    return (ps is not None and pm is not None and math.isfinite(ps) and math.isfinite(pm)
            and abs(pm - ps) <= PERIOD_TOLERANCE * ps)


#: Realisations of each Markov candidate (``fluxes --compare --realisations``).
REALISATIONS = 5


def markov_prediction(law: Any, segregation: Any, *, counts: tuple[int, int],
                      t_end: float, sample_interval: float, start: tuple[int, int],
                      seed: int = 0, names: tuple[str, str] = ("small", "big"),
                      realisations: int = REALISATIONS
                      ) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``realisations`` realisations of the Markov process of ``law`` with the run's
    disc numbers, length, sampling and start (seeds ``seed``, ``seed + 1``, ...),
    each analysed as the run is, and the law's linear-noise spectrum at the
    symmetric state where that is stable (``granular_clock.model.markov``).

    The entry's ``regime`` is the commonest verdict of the realisations
    (``regimes``: how many gave each; a tie goes to the verdict reached first);
    ``period``, amplitudes and phase lag are the medians over the realisations
    of that verdict; ``spectrum`` holds the medians of each realisation's peak
    period, quality factor and height above background, and the arrays the mean
    spectrum with its 95 % band (``realisations`` times the degrees of freedom
    of one); ``sparse`` the sparse regression of the first realisation
    (`sparse_fit`)."""
    from collections import Counter

    from scipy.stats import chi2

    from granular_clock.analysis.summary import analyze_signal
    from granular_clock.model.markov import lna_spectrum, markov_run

    entries, spectra, powers = [], [], []
    sparse: dict[str, Any] = {}
    arrays: dict[str, np.ndarray] = {}
    escapes = 0
    for k in range(int(realisations)):
        out = markov_run(law, segregation, counts=counts, t_end=t_end,
                         sample_interval=sample_interval, start=start, seed=seed + k,
                         record=False)
        result = analyze_signal(out["t"], out["n_left"], species_names=list(names),
                                counts=list(counts))
        entry = _signal_summary(result, names[0], names[1])
        spectrum, arr = _spectrum_summary(out["t"], out["n_left"][:, 0], entry["t_min"])
        if k == 0:
            sparse = _sparse(out["t"], out["n_left"], entry["t_min"])
        entries.append(entry)
        spectra.append(spectrum)
        if not arrays or arr["frequency"].size == arrays["frequency"].size:
            arrays.setdefault("frequency", arr["frequency"])
            powers.append(arr["power"])
        escapes += out["escapes"]
    verdicts = Counter(e["regime"] for e in entries)
    regime = max(verdicts, key=lambda v: (verdicts[v], -[e["regime"] for e in entries
                                                         ].index(v)))
    same = [e for e in entries if e["regime"] == regime]

    def median(values: list[Any]) -> float:
        x = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        return float(np.median(x)) if x else math.nan

    entry = {key: median([e[key] for e in same])
             for key in ("period", "amplitude_small", "amplitude_big", "phase_lag_cycles")}
    entry.update(regime=regime, regimes=dict(verdicts), realisations=int(realisations),
                 periods=[e["period"] for e in entries], escapes=escapes,
                 sparse=sparse)
    entry["spectrum"] = {key: median([sp[key] for sp in spectra])
                         for key in ("peak_period", "quality_factor", "peak_to_background")}
    mean_power = np.mean(powers, axis=0)
    nu = float(np.sum([sp["dof"] for sp in spectra[:len(powers)]]))
    arrays["power"] = mean_power
    arrays["lower"] = nu * mean_power / chi2.ppf(0.975, nu)
    arrays["upper"] = nu * mean_power / chi2.ppf(0.025, nu)
    if getattr(law, "name", "") == "surface":
        entry["lna"] = {"applies": False,
                        "why": "a piecewise-constant surface has no derivative at the "
                               "symmetric state (a cell edge)"}
    else:
        lna = lna_spectrum(law, segregation, counts, arrays["frequency"],
                           sample_interval=sample_interval)
        eig = lna["eigenvalues"]
        lead = eig[int(np.argmax(eig.real))]
        entry["lna"] = {"applies": lna["stable"],
                        "leading_eigenvalue": [float(lead.real), float(abs(lead.imag))],
                        "peak_period": lna["peak_period"][0],
                        "quality_factor": lna["quality_factor"][0],
                        "variance_small": None if lna["variance"] is None
                        else lna["variance"][0]}
        if lna["stable"]:
            arrays["lna"] = lna["power"][0]
    return entry, arrays


def compare_run(path: str | Path, *, t_min: float | None = None, bootstrap: int = 50,
                blocks: int = 10, seed: int = 0, spectra: bool = False,
                realisations: int = REALISATIONS) -> dict[str, Any]:
    """One run: its fit, the candidate models fitted to its crossings and each one's
    prediction beside the simulation's own regime, period, phase lag and spectrum
    (a JSON-able dict; ``docs/rates.md``, "The test of a model").

    ``model`` is the recommended candidate (``kind``: its name): the Markov process
    of the law the held-out likelihood selects
    (`select_law`) with the measured
    segregation dynamics; ``models`` the other candidates (``ode-paper``: the
    deterministic model with the paper's law, as before; ``markov-*``:
    `MARKOV_CANDIDATES`).  With ``spectra`` the spectra's arrays are kept
    under ``_spectra`` (not JSON: for figures)."""
    from granular_clock.analysis.flux_cli import measure_runs
    from granular_clock.analysis.fluxes import load_run
    from granular_clock.analysis.rate_laws import fit_laws, held_out, select_law
    from granular_clock.analysis.runs import analyze
    from granular_clock.model.markov import Segregation

    run, crossings = load_run(path)  # (the file read once for both)
    out = measure_runs([(str(path), run, crossings)], t_min=t_min, bootstrap=bootstrap,
                       blocks=blocks, seed=seed)
    fit, data = out["fit"], out["data"]
    sim = analyze(run, t_min=t_min)
    names = run.species_names
    small, big = names[0], names[1]
    simulation = _signal_summary(sim, small, big)
    ts = run.timeseries
    t = np.asarray(ts["t"], dtype=np.float64)
    sim_spectrum, sim_arrays = _spectrum_summary(t, np.asarray(ts["n_left"])[:, 0],
                                                 simulation["t_min"])
    simulation["spectrum"] = sim_spectrum
    simulation["sparse"] = _sparse(t, np.asarray(ts["n_left"]), simulation["t_min"])
    laws = fit_laws(data)
    heldout = held_out(data)
    selection = select_law(heldout)
    rel = fit.relaxation or {}
    measured = (Segregation(lam=float(rel["lam"]), offset=float(rel["offset"]),
                            slope=float(rel["slope"]))
                if all(math.isfinite(float(rel.get(k, math.nan)))
                       for k in ("lam", "offset", "slope")) else None)
    shared = laws["shared"]
    paper = (Segregation(lam=fit.lam_sim, offset=0.0, slope=1.0 / shared.beta)
             if math.isfinite(fit.lam_sim) and shared.beta != 0 else None)
    counts = (int(data.totals[0]), int(data.totals[1]))
    occ0 = np.asarray(ts["occupancy"])[0]
    start = (int(round(occ0[0, 0] * counts[0])), int(round(occ0[1, 0] * counts[1])))
    length = float(t[-1] - t[0])
    step = float(t[1] - t[0])
    models: dict[str, dict[str, Any]] = {}
    arrays: dict[str, Any] = {"simulation": sim_arrays}
    for kind, (law_name, seg_name) in MARKOV_CANDIDATES.items():
        seg = paper if seg_name == "paper" else measured
        entry, spec = markov_prediction(laws[law_name], seg, counts=counts, t_end=length,
                                        sample_interval=step, start=start, seed=seed,
                                        names=(small, big), realisations=realisations)
        entry.update(kind=kind, law=laws[law_name].to_dict(),
                     segregation=None if seg is None else seg.to_dict(),
                     heldout_loglik=heldout["total"][law_name],
                     heldout_per_escape=heldout["per_escape"][law_name])
        entry["agrees"] = _agrees(simulation, entry)
        models[kind] = entry
        arrays[kind] = spec
    try:
        ode = model_prediction(fit)
    except Exception as exc:  # noqa: BLE001 - a failed integration is a result here
        ode = {"regime": f"failed: {exc}"}
    ode.update(kind="ode-paper", heldout_loglik=heldout["total"]["shared"],
               heldout_per_escape=heldout["per_escape"]["shared"])
    ode["agrees"] = _agrees(simulation, ode)
    models["ode-paper"] = ode
    recommended = f"markov-{selection['chosen']}"
    model = models.pop(recommended)
    row = {"path": str(path), "gamma": run.config.gamma, "fit": fit.to_dict(),
           "simulation": _clean_tree(simulation), "model": _clean_tree(model),
           "models": _clean_tree(models),
           "selection": _clean_tree({**selection, "heldout": {
               k: heldout[k] for k in ("blocks", "escapes", "total", "per_escape")}})}
    if spectra:
        row["_spectra"] = arrays
    return row


def _clean_tree(value: Any) -> Any:
    """NaN and infinities as ``None``, numpy numbers as Python ones, through dicts and
    lists."""
    if isinstance(value, dict):
        return {k: _clean_tree(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean_tree(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    return _clean(value)


def _ode(row: dict[str, Any]) -> dict[str, Any]:
    """The deterministic paper model's entry of a row (recommended or not)."""
    if row["model"].get("kind") == "ode-paper":
        return row["model"]
    return row.get("models", {}).get("ode-paper", {})


def _candidates(row: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Every candidate of a row, the recommended one included, by kind."""
    out = dict(row.get("models", {}))
    out[row["model"].get("kind", "model")] = row["model"]
    return out


def comparison_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a text table (one line a run): the simulation, the
    recommended model and the regime/period of every candidate."""
    import pandas as pd

    def num(v: Any, digits: int = 3) -> str:
        return "-" if v is None else f"{v:.{digits}g}"

    rows = sorted(rows, key=lambda r: r["gamma"])
    kinds = sorted({k for r in rows for k in _candidates(r)})
    lines = []
    for r in rows:
        line = {
            "gamma": f"{r['gamma']:g}",
            "regime sim": r["simulation"]["regime"],
            "period sim": num(r["simulation"]["period"], 4),
            "model": r["model"].get("kind", "-"),
            "regime model": r["model"].get("regime"),
            "period model": num(r["model"].get("period"), 4),
            "agrees": "yes" if r["model"].get("agrees") else "no",
            "A threshold": num(_ode(r).get("A_threshold")),
        }
        candidates = _candidates(r)
        for kind in kinds:
            c = candidates.get(kind, {})
            regime = str(c.get("regime", "-"))
            short = {"periodic": "P", "homogeneous": "H", "asymmetric": "A",
                     "intermittent": "I", "too short to classify": "S"}.get(regime, regime)
            line[kind] = f"{short} {num(c.get('period'), 4)}" if short == "P" else short
        lines.append(line)
    return (pd.DataFrame(lines).to_string(index=False)
            + "\n(P periodic, H homogeneous, A asymmetric, I intermittent, S too short; "
            "'agrees': the regime, and a period within "
            f"{PERIOD_TOLERANCE:.0%} where periodic)")


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}_{k}" if prefix else str(k), v, out)
    elif not isinstance(value, list | tuple):
        out[prefix] = value


def write_comparison(rows: list[dict[str, Any]], out: str | Path) -> None:
    """``model_from_rates.json`` (every row in full) and ``model_from_rates.csv`` (the
    numbers of each row, one column each; the surfaces' values only in the JSON)
    into the folder ``out``."""
    import json

    import pandas as pd

    out = Path(out)
    rows = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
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
            _flatten(part, {k: v for k, v in r[part].items() if k != "law"}, row)
        for kind, entry in r.get("models", {}).items():
            _flatten(kind, {k: v for k, v in entry.items() if k != "law"}, row)
        _flatten("selection", r.get("selection", {}), row)
        flat.append(row)
    pd.DataFrame(flat).to_csv(out / "model_from_rates.csv", index=False)


def plot_comparison(rows: list[dict[str, Any]], path: str | Path | None = None):
    """Fitted ``A``, ``R``, ``lam`` against ``gamma`` (bootstrap error bars), and the
    period and phase lag of the simulation beside every candidate model's.  A
    candidate with no cycle at any ``gamma`` (homogeneous everywhere: no period, no lag)
    gets no line and no legend entry; the panel's title names them."""
    import matplotlib.pyplot as plt

    from granular_clock.plots.style import PERIOD

    rows = sorted(rows, key=lambda r: r["gamma"])
    g = np.array([r["gamma"] for r in rows])

    def col(part: str, key: str) -> np.ndarray:
        return np.array([np.nan if r[part].get(key) is None else r[part][key] for r in rows],
                        dtype=float)

    def candidate(kind: str, key: str) -> np.ndarray:
        values = [_candidates(r).get(kind, {}).get(key) for r in rows]
        return np.array([np.nan if v is None else v for v in values], dtype=float)

    def err(key: str) -> np.ndarray:
        return np.array([np.nan if r["fit"]["errors"].get(key) is None
                         else r["fit"]["errors"][key] for r in rows], dtype=float)

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6), constrained_layout=True)
    for ax, key, label in ((axes[0], "A", "A"), (axes[0], "R", "R"), (axes[1], "lam", "lam")):
        ax.errorbar(g, col("fit", key), yerr=err(key), fmt="o-", ms=4, capsize=2, label=label)
    threshold = candidate("ode-paper", "A_threshold")
    if np.any(np.isfinite(threshold)):  # no legend entry for a line with nothing drawn
        axes[0].plot(g, threshold, "k:", label="model's instability threshold A")
    axes[0].set_title("fitted A and R (paper's law)")
    axes[0].legend(frameon=False, fontsize=8, loc="upper right")
    axes[0].set_ylim(bottom=0)
    axes[1].set_title("fitted lam (model time)")
    kinds = sorted({k for r in rows for k in _candidates(r)})
    for ax, key, title in ((axes[2], "period", "period (simulation time)"),
                           (axes[3], "phase_lag_cycles", "phase lag of the big discs (cycles)")):
        ax.plot(g, col("simulation", key), "ko-", lw=2, label="simulation")
        empty = []
        for kind in kinds:
            values = candidate(kind, key)
            if np.any(np.isfinite(values)):
                ax.plot(g, values, "s--", ms=4, label=kind)
            else:  # no legend entry for a line with nothing drawn: say it in the title
                empty.append(kind)
        if empty:
            title += "\nno cycle at any gamma: " + ", ".join(empty)
        ax.set_title(title)
        ax.legend(frameon=False, fontsize=7)
    axes[2].fill_between(g, col("simulation", "period") * (1 - PERIOD_TOLERANCE),
                         col("simulation", "period") * (1 + PERIOD_TOLERANCE), color="0.85")
    axes[2].set_ylabel(PERIOD)
    for ax in axes:
        ax.set_xlabel(r"$\gamma$")
    escapes = [r["fit"]["escapes"] for r in rows]
    fig.suptitle(f"{len(rows)} runs, one a gamma; {min(escapes)}-{max(escapes)} escapes a run; "
                 "error bars: bootstrap over time blocks; grey: the simulation's period "
                 f"+-{PERIOD_TOLERANCE:.0%}", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_spectra(rows: list[dict[str, Any]], path: str | Path | None = None):
    """One panel a run: the spectrum of ``n`` (small discs in L) of the simulation with
    its 95 % band, of each Markov candidate, and the recommended law's linear-noise
    spectrum where the symmetric state is stable (rows made with ``spectra=True``)."""
    import matplotlib.pyplot as plt

    rows = sorted([r for r in rows if "_spectra" in r], key=lambda r: r["gamma"])
    cols = min(4, max(len(rows), 1))
    lines = max(1, -(-len(rows) // cols))
    fig, axes = plt.subplots(lines, cols, figsize=(4 * cols, 3.2 * lines), squeeze=False,
                             constrained_layout=True)
    for ax in axes.ravel()[len(rows):]:
        ax.set_visible(False)
    for ax, r in zip(axes.ravel(), rows, strict=False):
        spec = r["_spectra"]
        sim = spec["simulation"]
        ok = sim["frequency"] > 0
        ax.fill_between(sim["frequency"][ok], sim["lower"][ok], sim["upper"][ok],
                        color="0.8", label="simulation, 95 % band")
        ax.plot(sim["frequency"][ok], sim["power"][ok], "k", lw=1.5, label="simulation")
        for kind, arr in spec.items():
            if kind == "simulation":
                continue
            f = arr["frequency"] > 0
            style = "-" if kind == r["model"].get("kind") else "--"
            ax.plot(arr["frequency"][f], arr["power"][f], style, lw=1, label=kind)
            if kind == r["model"].get("kind") and "lna" in arr:
                ax.plot(arr["frequency"][f], arr["lna"][f], ":", lw=1.5,
                        label=f"{kind}, linear noise")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(1e-5, 0.02)
        ax.set_title(f"gamma = {r['gamma']:g}: {r['simulation']['regime']}", fontsize=9)
        ax.set_xlabel("frequency (per time unit)")
    if rows:
        axes[0, 0].set_ylabel("power of n")
        axes[0, 0].legend(frameon=False, fontsize=6)
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
