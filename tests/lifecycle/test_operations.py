"""Issue 11: operations on triggers.  A user adds an observable or an action from
Python without touching the engine; triggers fire exactly where they say; extra
operations never change the trajectory."""

import numpy as np
import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError
from granular_clock.io import read_run
from granular_clock.md.operations import Action, Observable
from granular_clock.md.run import Run, simulate
from granular_clock.md.triggers import EveryCall, EveryCollisions, Periodic, WallClock


def small(**changes) -> SimulationConfig:
    base = SimulationConfig(species=(Species("small", 120, 1.0), Species("big", 24, 4.0)),
                            W=60.0, H=50.0, gamma=0.5, duration=40.0, sample_interval=2.0,
                            seed=4)
    return base.replace(**changes)


def kinetic(sim, observed):
    return sim.energy()["kinetic"]


def test_a_user_observable_is_sampled_written_and_resumed(tmp_path):
    path = tmp_path / "run.h5"
    run = Run(small(duration=20.0), out=path)
    run.add_observable(Observable("kinetic", kinetic, units="m g sigma1"))
    run.add_observable(Observable("per_species_y", lambda sim, obs: obs["mean_height"][:, 0],
                                  dims=("species",)))
    result = run.run()
    assert result.timeseries["kinetic"].shape == (11,)
    assert result.timeseries["per_species_y"].shape == (11, 2)
    saved = read_run(path)
    np.testing.assert_array_equal(saved.timeseries["kinetic"], result.timeseries["kinetic"])
    np.testing.assert_array_equal(saved.timeseries["per_species_y"][:, 0],
                                  saved.timeseries["compartment_height"][:, 0, 0])
    # the kinetic energy at t = 0 is that of the initial state
    first = Run(small(duration=1.0))
    first.add_observable(Observable("kinetic", kinetic))
    assert first.run().timeseries["kinetic"][0] == saved.timeseries["kinetic"][0]
    # resumed with the observable: it goes on; resumed without it: NaN rows, same length
    again = Run(small(duration=30.0), out=path, resume=True)
    again.add_observable(Observable("kinetic", kinetic, units="m g sigma1"))
    again.add_observable(Observable("per_species_y",
                                    lambda sim, obs: obs["mean_height"][:, 0],
                                    dims=("species",)))
    again.run()
    assert np.all(np.isfinite(read_run(path).timeseries["kinetic"]))
    simulate(small(duration=40.0), out=path, resume=True)
    kin = read_run(path).timeseries["kinetic"]
    assert kin.shape == (21,) and np.all(np.isfinite(kin[:16])) and np.all(np.isnan(kin[16:]))


def test_collision_and_time_triggers_fire_exactly(tmp_path):
    seen_collisions, seen_times = [], []
    run = Run(small(duration=30.0), out=tmp_path / "run.h5")
    run.add(Action(lambda r: seen_collisions.append(r.sim.collisions), EveryCollisions(700)))
    run.add(Action(lambda r: seen_times.append(r.sim.time), Periodic(3.7, phase=1.0)))
    result = run.run()
    assert seen_collisions == list(range(700, result.collisions + 1, 700))
    assert len(seen_collisions) >= 3
    np.testing.assert_array_equal(seen_times, 1.0 + 3.7 * np.arange(len(seen_times)))
    assert seen_times[-1] <= 30.0 < seen_times[-1] + 3.7


def test_extra_operations_do_not_change_the_trajectory(tmp_path):
    plain = simulate(small(), out=tmp_path / "a.h5")
    run = Run(small(), out=tmp_path / "b.h5")
    run.add(Action(lambda r: r.sim.observe(), EveryCollisions(777)))
    run.add(Action(lambda r: None, Periodic(0.31)))
    run.add(Action(lambda r: r.checkpoint(), WallClock(0.0)))  # a commit at every call
    busy = run.run()
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(plain.final[key], busy.final[key])
    np.testing.assert_array_equal(plain.timeseries["n_left"], busy.timeseries["n_left"])
    assert plain.collisions == busy.collisions


def test_an_action_can_stop_the_run_and_record_a_change(tmp_path):
    path = tmp_path / "run.h5"

    def stop_at_ten(run):
        if run.sim.time >= 10.0:
            run.record_change({"what": "stop requested", "by": "test"})
            run.request_stop()

    calls = []
    run = Run(small(duration=1e6), out=path)
    run.add(Action(stop_at_ten, Periodic(1.0)))
    run.add(Action(lambda r: calls.append(r.sim.time), EveryCall()))
    result = run.run()
    assert result.stopped_by == "request"
    assert result.final["t"] == 10.0
    saved = read_run(path)
    assert saved.complete and saved.attrs["stopped_by"] == "request"
    change = [h for h in saved.attrs["history"] if h["action"] == "change"]
    assert change == [{"action": "change", "t": 10.0, "collisions": result.collisions,
                       "what": "stop requested", "by": "test"}]
    assert len(calls) >= 5


@pytest.mark.parametrize("bad, message", [
    (lambda: Periodic(0.0), "dt must be a finite number > 0"),
    (lambda: EveryCollisions(0), "k must be an integer >= 1"),
    (lambda: WallClock(-1.0), "must be a number >= 0"),
    (lambda: Action(42, Periodic(1.0)), "action must be callable"),
    (lambda: Action(print, 5.0), "trigger must be a Trigger"),
    (lambda: Observable("a/b", kinetic), "without '/'"),
])
def test_bad_operations_are_refused_with_a_clear_message(bad, message):
    with pytest.raises(UserInputError, match=message):
        bad()


def test_a_second_observable_of_the_same_name_is_refused():
    run = Run(small())
    with pytest.raises(UserInputError, match="already sampled"):
        run.add_observable(Observable("temperature", kinetic))
