# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Tutorial: the granular clock from start to end
#
# This page is a script in jupytext's percent format, `docs/tutorial.py`, run
# top to bottom: simulate the paper's box, watch the clock, analyse it, fit the
# escape rates and run the model fitted to them.  Run it as it is
# (`.venv/bin/python docs/tutorial.py`, after `make warmup`), or open it as a
# notebook with jupytext.  It writes its run files and figures into
# `runs/tutorial/` (the variable `GRANULAR_CLOCK_TUTORIAL_FIGURES` names another
# folder for the figures: this page's are in `docs/figures/`).
#
# Its length is the environment variable `GRANULAR_CLOCK_TUTORIAL_DURATION`
# (simulated time, default 20,000: about ten periods of the clock).  This page is
# the full-length run, written by `docs/render_tutorial.py`; `make test` runs the
# same script on a short run (`tests/test_tutorial.py`), whose numbers are poor
# but which goes through every step, and checks that every cell of the script
# is on this page word for word, so that the page cannot drift from the script.

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from granular_clock import (
    Observable,
    Periodic,
    Run,
    SimulationConfig,
    analyze,
    open_run,
    simulate,
)
from granular_clock.md.operations import Action

duration = float(os.environ.get("GRANULAR_CLOCK_TUTORIAL_DURATION", "20000"))
out = Path("runs/tutorial")
figures = Path(os.environ.get("GRANULAR_CLOCK_TUTORIAL_FIGURES", out))
out.mkdir(parents=True, exist_ok=True)
figures.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## Simulate the default box
#
# `SimulationConfig()` is the paper's system: 500 small discs and 100 big ones
# of diameter ratio 8 in a 200 x 185 box split by a wall with a window, on a
# thermal floor at `gamma = 0.58`, all small discs starting in the left
# compartment L.  Lengths are in small-disc diameters `sigma1`, times in
# `sqrt(sigma1/g)`.  A snapshot of the discs every fiftieth of the run is kept
# for the pictures.  `simulate` writes the run file as it goes (checkpoints,
# crash-safe) and returns what the file holds.

# %%
config = SimulationConfig(duration=duration, snapshot_interval=duration / 50, seed=1)
print(f"{config.species[0].count} + {config.species[1].count} discs, "
      f"box {config.W:g} x {config.H:g}, gamma = {config.gamma}, duration {duration:g}")
result = simulate(config, out=out / "run.h5", overwrite=True)
print(f"{result.collisions:,} collisions, t = {float(result.final['t']):g}")

# %% [markdown]
# ## Watch the clock
#
# The clock is the fraction of each species in compartment L, `n_left`, against
# time: the small discs fill one side, the big ones follow, and the small ones
# leave for the other side, again and again.  `result.plot()` draws it.

# %%
ax = result.plot()
ax.figure.savefig(figures / "tutorial_n_left.png", dpi=100)
plt.close(ax.figure)

# %% [markdown]
# The box itself, to scale, at the snapshot after the first tenth of the run
# where the small discs are the most to one side
# (`granular_clock.plots.snapshots.plot_snapshot`; `granular-clock animate` makes
# a film of every snapshot).

# %%
from granular_clock.plots.snapshots import n_left_of, plot_snapshot  # noqa: E402

snaps, species = result.snapshots, result.final["species"]
lopsided = [abs(n_left_of(x, species, config)[0] - 0.5) if t >= duration / 10 else -1.0
            for x, t in zip(snaps["x"], snaps["t"], strict=True)]
k = int(np.argmax(lopsided))
ax = plot_snapshot(snaps["x"][k], snaps["y"][k], result.final["diameter"], species, config,
                   time=float(snaps["t"][k]))
ax.figure.savefig(figures / "tutorial_snapshot.png", dpi=100)
plt.close(ax.figure)

# %% [markdown]
# ## Analyse it
#
# `open_run` reads a file back; `analyze` gives the regime (periodic,
# homogeneous, asymmetric, intermittent, or too short to classify), the period,
# the amplitudes and the phase lag between the species, after a transient it
# detects (`docs/analysis.md`).  The two species move in opposition (small
# discs leave L as big ones enter), so the delay of the big discs' answer is the
# lag of `1 - m` behind `n` (`antiphase_cycles`, a positive fraction of a
# cycle).  `granular-clock analyze runs/tutorial/run.h5` prints the same.

