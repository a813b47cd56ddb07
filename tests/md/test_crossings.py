"""The crossing record: every passage of a disc's centre from one compartment to
another, at its exact time.

- replaying the record from the compartments at the start gives the sampled
  ``occupancy`` at every sample exactly (the paper's box on the thermal floor, and
  three compartments with a window on a vibrating floor);
- every recorded time is the time the centre is on the boundary: a second,
  identical run stopped just before and just after it finds the disc on either
  side (stopping changes no trajectory);
- a disc's crossings chain (each enters the compartment the next one leaves);
- the crossings pending at a stop are the rows the engine records later, bit for
  bit; a record that fills up is drained without changing anything;
- the run file holds the record, complete to its end (and a resumed run the
  uninterrupted one's, row order included: ``tests/md/test_box_layouts.py``,
  ``tests/lifecycle/test_kill_anywhere.py``, ``tests/lifecycle/test_seams.py``).

Shown to fail: with the crossing check dropped from the collision partner's
flight (``_fly`` of disc ``j`` replaced by a plain ``advance`` in
``md/engine.py``), the replay misses crossings and the first test fails at the
first sample after one (``mutation/mutants/crossings.toml``).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_box_layouts import window_config

from granular_clock.config import SimulationConfig, Species
from granular_clock.io.crossings import read_crossings
from granular_clock.md import simulation as simulation_module
from granular_clock.md.crossings import (
    compartment_counts,
    concat_records,
    replay_counts,
    replay_occupancy,
)
from granular_clock.md.geometry import compartment_of
from granular_clock.md.run import simulate
from granular_clock.md.simulation import Simulation


def paper_box(**changes) -> SimulationConfig:
    """A small paper-like box (half-height wall, thermal floor) that swaps discs
    often."""
    base = SimulationConfig(
        species=(Species("small", 150, 1.0), Species("big", 20, 4.0)), W=60.0, H=50.0,
        gamma=0.5, initial="random", duration=60.0, sample_interval=0.25, seed=7)
    return base.replace(**changes)


def _start_counts(config: SimulationConfig) -> np.ndarray:
    sim = Simulation(config)
    return compartment_counts(compartment_of(sim.snapshot()["x"], config), sim.species,
                              len(config.species), config.n_compartments)


def _run_with_stops(config: SimulationConfig, times: np.ndarray):
    sim = Simulation(config)
    occupancy, records = [], []
    for t in times:
        sim.advance(float(t))
        occupancy.append(sim.observe()["occupancy"])
        records.append(sim.take_crossings())
    return sim, np.array(occupancy), concat_records(*records, sim.pending_crossings())


@pytest.mark.parametrize("which", ["paper", "window"])
def test_replayed_crossings_give_the_sampled_occupancy_exactly(which):
    config = paper_box() if which == "paper" else window_config(sample_interval=0.25)
    result = simulate(config, handle_signals=False)
    record = result.crossings
    t = result.timeseries["t"]
    # enough traffic that a lost or doubled row would show
    assert len(record["t"]) > 50
    assert set(np.unique(record["from"])) == set(range(config.n_compartments))
    replayed = replay_occupancy(_start_counts(config), record, t)
    np.testing.assert_array_equal(replayed, result.timeseries["occupancy"])
    # counts never go negative on the way (no crossing out of an empty compartment)
    every = replay_counts(_start_counts(config), record, record["t"])
    assert every.min() >= 0


def test_each_recorded_time_has_the_centre_on_the_boundary():
    config = window_config(duration=20.0)
    result = simulate(config, handle_signals=False)
    record = result.crossings
    edges = np.asarray(config.boundaries)
    picks = np.unique(np.linspace(0, len(record["t"]) - 1, 25).astype(int))
    probe = Simulation(config)
    delta = 1e-7
    for k in picks:
        tc, disc = float(record["t"][k]), int(record["disc"][k])
        src, dst = int(record["from"][k]), int(record["to"][k])
        b = edges[min(src, dst)]
        probe.advance(tc - delta)
        before = probe.snapshot()
        probe.advance(tc + delta)
        after = probe.snapshot()
        assert compartment_of(before["x"][disc:disc + 1], config)[0] == src, k
        assert compartment_of(after["x"][disc:disc + 1], config)[0] == dst, k
        # the centre moves at |vx| <~ 10: within 1e-6 of the boundary around tc
        assert abs(before["x"][disc] - b) < 20 * delta * (1 + abs(before["vx"][disc]))


def test_a_discs_crossings_chain_from_compartment_to_neighbouring_compartment():
    config = window_config(duration=30.0)
    result = simulate(config, handle_signals=False)
    record = result.crossings
    start = compartment_of(Simulation(config).snapshot()["x"], config)
    assert np.all(np.abs(record["from"] - record["to"]) == 1)
    for disc in np.unique(record["disc"]):
        rows = np.flatnonzero(record["disc"] == disc)
        assert record["from"][rows[0]] == start[disc]
        np.testing.assert_array_equal(record["to"][rows[:-1]], record["from"][rows[1:]])
        assert np.all(np.diff(record["t"][rows]) > 0)


def test_pending_crossings_are_the_rows_recorded_later():
    config = paper_box(duration=1000.0)
    sim = Simulation(config)
    pending, recorded = [], []
    for k in range(1, 400):  # many stops: a crossing is pending only until the next event
        sim.advance(0.05 * k)
        recorded.append(sim.take_crossings())
        pending.append(sim.pending_crossings())
    sim.advance(25.0)
    everything = concat_records(*recorded, sim.take_crossings())
    waiting = concat_records(*pending)
    assert len(waiting["t"]) > 0
    for k in range(len(waiting["t"])):
        same = np.flatnonzero((everything["disc"] == waiting["disc"][k])
                              & (everything["t"] == waiting["t"][k]))
        assert same.size == 1, k
        assert everything["to"][same[0]] == waiting["to"][k]


def test_a_full_record_is_drained_and_the_run_goes_on_unchanged(monkeypatch):
    config = paper_box(duration=1000.0)
    times = np.arange(1.0, 12.0, 1.0)
    sim, occupancy, record = _run_with_stops(config, times)
    monkeypatch.setattr(simulation_module, "CROSSING_ROWS", 5)
    small, occupancy_small, record_small = _run_with_stops(config, times)
    assert small._xt.shape == (5,) and len(record["t"]) > 20
    for key, value in record.items():
        np.testing.assert_array_equal(record_small[key], value, err_msg=key)
    np.testing.assert_array_equal(occupancy_small, occupancy)
    np.testing.assert_array_equal(small.state["fdisc"], sim.state["fdisc"])


def test_the_run_file_holds_the_record(tmp_path):
    config = paper_box(duration=40.0, checkpoint_interval=0.05)
    result = simulate(config, out=tmp_path / "run.h5", handle_signals=False)
    in_memory = simulate(config, handle_signals=False)
    from_file = read_crossings(tmp_path / "run.h5")
    assert len(from_file["t"]) > 50
    for key, value in in_memory.crossings.items():
        np.testing.assert_array_equal(from_file[key], value, err_msg=key)
        np.testing.assert_array_equal(result.crossings[key], value, err_msg=key)
    written = read_crossings(tmp_path / "run.h5", pending=False)
    assert len(written["t"]) <= len(from_file["t"])


def test_a_file_ending_with_pending_crossings_has_them_in_its_record(tmp_path):
    """The run file's rows include the crossings made since each disc's last event
    (written at each commit, found from the state: ``pending_included``).  Find an
    end time with such crossings (they are rare: a few stops in a hundred), end a
    run there and read its file."""
    config = paper_box(duration=1000.0)
    sim = Simulation(config)
    end = None
    for k in range(1, 2000):
        sim.advance(0.05 * k)
        if len(sim.pending_crossings()["t"]):
            end = 0.05 * k
            break
    assert end is not None
    result = simulate(config.replace(duration=end), out=tmp_path / "run.h5",
                      handle_signals=False)
    written = read_crossings(tmp_path / "run.h5", pending=False)
    complete = read_crossings(tmp_path / "run.h5")
    for key, value in complete.items():
        np.testing.assert_array_equal(written[key], value, err_msg=key)
    in_memory = simulate(config.replace(duration=end), handle_signals=False)
    for key, value in in_memory.crossings.items():
        np.testing.assert_array_equal(complete[key], value, err_msg=key)
    final = replay_counts(_start_counts(config), complete, np.array([end]))[0]
    np.testing.assert_array_equal(final, compartment_counts(
        compartment_of(result.final["x"], config), result.final["species"], 2,
        config.n_compartments))
