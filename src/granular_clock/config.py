"""Configuration of an event-driven run: frozen dataclasses, loadable from TOML.

Units: lengths in small-disc diameters ``sigma1``, masses in ``m`` (all discs of
the paper have ``m = 1``), gravity ``g`` (default 1), so times are in
``sqrt(sigma1/g)``.  The floor temperature is ``T_G = gamma * m * g * H`` with the
reference mass ``m = 1``.

A TOML file holds the :class:`SimulationConfig` fields as top-level keys and one
``[[species]]`` table per species::

    gamma = 0.58
    alpha = 0.95
    W = 200.0
    H = 185.0
    duration = 20000.0

    [[species]]
    name = "small"
    count = 500
    diameter = 1.0

    [[species]]
    name = "big"
    count = 100
    diameter = 8.0

Unknown keys are an error, so a typo never passes silently.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from granular_clock.errors import UserInputError

#: Initial states understood by :func:`granular_clock.md.initial.initial_state`.
INITIAL_STATES = ("segregated", "random", "file")
FLOORS = ("thermal", "elastic")
#: Largest seed: a signed 64-bit integer, as stored in the run file's attributes.
SEED_MAX = 2**63 - 1


@dataclass(frozen=True)
class Species:
    """One species of smooth hard discs.

    Parameters
    ----------
    name : str
        Label used in files and plots (``"small"``, ``"big"``).
    count : int
        Number of discs, > 0.
    diameter : float
        Diameter in units of ``sigma1``, > 0.
    mass : float
        Mass in units of ``m``, > 0 (the paper: 1 for all discs).
    """

    name: str
    count: int
    diameter: float
    mass: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise UserInputError(f"species name must be a non-empty string, got {self.name!r}")
        if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count <= 0:
            raise UserInputError(
                f"species {self.name!r}: count must be a positive integer, got {self.count!r}"
            )
        for key in ("diameter", "mass"):
            value = getattr(self, key)
            if not _is_real(value) or not math.isfinite(value) or value <= 0:
                raise UserInputError(
                    f"species {self.name!r}: {key} must be a positive number, got {value!r}"
                )
            object.__setattr__(self, key, float(value))


def _is_real(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def paper_species(size_ratio: float = 8.0) -> tuple[Species, Species]:
    """The paper's mixture: 500 small discs of diameter 1, 100 big of ``size_ratio``."""
    return (Species("small", 500, 1.0, 1.0), Species("big", 100, float(size_ratio), 1.0))


