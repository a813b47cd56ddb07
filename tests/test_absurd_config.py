"""Values that would leave a run unable to advance, or overflow, are refused by the
configuration itself (so TOML files, flags and the Python API all get the same one
line), before any disc is placed.  See docs/input.md."""

import argparse

import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError
from granular_clock.md.commands import add_config_arguments, config_from_args

INT64_MAX = 2**63 - 1
VIBRATING = {"floor": "vibrating", "floor_amplitude": 1.0, "floor_frequency": 1.0}


@pytest.mark.parametrize(
    ("changes", "fragment"),
    [
        ({"gamma": 1e308}, "floor temperature"),
        ({"g": 1e308}, "g * H"),
        ({"initial_velocity_temperature": 1e308}, "initial_velocity_temperature"),
        ({"gamma": 1e290}, "flight"),
        ({"g": 1e290}, "flight"),
        ({"duration": 1e300, "gamma": 1e12}, "flight"),
        # a floor so cold that a disc it sends off lands within the clock's step
        # (the run stopped at t = 0.17 and spun there)
        ({"gamma": 1e-100, "duration": 5.0}, "lands again"),
        ({"gamma": 1e-320}, "lands again"),
        ({"W": 1e308}, "W = 1e+308"),
        ({"H": 1e308}, "H = 1e+308"),
        ({"W": 1e7}, "float resolution"),
        ({"H": 2.0**23}, "H must be below 8388608"),
        ({"sample_interval": 1e-12}, "sample_interval"),
        ({"snapshot_interval": 1e-13}, "snapshot_interval"),
        ({"cell_size": 1e-320}, "cell_size"),
        ({"collisions": 2**64}, "collisions"),
        ({"collisions": INT64_MAX + 1}, "collisions"),
        ({**VIBRATING, "floor_amplitude": 300.0}, "floor_amplitude"),
        ({**VIBRATING, "floor_amplitude": 180.0}, "floor_amplitude"),
        ({**VIBRATING, "floor_amplitude": 160.0}, "floor_amplitude"),
        ({**VIBRATING, "floor_frequency": 1e30}, "flight"),
        ({**VIBRATING, "floor_amplitude": 1e-200, "floor_frequency": 1e200}, "floor_frequency"),
    ],
)
def test_a_run_that_cannot_advance_or_overflows_is_refused(changes, fragment):
    with pytest.raises(UserInputError) as info:
        SimulationConfig(**changes)
    message = str(info.value)
    assert fragment in message
    assert "\n" not in message


def test_a_species_count_beyond_int64_is_refused():
    with pytest.raises(UserInputError, match="count must be a positive integer <= 2"):
        Species("small", 2**64, 1.0)


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"gamma": 50.0},
        {"W": 4000.0, "H": 3000.0},
        {"W": 2.0**23 - 1, "H": 185.0},
        {"sample_interval": 1e-3, "duration": 10.0},
        {"snapshot_interval": 1e-9},  # many snapshots: warned about, not refused
        {"collisions": INT64_MAX, "duration": None},
        {"duration": 1e9},  # the tests' run "without end"
        {"duration": 1e15},  # the live view's "until stopped"
        {"duration": 1e300},
        {**VIBRATING, "floor_amplitude": 20.0, "floor_frequency": 0.3},
        {**VIBRATING, "floor_amplitude": 0.0, "floor_frequency": 0.0},
        {"g": 0.0, "floor": "elastic"},
        {"g": 0.0},
        {"gamma": 1e-12, "duration": 5.0},  # cold, but its bounces resolve
    ],
)
def test_ordinary_and_merely_large_values_are_accepted(changes):
    SimulationConfig(**changes)


def _flags(*words: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_config_arguments(parser)
    return parser.parse_args(list(words))


def test_the_same_refusal_from_toml_and_from_flags(tmp_path):
    path = tmp_path / "hot.toml"
    path.write_text("gamma = 1e308\n")
    with pytest.raises(UserInputError, match="floor temperature"):
        SimulationConfig.from_toml(path)
    with pytest.raises(UserInputError, match="floor temperature"):
        config_from_args(_flags("--gamma", "1e308"))
    with pytest.raises(UserInputError, match="W = 1e\\+308"):
        config_from_args(_flags("--W", "1e308"))


def test_more_discs_than_the_box_holds_close_packed_are_refused_before_placement():
    # (a count of 1e15 would otherwise first allocate its arrays, then fail to place)
    with pytest.raises(UserInputError, match="close packing"):
        SimulationConfig(species=(Species("small", 10**15, 1.0),), initial="random")
    with pytest.raises(UserInputError, match="close packing"):
        SimulationConfig(species=(Species("small", 50000, 1.0),), initial="random")