# %%
run = open_run(out / "run.h5")
summary = analyze(run)


def num(value, digits=3):
    """A number of the summary (``None`` where the analysis could not tell)."""
    return "-" if value is None else f"{value:.{digits}g}"


print("regime:", summary["regime"])
for name in summary["species_names"]:
    print(f"  {name} discs: mean {num(summary['mean'][name])}, period "
          f"{num(summary['period'][name], 4)}, amplitude "
          f"{num(summary['oscillation_amplitude'][name])}")
lag = summary["phase_lag"].get("big") or {}
print(f"phase lag of m behind n: {num(lag.get('cycles'))} cycles; of 1 - m behind n: "
      f"{num(lag.get('antiphase_cycles'))} cycles")

# %% [markdown]
# ## The time series as xarray, with units
#
# Every quantity is a number in the reduced units (`units = "1"`); its reduced
# unit is the attribute `reduced_units`, which `granular_clock.units.quantify`
# reads (pint-xarray, the `cf` extra).

# %%
ds = result.to_xarray()
print(ds["temperature"].attrs["reduced_units"])  # m*g*sigma1
try:
    from granular_clock.units import quantify

    print(quantify(ds)["temperature"].pint.units)
except ImportError:  # pint-xarray not installed
    pass

# %% [markdown]
# ## Fit the escape rates
#
# The run file records every crossing of the window.  The `fluxes` command's
# Python API (`granular_clock.analysis.flux_cli.measure`) pools the escapes by
# the compartment's fractions `(n, m)`, measures the escape rate per disc of
# each species, and fits the model's `A`, `R`, rate unit `k0`, segregation
# strength `beta` and relaxation `lam` by maximum likelihood, with bootstrap
# errors over time blocks (`docs/rates.md`); `granular-clock fluxes
# runs/tutorial/run.h5` prints the same.  The first tenth of the run is dropped
# as transient.

# %%
from granular_clock.analysis.flux_cli import format_fit, measure  # noqa: E402
from granular_clock.plots.fluxes import plot_rate_surfaces  # noqa: E402

rates = measure([str(out / "run.h5")], bootstrap=20)
fit, table, data = rates["fit"], rates["table"], rates["data"]
print(f"{data.escapes} escapes over {data.duration:.6g} time units")
print(format_fit(fit))
plot_rate_surfaces(table, fit, path=figures / "tutorial_rates.png")
plt.close("all")

# %% [markdown]
# ## Run the model
#
# First the paper's deterministic model (`granular_clock.model`) with the fitted
# `A`, `R` and `lam`: `measure_cycle` follows it from the paper's start to its
# attractor and says whether that is a cycle, and of what period (in model
# time; divided by `k0` it is simulation time).  `symmetric_threshold` is the
# largest `A` at which the model's symmetric state is unstable at the fitted `R`
# and `lam`: with the fitted `A` above it, the deterministic model settles on
# the symmetric state although the box oscillates (`docs/rates.md`, "Does the
# fitted model tick?").

# %%
from granular_clock.analysis.bridge import symmetric_threshold  # noqa: E402
from granular_clock.model import measure_cycle, simulate_model  # noqa: E402

params = fit.params()
cycle = measure_cycle(params)
print(f"model: A = {params.A:.3g}, R = {params.R:.3g}, lam = {params.lam:.3g}; "
      f"symmetric state unstable up to A = {symmetric_threshold(params.R, params.lam):.3g}")
print(f"model cycle: periodic = {cycle.periodic}"
      + (f", period {cycle.period / fit.k0:.4g} (simulation time)" if cycle.periodic else ""))
trajectory = simulate_model(params, duration * fit.k0, dt_sample=0.5)
print(f"model trajectory: {trajectory.t.size} samples, final n = {trajectory.y[-1, 0]:.3f}")

