import pytest

from granular_clock.config import SimulationConfig, Species
from granular_clock.errors import UserInputError


def test_default_config_is_the_papers_mixture():
    config = SimulationConfig()
    assert [s.count for s in config.species] == [500, 100]
    assert config.species[1].diameter / config.species[0].diameter == 8.0
    assert config.alpha == 0.95
    assert config.T_G == pytest.approx(config.gamma * config.g * config.H)


def test_toml_round_trip(tmp_path):
    config = SimulationConfig(gamma=0.3, seed=7, snapshot_interval=2.0)
    path = tmp_path / "c.toml"
    path.write_text(config.to_toml())
    assert SimulationConfig.from_toml(path) == config


@pytest.mark.parametrize(
    ("changes", "fragment"),
    [
        ({"alpha": 1.3}, "alpha must be in (0, 1], got 1.3"),
        ({"alpha": 0.0}, "alpha must be in (0, 1]"),
        ({"gamma": -1.0}, "gamma must be a positive number, got -1.0"),
        ({"W": 0.0}, "W must be a positive number"),
        ({"duration": None, "collisions": None}, "give duration or collisions"),
        ({"floor": "hot"}, "floor must be one of"),
    ],
)
def test_bad_values_name_parameter_and_value(changes, fragment):
    with pytest.raises(UserInputError, match=None) as info:
        SimulationConfig(**changes)
    assert fragment in str(info.value)


def test_bad_species_are_refused():
    with pytest.raises(UserInputError, match="count must be a positive integer"):
        Species("small", 0, 1.0)
    with pytest.raises(UserInputError, match="diameter must be a positive number"):
        Species("small", 10, -1.0)


def test_unknown_keys_are_refused(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("gama = 0.5\n")
    with pytest.raises(UserInputError, match="unknown configuration keys: \\['gama'\\]"):
        SimulationConfig.from_toml(path)
