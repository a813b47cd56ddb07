"""Three species in the engine: configuration, per-species observables, hard core
and equipartition.

Everything else in the suite runs one or two species, so an engine or observable
that indexes species as "0 or 1" (a ``species == 1`` test, a mass table of two
entries, a reshape to ``[k, 2]``) would pass it.  Here three species of different
sizes *and* masses share the box:

- the configuration and the run file keep three named species;
- ``observe()`` agrees, species by species, with ``n_left``, temperature
  ``<m |v|^2>/2`` and mean heights computed here from the snapshot;
- the discs never overlap each other, the walls or the partition;
- with ``alpha = 1`` the thermal floor is a heat bath at ``T_G`` and the stationary
  state is canonical: every species has kinetic temperature ``T_G`` whatever its
  mass, and fills both halves equally (the same law as
  tests/md/test_elastic_equilibrium.py, now with a third, heaviest species).

System: 48 discs (d 1, m 1), 12 (d 1.5, m 2), 6 (d 2, m 4) in a 30 x 40 box,
partition height 10, ``T_G = 20`` (scale heights 20, 10, 5): dilute near the
floor (area fraction ~0.2), quickly relaxing.
"""

from __future__ import annotations

import numpy as np
import pytest
from md_helpers import mean_and_error

from granular_clock.config import SimulationConfig, Species
from granular_clock.io import open_timeseries, read_run
from granular_clock.md.run import simulate
from granular_clock.md.simulation import Simulation

SPECIES = (Species("small", 48, 1.0, 1.0), Species("medium", 12, 1.5, 2.0),
           Species("heavy", 6, 2.0, 4.0))
CONFIG = SimulationConfig(
    species=SPECIES, W=30.0, H=40.0, partition_height=10.0, g=1.0, gamma=0.5, alpha=1.0,
    floor="thermal", initial="random", seed=5, duration=1.0,
)
T_G = CONFIG.T_G  # 20


def observables_from_snapshot(sim: Simulation) -> dict[str, np.ndarray]:
    """n_left, temperature and mean heights per species, computed from positions."""
    snap = sim.snapshot()
    species, mass = sim.disc("species"), sim.disc("mass")
    left = snap["x"] < 0.5 * CONFIG.W
    out = {"n_left": [], "temperature": [], "mean_height": []}
    for s in range(len(SPECIES)):
        mine = species == s
        out["n_left"].append(left[mine].mean())
        v2 = snap["vx"][mine] ** 2 + snap["vy"][mine] ** 2
        out["temperature"].append(0.5 * np.mean(mass[mine] * v2))
        heights = [snap["y"][mine & left].mean() if np.any(mine & left) else np.nan,
                   snap["y"][mine & ~left].mean() if np.any(mine & ~left) else np.nan]
        out["mean_height"].append(heights)
    return {k: np.array(v) for k, v in out.items()}


@pytest.fixture(scope="module")
def equilibrium():
    sim = Simulation(CONFIG)
    counts = np.bincount(sim.disc("species"), minlength=3)
    assert counts.tolist() == [48, 12, 6]
    np.testing.assert_array_equal(
        sim.disc("mass"), np.repeat([1.0, 2.0, 4.0], [48, 12, 6])
    )
    # every disc meets the floor every ~10 time units: 100 is well relaxed
    t0 = 100.0
    sim.advance(t0)
    interval, n_samples = 2.0, 3000
    temperature, n_left, worst, mismatch = [], [], -np.inf, 0.0
    for k in range(1, n_samples + 1):
        sim.advance(t0 + k * interval)
        obs = sim.observe()
        temperature.append(obs["temperature"])
        n_left.append(obs["n_left"])
        if k % 100 == 0:
            worst = max(worst, *sim.geometry_violations().values())
            mine = observables_from_snapshot(sim)
            for key in mine:
                got = obs[key]
                assert got.shape == mine[key].shape, key
                mismatch = max(mismatch, float(np.nanmax(np.abs(got - mine[key]))))
    return {"temperature": np.array(temperature), "n_left": np.array(n_left),
            "worst": worst, "mismatch": mismatch, "sim": sim}


def test_three_species_observables_match_the_snapshot(equilibrium):
    # the same arithmetic in two places: equal to round-off
    assert equilibrium["mismatch"] < 1e-9
    assert equilibrium["temperature"].shape == (3000, 3)


def test_three_species_keep_the_hard_core(equilibrium):
    # event times are exact to round-off (~1e-13): anything above 1e-9 is a penetration
    assert equilibrium["worst"] < 1e-9
    counts = equilibrium["sim"].event_counts
    assert counts["pair"] > 10_000 and counts["floor"] > 1_000


@pytest.mark.parametrize("s", [0, 1, 2])
def test_every_one_of_three_species_reaches_the_floor_temperature(equilibrium, s):
    """3000 samples 2 time units apart, correlation time a few samples: several
    hundred independent samples; a species' instantaneous temperature fluctuates by
    ~T_G / sqrt(N_s) (exponential disc energies): standard errors ~0.5 % (small),
    ~1 % (medium), ~1.5 % (heavy) of T_G.  Block errors (20 blocks, checked to be
    >= 5 correlation times long) give the error; 4 sigma bounds the mean."""
    mean, err = mean_and_error(equilibrium["temperature"][:, s])
    assert abs(mean - T_G) < 4 * err, (mean, err)
    assert err < 0.025 * T_G  # power: a 10 % bias of one species would fail


@pytest.mark.parametrize("s", [0, 1, 2])
def test_every_one_of_three_species_fills_both_halves(equilibrium, s):
    mean, err = mean_and_error(equilibrium["n_left"][:, s])
    assert abs(mean - 0.5) < 4 * err, (mean, err)
    assert err < 0.03
    assert equilibrium["n_left"][:, s].std() > 0.02  # they do cross the partition


def test_three_species_run_file_and_toml_keep_all_three(tmp_path):
    path = tmp_path / "three.h5"
    config = CONFIG.replace(duration=20.0, sample_interval=2.0, alpha=0.9)
    result = simulate(config, out=path, handle_signals=False)
    assert result.timeseries["n_left"].shape == (11, 3)
    assert result.timeseries["mean_height"].shape == (11, 3, 2)
    ds = open_timeseries(path)
    assert list(ds["species"].values) == ["small", "medium", "heavy"]
    np.testing.assert_array_equal(ds["temperature"].values, result.timeseries["temperature"])
    saved = read_run(path)
    assert saved.config == config
    np.testing.assert_array_equal(np.bincount(saved.final["species"]), [48, 12, 6])
    np.testing.assert_array_equal(saved.final["mass"], np.repeat([1.0, 2.0, 4.0], [48, 12, 6]))
    toml = tmp_path / "three.toml"
    toml.write_text(config.to_toml())
    assert SimulationConfig.from_toml(toml) == config
