"""A :mod:`pint` registry for the package's reduced units: :data:`ureg`.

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
Use it with pint-xarray as ``ds.pint.quantify(unit_registry=ureg)``.

The unit strings written into the files (:data:`UNIT_STRINGS`, by
:func:`granular_clock.io.conventions.stamp_conventions`) are pint's own syntax;
the ``sqrt(...)`` spelling of files written before them is translated by a
preprocessor of this registry.
"""

from __future__ import annotations

import re

import pint

#: The unit strings of the files, by quantity (pint syntax, parsed by :data:`ureg`).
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
    """A new registry of the reduced units (what :data:`ureg` is)."""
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

__all__ = ["UNIT_STRINGS", "make_registry", "ureg"]