# %% [markdown]
# Then the stochastic candidates the `fluxes --compare` path tests
# (`docs/rates.md`, "The test of a model"): each rate law of
# `granular_clock.analysis.rate_laws` fitted to the same escapes, the simplest
# one within the held-out likelihood's error of the best selected, and run as
# the Markov process of the disc numbers (`granular_clock.model.markov`) with
# the run's disc numbers, length, sampling and measured segregation dynamics,
# from the paper's start.
# Its trajectory is analysed exactly as the simulation's.  With 500 and 100
# discs the number noise matters: it can sustain oscillations of a definite
# period where the deterministic model is at rest (`docs/rates.md`, "The
# stochastic fitted model", with the test of each candidate over eight
# `gamma`).  The figure puts the simulation and the two models side by side.

# %%
from granular_clock.analysis.rate_laws import fit_laws, held_out, select_law  # noqa: E402
from granular_clock.analysis.summary import analyze_signal  # noqa: E402
from granular_clock.model.markov import Segregation, markov_run  # noqa: E402

laws = fit_laws(data)
chosen = select_law(held_out(data))["chosen"]
rel = fit.relaxation
segregation = (Segregation(lam=rel["lam"], offset=rel["offset"], slope=rel["slope"])
               if all(np.isfinite(rel.get(k, np.nan)) for k in ("lam", "offset", "slope"))
               else None)
counts = (config.species[0].count, config.species[1].count)
markov = markov_run(laws[chosen], segregation, counts=counts, t_end=duration,
                    sample_interval=config.sample_interval, seed=1)
verdict = analyze_signal(markov["t"], markov["n_left"], species_names=["small", "big"],
                         counts=list(counts))
print(f"law selected: {chosen}; Markov model regime: {verdict['regime']}, period "
      f"{num(verdict['period']['small'], 4)} (small discs)")

fig, axes = plt.subplots(3, 1, figsize=(8, 8), constrained_layout=True)
result.plot(ax=axes[0])
axes[0].set_title("simulation")
axes[1].plot(markov["t"], markov["n_left"][:, 0], label="small discs")
axes[1].plot(markov["t"], markov["n_left"][:, 1], label="big discs")
axes[1].set_title(f"Markov model, law '{chosen}'")
axes[2].plot(trajectory.t / fit.k0, trajectory.y[:, 0], label="n (small)")
axes[2].plot(trajectory.t / fit.k0, trajectory.y[:, 1], label="m (big)")
axes[2].set_title("deterministic model, fitted A, R, lam")
for a in axes[1:]:
    a.axhline(0.5, color="0.6", lw=0.8, ls=":")
    a.set_xlim(0, duration)
    a.set_ylim(-0.02, 1.02)
    a.set_ylabel(r"fraction in L")
    a.legend(loc="upper right", frameon=False)
axes[2].set_xlabel(r"time $t$ [$\sqrt{\sigma_1/g}$]")
fig.savefig(figures / "tutorial_models.png", dpi=100)
plt.close(fig)

# %% [markdown]
# ## An observable and an action of one's own
#
# A `Run` is the simulation plus operations on triggers: here the kinetic
# energy sampled with the time series (written to the file like the built-in
# series, with its units) and a line printed every 25 time units.

# %%
job = Run(config.replace(duration=50.0, snapshot_interval=None), out=out / "energy.h5",
          overwrite=True)
job.add_observable(Observable("kinetic_energy",
                              lambda sim, observed: sim.energy()["kinetic"],
                              units="m g sigma1", description="total kinetic energy"))
job.add(Action(lambda run: print(f"t = {run.sim.time:g}"), Periodic(25.0)))
energy = job.run().to_xarray()["kinetic_energy"]
print(energy.attrs["long_name"], float(energy.mean()))

# %% [markdown]
# ## Exports
#
# Extended XYZ (ASE, OVITO) or GSD (gsd, freud, OVITO; the `gsd` extra), from
# Python or with `granular-clock export run.h5 --format xyz|gsd`.

# %%
from granular_clock import write_xyz  # noqa: E402

frames = write_xyz(run, out / "run.xyz")
print(f"{frames} frames written to {out / 'run.xyz'}")