@dataclass(frozen=True)
class SimulationConfig:
    """Everything that defines one event-driven run.

    Parameters
    ----------
    species : tuple of Species
        The mixture; default the paper's 500 small (``sigma1 = 1``) + 100 big
        (``sigma2 = 8``) discs of mass 1.
    W, H : float
        Box width and height, in ``sigma1``.  Defaults 200 x 185 (see README,
        "Default system").
    partition_height : float or None
        Height of the partition at ``x = W/2``; ``None`` means ``H/2`` as in the
        paper, ``0`` removes the partition.
    g : float
        Gravity along -y, >= 0.
    gamma : float
        Energy input ``T_G / (m g H)``, > 0.  With ``g = 0`` the floor temperature
        is ``gamma * H`` (the same formula with ``g = 1``).
    alpha : float
        Normal restitution coefficient in (0, 1].
    floor : {"thermal", "elastic"}
        ``thermal``: discs leave the floor with the flux-weighted Maxwellian at
        ``T_G``; ``elastic``: specular like the other walls (energy conserved).
    t_c : float
        TC-model duration (Luding & McNamara 1998): a disc--disc collision is
        elastic if either disc had a contact (disc, wall, floor or the
        partition's tip) less than ``t_c`` ago.
        In time units ``sqrt(sigma1/g)``; ``0`` switches the TC model off.
    initial : {"segregated", "random", "file"}
        ``segregated``: the paper's Fig. 1a (species 0 in box L, the others in
        box R); ``random``: uniform over the whole box; ``file``: the final
        state (positions and velocities) of the run file ``initial_file``, e.g.
        a run at another ``gamma``.
    initial_file : str or None
        Run file whose final state starts this run (with ``initial = "file"``).
        It must hold the same discs (counts and diameters).
    initial_velocity_temperature : float or None
        Temperature of the initial Maxwellian velocities; ``None`` means ``T_G``.
    seed : int
        Seed of the run's random stream (placement, initial velocities, floor).
    duration : float or None
        Simulated time to run.  If both ``duration`` and ``collisions`` are
        given, the run stops at whichever comes first.
    collisions : int or None
        Number of disc--disc collisions to run.
    sample_interval : float
        Interval of the uniform time grid on which observables are sampled.
    snapshot_interval : float or None
        Interval between full snapshots (positions, velocities); ``None`` = none.
    checkpoint_interval : float
        Wall-clock seconds between checkpoints of a run writing to a file.
    cell_size : float or None
        Side of the engine's base cells (a tuning knob: results do not depend on
        it).  ``None`` picks ``(d_min + d_max) / 2`` (the small--big contact
        distance; ``d`` for one species), the fastest of the sizes measured for
        the paper's mixture (``benchmarks/README.md``).
    """

    species: tuple[Species, ...] = field(default_factory=paper_species)
    W: float = 200.0
    H: float = 185.0
    partition_height: float | None = None
    g: float = 1.0
    gamma: float = 0.58
    alpha: float = 0.95
    floor: str = "thermal"
    t_c: float = 1e-5
    initial: str = "segregated"
    initial_file: str | None = None
    initial_velocity_temperature: float | None = None
    seed: int = 0
    duration: float | None = 20000.0
    collisions: int | None = None
    sample_interval: float = 5.0
    snapshot_interval: float | None = None
    checkpoint_interval: float = 60.0
    cell_size: float | None = None

    def __post_init__(self) -> None:
        species = tuple(
            s if isinstance(s, Species) else _species_from_mapping(s) for s in self.species
        )
        if not species:
            raise UserInputError("species must list at least one species, got none")
        names = [s.name for s in species]
        if len(set(names)) != len(names):
            raise UserInputError(f"species names must be distinct, got {names}")
        object.__setattr__(self, "species", species)
        for key in ("W", "H"):
            self._positive(key)
        if self.partition_height is not None:
            value = self.partition_height
            if not _is_real(value) or not 0 <= value <= self.H:
                raise UserInputError(
                    f"partition_height must be in [0, H={self.H}], got {value!r}"
                )
        self._number("g", low=0.0)
        self._positive("gamma")
        if not _is_real(self.alpha) or not 0 < self.alpha <= 1:
            raise UserInputError(f"alpha must be in (0, 1], got {self.alpha!r}")
        if self.floor not in FLOORS:
            raise UserInputError(f"floor must be one of {FLOORS}, got {self.floor!r}")
        self._number("t_c", low=0.0)
        if self.initial not in INITIAL_STATES:
            raise UserInputError(
                f"initial must be one of {INITIAL_STATES}, got {self.initial!r}"
            )
        if self.initial == "file" and not self.initial_file:
            raise UserInputError('initial = "file" needs initial_file, the run file to start from')
        if self.initial_file is not None and self.initial != "file":
            raise UserInputError(
                f'initial_file is only used with initial = "file", got initial = {self.initial!r}'
            )
        if self.initial_velocity_temperature is not None:
            self._positive("initial_velocity_temperature")
        if (isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
                or self.seed > SEED_MAX):
            raise UserInputError(
                f"seed must be an integer in [0, 2**63 - 1 = {SEED_MAX}], got {self.seed!r}"
            )
        if self.duration is not None:
            self._positive("duration")
        if self.collisions is not None and (
            isinstance(self.collisions, bool)
            or not isinstance(self.collisions, int)
            or self.collisions <= 0
        ):
            raise UserInputError(
                f"collisions must be a positive integer, got {self.collisions!r}"
            )
        if self.duration is None and self.collisions is None:
            raise UserInputError("give duration or collisions (or both); got neither")
        self._positive("sample_interval")
        if self.snapshot_interval is not None:
            self._positive("snapshot_interval")
        self._positive("checkpoint_interval")
        if self.cell_size is not None:
            self._positive("cell_size")
        largest = max(s.diameter for s in species)
        if largest >= min(self.W / 2, self.H):
            raise UserInputError(
                f"the largest diameter {largest} does not fit in a half box "
                f"W/2={self.W / 2} x H={self.H}"
            )

    # -- validation helpers -------------------------------------------------------
    def _number(self, key: str, low: float) -> None:
        value = getattr(self, key)
        if not _is_real(value) or not math.isfinite(value) or value < low:
            raise UserInputError(f"{key} must be a finite number >= {low}, got {value!r}")
        object.__setattr__(self, key, float(value))

    def _positive(self, key: str) -> None:
        value = getattr(self, key)
        if not _is_real(value) or not math.isfinite(value) or value <= 0:
            raise UserInputError(f"{key} must be a positive number, got {value!r}")
        object.__setattr__(self, key, float(value))

    # -- derived quantities -------------------------------------------------------
    @property
    def T_G(self) -> float:
        """Floor temperature ``gamma * m * g * H`` (``g = 1`` used when ``g = 0``)."""
        return self.gamma * (self.g if self.g > 0 else 1.0) * self.H

    @property
    def wall_height(self) -> float:
        """Height of the partition (``H/2`` unless set)."""
        return self.H / 2 if self.partition_height is None else float(self.partition_height)

    @property
    def n_discs(self) -> int:
        return sum(s.count for s in self.species)

    @property
    def area_fraction(self) -> float:
        """Disc area over box area."""
        area = sum(s.count * math.pi * s.diameter**2 / 4 for s in self.species)
        return area / (self.W * self.H)

    @property
    def floor_layers(self) -> float:
        """Layers of discs covering the floor, ``sum(N_s sigma_s) / W``."""
        return sum(s.count * s.diameter for s in self.species) / self.W

    @property
    def base_cell_size(self) -> float:
        """The wanted base cell side (``cell_size`` or its automatic value)."""
        if self.cell_size is not None:
            return float(self.cell_size)
        diameters = [s.diameter for s in self.species]
        return (min(diameters) + max(diameters)) / 2

    def replace(self, **changes: Any) -> SimulationConfig:
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise UserInputError(f"unknown configuration keys: {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    # -- (de)serialisation --------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict`` (JSON/TOML-ready); ``None`` values are kept."""
        out = dataclasses.asdict(self)
        out["species"] = [dataclasses.asdict(s) for s in self.species]
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SimulationConfig:
        """Build from a mapping; unknown keys raise :class:`UserInputError`."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise UserInputError(
                f"unknown configuration keys: {unknown}; allowed: {sorted(known)}"
            )
        kwargs = dict(data)
        if "species" in kwargs:
            species = kwargs["species"]
            if not isinstance(species, list | tuple):
                raise UserInputError(
                    f"species must be a list of tables ([[species]] in TOML), got {species!r}"
                )
            kwargs["species"] = tuple(_species_from_mapping(s) for s in species)
        try:
            return cls(**kwargs)
        except TypeError as exc:  # pragma: no cover - defensive
            raise UserInputError(str(exc)) from exc

    @classmethod
    def from_json(cls, text: str) -> SimulationConfig:
        return cls.from_dict(json.loads(text))

    @classmethod
    def from_toml(cls, path: str | Path) -> SimulationConfig:
        """Load a TOML file (see the module docstring for its layout)."""
        return cls.from_dict(read_toml(path))

    def to_toml(self) -> str:
        """TOML text that :meth:`from_toml` reads back to an equal config."""
        lines = []
        for key, value in self.to_dict().items():
            if key == "species" or value is None:
                continue
            lines.append(f"{key} = {_toml_value(value)}")
        for s in self.to_dict()["species"]:
            lines.append("")
            lines.append("[[species]]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in s.items())
        return "\n".join(lines) + "\n"


def read_toml(path: str | Path) -> dict[str, Any]:
    """The table of a TOML configuration file, with the stop-criteria rule applied:
    a file that gives ``collisions`` but no ``duration`` means no duration limit
    (the default ``duration`` applies only when neither is given).

    Raises
    ------
    UserInputError
        The file is missing, a folder, unreadable, not UTF-8 or not valid TOML.
    """
    path = Path(path)
    what = f"config file {str(path)!r}"
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError as exc:
        raise UserInputError(f"{what} does not exist") from exc
    except IsADirectoryError as exc:
        raise UserInputError(f"{what} is a folder, not a TOML file") from exc
    except UnicodeDecodeError as exc:
        raise UserInputError(f"{what} is not UTF-8 text (byte {exc.start}): not a TOML file") \
            from exc
    except OSError as exc:
        raise UserInputError(f"{what} cannot be read: {exc.strerror or exc}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserInputError(f"{what} is not valid TOML: {exc}") from exc
    if "collisions" in data and "duration" not in data:
        data["duration"] = None
    return data


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    return json.dumps(value)


def _species_from_mapping(data: Any) -> Species:
    if isinstance(data, Species):
        return data
    if not isinstance(data, Mapping):
        raise UserInputError(f"each species must be a table, got {data!r}")
    known = {f.name for f in dataclasses.fields(Species)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise UserInputError(f"unknown species keys: {unknown}; allowed: {sorted(known)}")
    missing = sorted({"name", "count", "diameter"} - set(data))
    if missing:
        raise UserInputError(f"species table is missing keys: {missing}")
    return Species(**data)
