"""An observable added from Python keeps its units and description in
``RunResult.to_xarray()``, as in the run file."""

from __future__ import annotations

from granular_clock.config import SimulationConfig, Species
from granular_clock.md import operations, run, triggers
from granular_clock.md.operations import Observable
from granular_clock.md.run import Run


def test_top_level_names_are_the_modules_objects():
    from granular_clock import Observable, Periodic, Run

    assert Run is run.Run
    assert Observable is operations.Observable
    assert Periodic is triggers.Periodic


def test_to_xarray_keeps_a_python_observables_units(tmp_path):
    config = SimulationConfig(species=(Species("small", 30, 1.0), Species("big", 6, 2.0)),
                              W=20.0, H=20.0, duration=3.0, sample_interval=0.5)
    job = Run(config, handle_signals=False)
    job.add_observable(Observable("kinetic_energy",
                                  lambda sim, observed: sim.energy()["kinetic"],
                                  units="m g sigma1", description="total kinetic energy"))
    ds = job.run().to_xarray()
    energy = ds["kinetic_energy"]
    assert energy.attrs["long_name"] == "total kinetic energy"
    assert energy.attrs.get("reduced_units", energy.attrs.get("units")) == "m*g*sigma1"
