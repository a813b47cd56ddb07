"""Every ``units`` attribute of a run file reads right in every registry: the
udunits parser of CF (cf_units), cf_xarray's pint registry (which reads
``m*g*sigma1`` as gram x metre x Stefan-Boltzmann, so the reduced quantities say
``1``), and the package's own registry, which gives each quantity its reduced
unit from ``reduced_units`` (``granular_clock.units``)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import xarray as xr

from granular_clock.io import write_run
from granular_clock.io.runfile import FINAL_LAYOUT, SNAPSHOT_LAYOUT, TIMESERIES_LAYOUT

cf_units = pytest.importorskip("cf_units")
cf_xarray_units = pytest.importorskip("cf_xarray.units")


@pytest.fixture
def run_file(tmp_path, make_run_data, small_config):
    path = tmp_path / "run.h5"
    write_run(path, **make_run_data(small_config, n_samples=6, n_frames=2))
    return path


def _layout_units() -> dict[str, str]:
    """group/name -> the unit the layout gives the quantity (docs/files.md)."""
    out = {f"timeseries/{k}": v[2] for k, v in TIMESERIES_LAYOUT.items()}
    out.update({f"snapshots/{k}": v[0] for k, v in SNAPSHOT_LAYOUT.items()})
    out.update({f"final/{k}": v[1] for k, v in FINAL_LAYOUT.items()})
    return out


def _unit_attrs(path) -> dict[str, dict]:
    found: dict[str, dict] = {}
    with h5py.File(path, "r") as f:
        def visit(name, item):
            if isinstance(item, h5py.Dataset) and "units" in item.attrs:
                found[name] = {k: item.attrs[k] for k in item.attrs
                               if k not in ("DIMENSION_LIST", "REFERENCE_LIST")}
        f.visititems(visit)
    return found


def _same(unit, other) -> bool:
    """Two units of the package's registry are the same unit (1 of one is 1 of the other)."""
    from granular_clock.units import ureg

    return ureg.Quantity(1.0, unit).to(other).magnitude == pytest.approx(1.0)


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def test_every_units_attribute_reads_right_in_all_three_registries(run_file):
    found = _unit_attrs(run_file)
    layout = _layout_units()
    assert {"timeseries/t", "timeseries/temperature", "snapshots/vx", "final/x"} <= set(found)
    for name, attrs in found.items():
        units = _text(attrs["units"])
        # udunits: parses, and a reduced quantity is a pure number
        assert cf_units.Unit(units).is_dimensionless(), (name, units)
        # cf_xarray's pint registry: nothing misread as SI
        assert cf_xarray_units.units.parse_units(units).dimensionless, (name, units)
    from granular_clock.units import reduced_units, ureg

    for name, attrs in found.items():
        # the package's registry: the quantity's reduced unit
        if name in layout:
            assert reduced_units(attrs) == ureg.parse_units(layout[name]), name
    assert _same(reduced_units(found["timeseries/t"]), "tau")
    assert _same(reduced_units(found["timeseries/temperature"]), "m*sigma1**2/tau**2")
    assert _same(reduced_units(found["snapshots/vx"]), "sigma1/tau")


def test_t_is_not_called_a_time_in_units_that_are_not_one(run_file):
    for name, attrs in _unit_attrs(run_file).items():
        if name.endswith("/t"):
            unit = cf_units.Unit(_text(attrs["units"]))
            if "standard_name" in attrs:
                assert _text(attrs["standard_name"]) != "time" or unit.is_time(), name
            assert _text(attrs["axis"]) == "T"


@pytest.mark.parametrize("engine", ["h5netcdf", "netcdf4"])
def test_quantify_with_the_package_registry(run_file, engine):
    pytest.importorskip("pint_xarray")
    from granular_clock.units import quantify, ureg

    with xr.open_dataset(run_file, group="timeseries", engine=engine) as ds:
        raw = ds.load()
    q = quantify(raw)
    assert _same(q["t"].pint.units, "tau")
    assert q["temperature"].pint.units == ureg.parse_units("m*g*sigma1")
    assert q["n_left"].pint.units == ureg.dimensionless
    np.testing.assert_allclose(q["t"].pint.to("tau").pint.magnitude, raw["t"].values)


def test_files_of_before_the_reduced_units_attribute_still_quantify():
    """Files stamped before ``reduced_units`` carry the reduced unit in ``units``
    (pint syntax, or the ``sqrt(...)`` spelling of the oldest)."""
    from granular_clock.units import reduced_units, ureg

    assert _same(reduced_units({"units": "(sigma1/g)**0.5"}), "tau")
    assert _same(reduced_units({"units": "sqrt(g sigma1)"}), "sigma1/tau")
    assert reduced_units({"units": b"m g sigma1"}) == ureg.parse_units("m*g*sigma1")
    assert reduced_units({}) is None
