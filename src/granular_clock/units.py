"""A ``pint`` registry for the package's reduced units: ``ureg``.

The simulation measures lengths in small-disc diameters ``sigma1``, masses in
the disc mass ``m`` and sets gravity ``g = 1``; the derived units are the time
``sqrt(sigma1/g)``, the velocity ``sqrt(g sigma1)`` and the energy (and granular
temperature) ``m g sigma1``.  The registry has three base units, ``sigma1``
([length]), ``m`` ([mass]) and ``tau`` = ``sqrt(sigma1/g)`` ([time]), and ``g``
defined as ``sigma1 / tau**2``, so every unit string the run files carry parses
and reduces::

    from granular_clock.units import ureg
    ureg.Quantity(2.0, "(sigma1/g)**0.5").to("tau")       # 2 tau
    ureg.Quantity(1.0, "m*g*sigma1").to_base_units()      # 1 m sigma1**2 / tau**2
    ureg.parse_units("sqrt(g sigma1)")                    # the older spelling parses too

It is its own registry, not pint's default one: here ``m`` is the disc mass
and ``g`` gravity (not the metre and the gram), and nothing of SI is defined.

In the run files every quantity says ``units = "1"`` (a number in the reduced units, which udunits
and every pint registry read right) and carries its reduced unit in the attribute ``reduced_units``
(``REDUCED_UNITS``; pint syntax, ``UNIT_STRINGS``, stamped by
[`stamp_conventions`][granular_clock.io.conventions.stamp_conventions]).
[`reduced_units`][granular_clock.units.reduced_units] reads it (or, in files stamped before it,
``units``, where the reduced unit was), and [`quantify`][granular_clock.units.quantify] gives a
dataset its reduced units with
pint-xarray::

    from granular_clock.units import quantify ts = quantify(xarray.open_dataset("run.h5",
    group="timeseries"))
    ts["t"].pint.units                                    # tau

The ``sqrt(...)`` spelling of files written before pint's syntax is translated by a preprocessor of
this registry.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import pint

#: The unit strings of the files, by quantity (pint syntax, parsed by ``ureg``).
UNIT_STRINGS: dict[str, str] = {
    "length": "sigma1",
    "mass": "m",
    "time": "(sigma1/g)**0.5",
    "velocity": "(g*sigma1)**0.5",
    "momentum": "m*(g*sigma1)**0.5",
    "energy": "m*g*sigma1",
    "temperature": "m*g*sigma1",
    "dimensionless": "1",
}

_SQRT = re.compile(r"sqrt\(([^()]*)\)")


def _sqrt_to_power(text: str) -> str:
    """``sqrt(a b)`` -> ``(a b)**0.5`` (pint's parser has no functions)."""
    previous = None
    while previous != text:
        previous, text = text, _SQRT.sub(r"(\1)**0.5", text)
    return text


def make_registry() -> pint.UnitRegistry:
    """A new registry of the reduced units (what ``ureg`` is)."""
    # force_ndarray_like: what pint-xarray needs of a registry
    registry: pint.UnitRegistry = pint.UnitRegistry(None, preprocessors=[_sqrt_to_power],
                                                    force_ndarray_like=True)
    registry.define("sigma1 = [length] = sigma_1")
    registry.define("m = [mass] = m_disc")
    registry.define("tau = [time]")
    registry.define("g = sigma1 / tau ** 2")
    return registry


#: The package's registry of reduced units.
ureg: pint.UnitRegistry = make_registry()

#: The attribute holding a quantity's reduced unit (its ``units`` say ``1``).
REDUCED_UNITS = "reduced_units"


def reduced_units(attrs: Mapping[str, Any]) -> Any:
    """The reduced unit (a unit of ``ureg``) of a variable with attributes
    ``attrs``: ``attrs["reduced_units"]``, else ``attrs["units"]`` (files stamped
    before ``reduced_units``); ``None`` if it has neither."""
    text = attrs.get(REDUCED_UNITS, attrs.get("units"))
    if text is None:
        return None
    if isinstance(text, bytes):
        text = text.decode("utf-8")
    return ureg.parse_units(str(text))


def quantify(obj: Any) -> Any:
    """An ``xarray.Dataset`` or ``DataArray`` with pint-xarray quantities in
    the reduced units of [`reduced_units`][granular_clock.units.reduced_units] (needs pint-xarray:
    the ``cf`` extra).  Variables without units are left as they are."""
    import pint_xarray  # noqa: F401  (registers the .pint accessor)
    import xarray as xr

    def units_of(variable: Any) -> Any:
        unit = reduced_units(variable.attrs)
        return None if unit is None else str(unit)

    def stripped(variable: Any) -> Any:
        # the reduced unit replaces the "1" of ``units``
        variable.attrs.pop("units", None)
        variable.attrs.pop(REDUCED_UNITS, None)

    if isinstance(obj, xr.DataArray):
        unit = units_of(obj)
        obj = obj.copy()
        stripped(obj)
        return obj.pint.quantify(unit, unit_registry=ureg)
    mapping = {name: units_of(var) for name, var in obj.variables.items()}
    mapping = {name: unit for name, unit in mapping.items() if unit is not None}
    obj = obj.copy()
    for name in mapping:
        stripped(obj[name].variable if name in obj.variables else obj[name])
    return obj.pint.quantify(mapping, unit_registry=ureg)


__all__ = ["REDUCED_UNITS", "UNIT_STRINGS", "make_registry", "quantify", "reduced_units",
           "ureg"]
