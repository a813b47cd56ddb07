"""Configuration of the box's layout and of the vibrating floor: the keys, the
shorthand, TOML round trips and one-line errors for bad layouts (exit status 2,
nothing on disk touched)."""

from __future__ import annotations

import math

import pytest

from granular_clock.cli import main
from granular_clock.config import Partition, SimulationConfig
from granular_clock.errors import UserInputError
from granular_clock.md.geometry import compartment_of, corner_table, segment_table


def test_default_box_is_one_segment_at_half_width():
    cfg = SimulationConfig()
    assert cfg.layout == (Partition(100.0, 0.0, 92.5),)
    assert cfg.boundaries == (100.0,) and cfg.n_compartments == 2
    assert segment_table(cfg).tolist() == [[100.0, -math.inf, 92.5]]
    assert corner_table(cfg).tolist() == [[100.0, 92.5]]


def test_compartments_shorthand():
    cfg = SimulationConfig(compartments=5, partition_height=30.0)
    assert [p.x for p in cfg.layout] == [40.0, 80.0, 120.0, 160.0]
    assert all(p.bottom == 0 and p.top == 30.0 for p in cfg.layout)
    assert cfg.n_compartments == 5
    assert compartment_of([0.5, 40.0, 79.9, 199.0], cfg).tolist() == [0, 1, 1, 4]
    # no walls, still counted in compartments
    flat = SimulationConfig(compartments=3, partition_height=0.0)
    assert flat.layout == () and flat.n_compartments == 3


def test_partitions_toml_round_trip(tmp_path):
    path = tmp_path / "box.toml"
    path.write_text(
        'floor = "vibrating"\nfloor_amplitude = 0.5\nfloor_frequency = 2.0\n'
        "[[partitions]]\nx = 100.0\nbottom = 0.0\ntop = 80.0\n"
        "[[partitions]]\nx = 100.0\nbottom = 90.0\ntop = 185.0\n"
    )
    cfg = SimulationConfig.from_toml(path)
    assert cfg.n_compartments == 2 and len(cfg.layout) == 2
    assert corner_table(cfg).tolist() == [[100.0, 80.0], [100.0, 90.0]]
    again = tmp_path / "again.toml"
    again.write_text(cfg.to_toml())
    assert SimulationConfig.from_toml(again) == cfg
    assert cfg.floor_gamma == pytest.approx(0.5 * (4 * math.pi) ** 2)
    assert cfg.floor_shaking == pytest.approx((4 * math.pi * 0.5) ** 2)
    assert SimulationConfig.from_json(cfg.to_json()) == cfg


def seg(x, bottom, top):
    return {"x": x, "bottom": bottom, "top": top}


def parts(*segments):
    return {"partitions": list(segments)}


VIB = {"floor": "vibrating", "floor_amplitude": 1.0, "floor_frequency": 1.0}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (parts(seg(0.0, 0.0, 50.0)), r"partitions\[0\]: x must be in \(0, W=200\), got 0.0"),
        (parts(seg(250.0, 0.0, 50.0)), r"x must be in \(0, W=200\), got 250"),
        (parts(seg(50.0, 60.0, 50.0)),
         r"0 <= bottom < top <= H=185, got bottom = 60.0, top = 50.0"),
        (parts(seg(50.0, 0.0, 190.0)), r"top <= H=185"),
        (parts(seg(50.0, 0.0, 60.0), seg(50.0, 40.0, 185.0)),
         r"partitions\[0\] and partitions\[1\] at x = 50 overlap or touch"),
        (parts(seg(50.0, 0.0, 60.0), seg(50.0, 60.5, 185.0)),
         r"the window between them, 0.5 high, must be at least the smallest diameter 1"),
        (parts(seg(50.0, 0.5, 60.0)), r"the gap under it"),
        (parts(seg(50.0, 0.0, 184.5)), r"the gap over it"),
        (parts(seg(5.0, 0.0, 60.0)), r"narrowest compartment, 5 wide"),
        ({"partitions": [{"x": 50.0, "bottom": 0.0}]}, r"missing keys: \['top'\]"),
        ({"partitions": [{**seg(50.0, 0.0, 9.0), "z": 1}]}, r"unknown partitions keys: \['z'\]"),
        ({**parts(seg(50.0, 0.0, 9.0)), "compartments": 3}, r"exclude each other"),
        ({**parts(seg(50.0, 0.0, 9.0)), "partition_height": 3.0},
         r"not used with \[\[partitions\]\]"),
        ({"compartments": 0}, r"compartments must be an integer >= 1, got 0"),
        ({"compartments": 30}, r"compartments = 30: a compartment 6.66667 wide"),
        ({"floor_amplitude": 1.0}, r'floor_amplitude = 1.0 is only used with floor = "vibrating"'),
        ({"floor": "vibrating", "floor_frequency": 1.0}, r"needs floor_amplitude"),
        ({**VIB, "floor_amplitude": -1.0}, r"floor_amplitude must be a finite number >= 0.0"),
        ({**VIB, "floor_frequency": -2.0}, r"floor_frequency must be a finite number >= 0.0"),
        ({**VIB, "floor_restitution": 1.5}, r"floor_restitution must be in \[0, 1\], got 1.5"),
        ({**VIB, "g": 0.0}, r"needs gravity g > 0"),
        ({**VIB, **parts(seg(50.0, 1.5, 60.0))}, r"above the floor's highest point 1"),
    ],
)
def test_bad_layouts_are_refused(changes, message):
    with pytest.raises(UserInputError, match=message):
        SimulationConfig.from_dict(changes)


def test_cli_bad_layout_exits_2_and_writes_nothing(tmp_path, capsys):
    toml = tmp_path / "bad.toml"
    toml.write_text("[[partitions]]\nx = 300.0\nbottom = 0.0\ntop = 50.0\n")
    out = tmp_path / "run.h5"
    out.write_bytes(b"keep")
    status = main(["simulate", "--config", str(toml), "--out", str(out), "--overwrite",
                   "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and "partitions[0]: x must be in (0, W=200), got 300.0" in err
    assert out.read_bytes() == b"keep"
    status = main(["simulate", "--floor-amplitude", "-1", "--floor", "vibrating",
                   "--floor-frequency", "1", "--out", str(out), "--overwrite", "--quiet"])
    assert status == 2 and out.read_bytes() == b"keep"
    assert "floor_amplitude must be a finite number >= 0.0, got -1.0" in capsys.readouterr().err
