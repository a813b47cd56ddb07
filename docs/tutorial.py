# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # A first run, from Python
#
# A script in jupytext's percent format: run it as it is
# (`.venv/bin/python docs/tutorial.py`, about half a minute once the engine is
# compiled, `granular-clock warmup`), or open it as a notebook with jupytext.
# `make test` runs it (`tests/test_tutorial.py`).  It writes into
# `runs/tutorial/`.
#
# A small box (120 small discs and 24 big ones of size ratio 4 in a 60 x 50 box,
# lengths in small-disc diameters `sigma1`, times in `sqrt(sigma1/g)`) keeps
# the runs to a few seconds; the paper's system is `SimulationConfig()`'s
# default (500 + 100 discs, ratio 8, 200 x 185).

# %%
from pathlib import Path

import matplotlib.pyplot as plt

from granular_clock import (
    Observable,
    Periodic,
    Run,
    SimulationConfig,
    Species,
    analyze,
    open_run,
    simulate,
)
from granular_clock.md.operations import Action

out = Path("runs/tutorial")
out.mkdir(parents=True, exist_ok=True)
species = (Species("small", 120, 1.0), Species("big", 24, 4.0))
config = SimulationConfig(species=species, W=60.0, H=50.0, gamma=0.5, duration=100.0,
                          sample_interval=1.0, snapshot_interval=25.0, seed=3)

# %% [markdown]
# ## Simulate, read back, analyse
#
# `simulate` writes the run file as it goes (checkpoints, crash-safe) and returns
# what the file holds; `open_run` reads a file back; `analyze` gives the regime,
# amplitudes, period and phase lag (`docs/analysis.md`).  100 time units are far
# too short for a verdict on the clock (its period is some 2,000 at the paper's
# `gamma = 0.58`): the analysis says so.

# %%
result = simulate(config, out=out / "run.h5")
print(f"{result.collisions:,} collisions, t = {float(result.final['t']):g}")
run = open_run(out / "run.h5")
summary = analyze(run)
print("regime:", summary["regime"])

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
# ## A figure
#
# The package draws on whatever matplotlib backend is in use (it never switches
# it): inline in a notebook, a file here.

# %%
ax = result.plot()
ax.figure.savefig(out / "n_left.png", dpi=100)
plt.close(ax.figure)

# %% [markdown]
# ## An observable and an action of one's own
#
# A `Run` is the simulation plus operations on triggers: here the kinetic
# energy sampled with the time series (written to the file like the built-in
# series, with its units) and a line printed every 25 time units.

# %%
job = Run(config.replace(duration=50.0), out=out / "energy.h5")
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
