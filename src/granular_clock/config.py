"""Configuration of an event-driven run: frozen dataclasses, loadable from TOML.

Units: lengths in small-disc diameters ``sigma1``, masses in ``m`` (all discs of
the paper have ``m = 1``), gravity ``g`` (default 1), so times are in
``sqrt(sigma1/g)``.  The floor temperature is ``T_G = gamma * m * g * H`` with the
reference mass ``m = 1``.

A TOML file holds the [`SimulationConfig`][granular_clock.config.SimulationConfig] fields as
top-level keys and one ``[[species]]`` table per species::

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

#: Initial states understood by ``granular_clock.md.initial.initial_state``.
INITIAL_STATES = ("segregated", "random", "file")
#: Largest seed: a signed 64-bit integer, as stored in the run file's attributes.
SEED_MAX = 2**63 - 1
FLOORS = ("thermal", "elastic", "vibrating")
#: Keys that only a vibrating floor uses.
FLOOR_KEYS = ("floor_amplitude", "floor_frequency", "floor_restitution")
#: Largest ``collisions`` and species ``count``: a signed 64-bit integer (the
#: engine's counters and the run file's attributes).
INT64_MAX = 2**63 - 1
#: The gap a disc resting on the floor or on a partition's tip always clears
#: (``granular_clock.md.simulation.REST_GAP``): positions in the box must be
#: resolved at least this finely, so ``W`` and ``H`` are below the size where
#: one float step (``math.ulp``) exceeds it, 2**23 = 8,388,608 sigma1.
POSITION_RESOLUTION = 1e-9
#: A disc's typical flight time (and the plate's period) must span at least this
#: many float steps of the run's end time: below one, ``t + dt == t`` and the run
#: cannot advance; the margin covers flights shorter than the typical one.  Kept
#: small on purpose: ``duration = 1e9`` (a run "without end") must stay allowed.
FLIGHT_STEPS = 16
#: The latest time these resolution checks look at: the run's ``duration``, but
#: at most this (a run to 1e9 takes some 1e13 collisions, months of computing; a
#: longer duration means "until stopped", as the live view's 1e15).
RESOLUTION_HORIZON = 1e9
#: Densest packing of equal discs (hexagonal), the most any discs can cover.
CLOSE_PACKING = math.pi / (2 * math.sqrt(3))


@dataclass(frozen=True)
class Partition:
    """One vertical partition segment of zero thickness.

    Parameters
    ----------
    x : float
        Its position, in ``(0, W)``, in ``sigma1``.
    bottom, top : float
        Its lower and upper end, ``0 <= bottom < top <= H``.  An end strictly
        inside the box is a corner that discs hit; an end on the floor (``0``)
        or the ceiling (``H``) is closed.  Two segments at the same ``x`` with a
        gap between them make a window.
    """

    x: float
    bottom: float
    top: float

    def __post_init__(self) -> None:
        for key in ("x", "bottom", "top"):
            value = getattr(self, key)
            if not _is_real(value) or not math.isfinite(value):
                raise UserInputError(f"partitions: {key} must be a finite number, got {value!r}")
            object.__setattr__(self, key, float(value))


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
        if (isinstance(self.count, bool) or not isinstance(self.count, int) or self.count <= 0
                or self.count > INT64_MAX):
            raise UserInputError(
                f"species {self.name!r}: count must be a positive integer <= 2**63 - 1, got "
                f"{self.count!r}"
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
        Height of the partition at ``x = W/2`` (or of each of the ``compartments
        - 1`` partitions); ``None`` means ``H/2`` as in the paper, ``0`` removes
        the partition (the halves, or the compartments, are still counted).
    compartments : int or None
        Shorthand for ``compartments - 1`` equally spaced partitions (at ``x = k
        W / compartments``) of height ``partition_height``, standing on the
        floor; ``None`` means 2 (the paper's box).  Not with ``partitions``.
    partitions : tuple of Partition or None
        The partition segments, one ``[[partitions]]`` table (``x``, ``bottom``,
        ``top``) each in TOML; the compartments are the regions between
        consecutive distinct ``x``.  ``None``: the shorthand above.
    g : float
        Gravity along -y, >= 0.
    gamma : float
        Energy input ``T_G / (m g H)``, > 0.  With ``g = 0`` the floor temperature
        is ``gamma * H`` (the same formula with ``g = 1``).
    alpha : float
        Normal restitution coefficient in (0, 1].
    floor : {"thermal", "elastic", "vibrating"}
        ``thermal``: discs leave the floor with the flux-weighted Maxwellian at
        ``T_G``; ``elastic``: specular like the other walls (energy conserved);
        ``vibrating``: a plate at ``y_f(t) = a sin(2 pi f t)`` that discs leave
        with ``v' - u = -e (v - u)`` (``u`` its velocity), see docs/geometry.md.
    floor_amplitude, floor_frequency : float or None
        The vibrating plate's amplitude ``a`` (>= 0, in ``sigma1``) and
        frequency ``f`` (>= 0, in ``sqrt(g/sigma1)``); required with ``floor =
        "vibrating"``, not allowed otherwise.
    floor_restitution : float or None
        The plate's restitution ``e`` in [0, 1]; ``None`` means 1 (an elastic
        plate: all dissipation in the gas).  Only with ``floor = "vibrating"``.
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
    compartments: int | None = None
    partitions: tuple[Partition, ...] | None = None
    g: float = 1.0
    gamma: float = 0.58
    alpha: float = 0.95
    floor: str = "thermal"
    floor_amplitude: float | None = None
    floor_frequency: float | None = None
    floor_restitution: float | None = None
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
            self._resolved(key)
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
        self._check_floor()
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
            or self.collisions > INT64_MAX
        ):
            raise UserInputError(
                f"collisions must be a positive integer <= 2**63 - 1 = {INT64_MAX}, got "
                f"{self.collisions!r}"
            )
        if self.duration is None and self.collisions is None:
            raise UserInputError("give duration or collisions (or both); got neither")
        self._positive("sample_interval")
        if self.snapshot_interval is not None:
            self._positive("snapshot_interval")
        self._positive("checkpoint_interval")
        if self.cell_size is not None:
            self._positive("cell_size")
            if self.cell_size < POSITION_RESOLUTION:
                raise UserInputError(
                    f"cell_size = {self.cell_size:g} is finer than the {POSITION_RESOLUTION:g} "
                    "the engine resolves (and W / cell_size may overflow); leave it unset "
                    "or give a size near the diameters"
                )
        self._check_layout(species)
        largest = max(s.diameter for s in species)
        if self.partitions is None and self.compartments is None and largest >= min(
                self.W / 2, self.H):
            raise UserInputError(
                f"the largest diameter {largest} does not fit in a half box "
                f"W/2={self.W / 2} x H={self.H}"
            )
        area = sum(s.count * math.pi * s.diameter**2 / 4 for s in species)
        if area > CLOSE_PACKING * self.W * self.H:
            raise UserInputError(
                f"the discs cover {area / (self.W * self.H):.3g} of the {self.W:g} x "
                f"{self.H:g} box, more than even close packing ({CLOSE_PACKING:.1%}): they "
                "do not fit; use a larger box (W, H) or fewer/smaller discs"
            )
        self._check_room(species)
        self._check_scales(species)

    # -- validation helpers -------------------------------------------------------
    def _resolved(self, key: str) -> None:
        """``W`` or ``H`` small enough that positions in the box resolve the
        engine's rest gap (`POSITION_RESOLUTION`)."""
        value = getattr(self, key)
        if math.ulp(value) > POSITION_RESOLUTION:
            # the first power of two whose float step exceeds the resolution
            largest = 2.0 ** (math.floor(math.log2(POSITION_RESOLUTION / math.ulp(1.0))) + 1)
            raise UserInputError(
                f"{key} = {value:g}: positions in a box this large are only resolved to "
                f"{math.ulp(value):.3g} (the float resolution at {value:g}), coarser than the "
                f"{POSITION_RESOLUTION:g} gap the engine must resolve; {key} must be below "
                f"{largest:.0f}"
            )

    def _check_room(self, species: tuple[Species, ...]) -> None:
        """A vibrating plate at its highest, ``y = a``, must leave the discs room
        below the ceiling: the largest disc fits and all discs fit close-packed."""
        if self.floor != "vibrating" or not self.floor_amplitude:
            return
        a = float(self.floor_amplitude)
        room = self.H - a
        d_max = max(s.diameter for s in species)
        if room <= d_max:
            raise UserInputError(
                f"floor_amplitude = {a:g}: the plate at its highest (y = {a:g}) leaves "
                f"{room:g} below the ceiling H = {self.H:g}, not more than the largest "
                f"diameter {d_max:g}; use a smaller amplitude or a taller box"
            )
        area = sum(s.count * math.pi * s.diameter**2 / 4 for s in species)
        if area > CLOSE_PACKING * self.W * room:
            raise UserInputError(
                f"floor_amplitude = {a:g}: with the plate at its highest the discs would "
                f"cover {area / (self.W * room):.0%} of the {self.W:g} x {room:g} left above "
                f"it, more than even close packing ({CLOSE_PACKING:.1%}); use a smaller "
                "amplitude, a larger box or fewer discs"
            )

    def _check_scales(self, species: tuple[Species, ...]) -> None:
        """Refuse what no run could advance through or what overflows: a floor
        temperature or energy that is not finite, and time steps (a disc's typical
        flight, the plate's period, the sampling and snapshot intervals) below the
        float resolution of the run's end time (``duration`` up to
        `RESOLUTION_HORIZON`, or 1 for a run limited by ``collisions``
        only).  See docs/input.md."""
        n = sum(s.count for s in species)
        m_min = min(s.mass for s in species)
        m_max = max(s.mass for s in species)
        d_min = min(s.diameter for s in species)
        if not math.isfinite(n * m_max * 2):
            raise UserInputError(
                f"species masses up to {m_max:g} for {n} discs overflow the total mass; "
                "use masses in units of the lightest disc")
        gh = self.g * self.H
        if not math.isfinite(gh):
            raise UserInputError(
                f"g * H = {gh:g} overflows (g = {self.g:g}, H = {self.H:g}): no run can "
                "use that gravity")
        t_g = self.T_G
        if not math.isfinite(t_g) or not math.isfinite(n * t_g / m_min):
            raise UserInputError(
                f"the floor temperature T_G = gamma g H = {t_g:g} (gamma = {self.gamma:g}) "
                f"makes the kinetic energy of {n} discs overflow: it must be finite; "
                "use a smaller gamma")
        t_0 = self.initial_velocity_temperature
        if t_0 is not None and not math.isfinite(n * t_0 / m_min):
            raise UserInputError(
                f"initial_velocity_temperature = {t_0:g} makes the kinetic energy of {n} "
                "discs overflow; use a smaller temperature")
        a = float(self.floor_amplitude or 0.0) if self.floor == "vibrating" else 0.0
        f = float(self.floor_frequency or 0.0) if self.floor == "vibrating" else 0.0
        plate = 2 * math.pi * f * a
        speed2 = max(t_g, t_0 or 0.0) / m_min + 2 * gh + plate * plate
        end = min(self.duration, RESOLUTION_HORIZON) if self.duration is not None else 1.0
        step = math.ulp(end)
        flight = d_min / math.sqrt(speed2) if math.isfinite(speed2) else 0.0
        if not flight >= FLIGHT_STEPS * step:
            what = f"t = {end:g}" if self.duration is not None else "t = 1"
            raise UserInputError(
                f"a disc's typical flight time, {flight:.3g} (the smallest diameter "
                f"{d_min:g} over the speed set by T_G = {t_g:.3g}, g H = {gh:.3g}"
                + (f", the plate's {plate:.3g}" if plate else "")
                + f"), is below the float resolution of a run to {what} ({step:.3g}): the "
                "run could not advance; use a smaller gamma, g, floor_frequency or duration"
            )
        if self.floor == "thermal" and self.g > 0:
            # a disc the hot floor sends off at sqrt(T_G/m) flies 2 v / g before it
            # lands again: a floor so cold that this is below the clock's resolution
            # leaves the discs it touches bouncing on the spot (t + dt == t)
            bounce = 2.0 * math.sqrt(t_g / m_max) / self.g
            if not bounce >= FLIGHT_STEPS * step:
                raise UserInputError(
                    f"gamma = {self.gamma:g}: a disc leaving the thermal floor at its speed "
                    f"sqrt(T_G/m) = {math.sqrt(t_g / m_max):.3g} lands again after "
                    f"{bounce:.3g}, below the float resolution of a run to t = {end:g} "
                    f"({step:.3g}): the run could not advance; use a larger gamma")
        if f > 0 and 1.0 / f < FLIGHT_STEPS * step:
            raise UserInputError(
                f"floor_frequency = {f:g}: the plate's period {1 / f:.3g} is below the float "
                f"resolution of a run to t = {end:g} ({step:.3g}): the run could not advance"
            )
        for key in ("sample_interval", "snapshot_interval"):
            value = getattr(self, key)
            if value is not None and value < step:
                raise UserInputError(
                    f"{key} = {value:g} is below the float resolution at t = {end:g} "
                    f"({step:.3g}), the run's end: t + {key} == t there, so the grid could "
                    "not advance; use a larger interval or a shorter run"
                )

    def _check_floor(self) -> None:
        if self.floor != "vibrating":
            given = [k for k in FLOOR_KEYS if getattr(self, k) is not None]
            if given:
                raise UserInputError(
                    f"{given[0]} = {getattr(self, given[0])!r} is only used with floor = "
                    f'"vibrating", got floor = {self.floor!r}'
                )
            return
        for key in ("floor_amplitude", "floor_frequency"):
            if getattr(self, key) is None:
                raise UserInputError(f'floor = "vibrating" needs {key} (a number >= 0)')
            self._number(key, low=0.0)
        if self.floor_restitution is not None:
            value = self.floor_restitution
            if not _is_real(value) or not 0 <= value <= 1:
                raise UserInputError(f"floor_restitution must be in [0, 1], got {value!r}")
            object.__setattr__(self, "floor_restitution", float(value))
        if not self.g > 0:
            raise UserInputError(f'floor = "vibrating" needs gravity g > 0, got g = {self.g!r}')

    def _check_layout(self, species: tuple[Species, ...]) -> None:
        """Validate ``compartments``/``partitions``; one line naming key, value and
        what is allowed."""
        if self.partitions is not None and self.compartments is not None:
            raise UserInputError(
                f"compartments = {self.compartments!r} and [[partitions]] exclude each "
                "other: give one of them"
            )
        if self.partitions is not None and self.partition_height is not None:
            raise UserInputError(
                f"partition_height = {self.partition_height!r} is not used with "
                "[[partitions]]: give each segment's bottom and top"
            )
        d_min = min(s.diameter for s in species)
        d_max = max(s.diameter for s in species)
        if self.compartments is not None:
            k = self.compartments
            if isinstance(k, bool) or not isinstance(k, int) or k < 1:
                raise UserInputError(f"compartments must be an integer >= 1, got {k!r}")
            if self.W / k <= d_max or self.H <= d_max:
                raise UserInputError(
                    f"compartments = {k}: a compartment {self.W / k:g} wide must be wider "
                    f"than the largest diameter {d_max:g}"
                )
        if self.partitions is None:
            return
        parts = tuple(
            p if isinstance(p, Partition) else _partition_from_mapping(p)
            for p in self.partitions
        )
        object.__setattr__(self, "partitions", parts)
        lift = (self.floor_amplitude or 0.0) if self.floor == "vibrating" else 0.0
        for k, p in enumerate(parts):
            where = f"partitions[{k}]"
            if not 0 < p.x < self.W:
                raise UserInputError(f"{where}: x must be in (0, W={self.W:g}), got {p.x!r}")
            if not 0 <= p.bottom < p.top <= self.H:
                raise UserInputError(
                    f"{where}: bottom and top must satisfy 0 <= bottom < top <= H={self.H:g}, "
                    f"got bottom = {p.bottom!r}, top = {p.top!r}"
                )
            if p.bottom > 0 and p.bottom - lift < d_min:
                raise UserInputError(
                    f"{where}: the gap under it, bottom = {p.bottom!r} above the floor's "
                    f"highest point {lift:g}, must be at least the smallest diameter {d_min:g} "
                    "(or bottom = 0)"
                )
            if p.top < self.H and self.H - p.top < d_min:
                raise UserInputError(
                    f"{where}: the gap over it, H - top = {self.H - p.top:g}, must be at least "
                    f"the smallest diameter {d_min:g} (or top = H)"
                )
        ordered = sorted(range(len(parts)), key=lambda k: (parts[k].x, parts[k].bottom))
        for a, b in zip(ordered, ordered[1:], strict=False):
            p, q = parts[a], parts[b]
            if p.x != q.x:
                continue
            if q.bottom <= p.top:
                raise UserInputError(
                    f"partitions[{a}] and partitions[{b}] at x = {p.x:g} overlap or touch "
                    f"(top {p.top:g} >= bottom {q.bottom:g}): give one segment, or leave a gap"
                )
            if q.bottom - p.top < d_min:
                raise UserInputError(
                    f"partitions[{a}] and partitions[{b}] at x = {p.x:g}: the window between "
                    f"them, {q.bottom - p.top:g} high, must be at least the smallest diameter "
                    f"{d_min:g}"
                )
        edges = [0.0, *sorted({p.x for p in parts}), self.W]
        narrowest = min(b - a for a, b in zip(edges, edges[1:], strict=False))
        if narrowest <= d_max or self.H <= d_max:
            raise UserInputError(
                f"partitions: the narrowest compartment, {narrowest:g} wide, must be wider "
                f"than the largest diameter {d_max:g}"
            )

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
    def layout(self) -> tuple[Partition, ...]:
        """The partition segments of the box, sorted by ``x`` then ``bottom``
        (``partitions``, or the ``compartments``/``partition_height`` shorthand;
        segments of height 0 are left out)."""
        if self.partitions is not None:
            return tuple(sorted(self.partitions, key=lambda p: (p.x, p.bottom)))
        if self.wall_height <= 0:
            return ()
        return tuple(Partition(x, 0.0, self.wall_height) for x in self.boundaries)

    @property
    def boundaries(self) -> tuple[float, ...]:
        """The compartments' boundaries: the distinct partition positions, sorted
        (``W/2`` for the default box, also when ``partition_height = 0``)."""
        if self.partitions is not None:
            return tuple(sorted({p.x for p in self.partitions}))
        k = 2 if self.compartments is None else self.compartments
        if k == 2:
            return (self.W / 2,)
        return tuple(self.W * j / k for j in range(1, k))

    @property
    def n_compartments(self) -> int:
        """Number of compartments (regions between consecutive boundaries)."""
        return len(self.boundaries) + 1

    @property
    def plate_restitution(self) -> float:
        """The vibrating plate's restitution (1 unless ``floor_restitution``)."""
        return 1.0 if self.floor_restitution is None else float(self.floor_restitution)

    @property
    def floor_gamma(self) -> float | None:
        """``Gamma = a (2 pi f)^2 / g`` of a vibrating floor (``None`` otherwise)."""
        if self.floor != "vibrating" or self.floor_amplitude is None \
                or self.floor_frequency is None:
            return None
        return self.floor_amplitude * (2 * math.pi * self.floor_frequency) ** 2 / self.g

    @property
    def floor_shaking(self) -> float | None:
        """``S = (2 pi f a)^2 / (g sigma1)`` of a vibrating floor, with ``sigma1``
        the smallest diameter (``None`` otherwise)."""
        if self.floor != "vibrating" or self.floor_amplitude is None \
                or self.floor_frequency is None:
            return None
        sigma1 = min(s.diameter for s in self.species)
        return (2 * math.pi * self.floor_frequency * self.floor_amplitude) ** 2 / (
            self.g * sigma1)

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
        if self.partitions is not None:
            out["partitions"] = [dataclasses.asdict(p) for p in self.partitions]
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SimulationConfig:
        """Build from a mapping; unknown keys raise
        [`UserInputError`][granular_clock.errors.UserInputError]."""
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
        if kwargs.get("partitions") is not None:
            if isinstance(kwargs["partitions"], Mapping | str) or not hasattr(
                    kwargs["partitions"], "__iter__"):
                raise UserInputError(
                    "partitions must be a list of tables ([[partitions]] with x, bottom, "
                    f"top), got {kwargs['partitions']!r}"
                )
            kwargs["partitions"] = tuple(_partition_from_mapping(p) for p in kwargs["partitions"])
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

    def _repr_html_(self) -> str:
        """The configuration as HTML tables (shown by notebooks)."""
        from granular_clock.notebook import config_html

        return config_html(self)

    def to_toml(self) -> str:
        """TOML text that [`from_toml`][granular_clock.config.SimulationConfig.from_toml] reads back
        to an equal config."""
        lines = []
        for key, value in self.to_dict().items():
            if key in ("species", "partitions") or value is None:
                continue
            lines.append(f"{key} = {_toml_value(value)}")
        for table in ("species", "partitions"):
            for s in self.to_dict()[table] or ():
                lines.append("")
                lines.append(f"[[{table}]]")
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
    except RecursionError:
        raise UserInputError(
            f"{what} is nested too deeply (arrays or inline tables inside each other "
            f"beyond Python's recursion limit); a configuration nests at most {TOML_DEPTH} "
            "deep") from None
    depth = _depth(data)
    if depth > TOML_DEPTH:
        raise UserInputError(
            f"{what} is nested more than {TOML_DEPTH} deep (arrays or tables inside each "
            "other); a configuration is not nested that deep")
    if "collisions" in data and "duration" not in data:
        data["duration"] = None
    return data


#: Deepest nesting of arrays and tables a configuration file may have (its own
#: layout needs 3: the file, the ``[[species]]`` array, a table).
TOML_DEPTH = 32


def _depth(data: Any) -> int:
    """How deep lists and dicts nest in ``data`` (without recursion)."""
    deepest = 0
    stack = [(data, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict):
            children = list(item.values())
        elif isinstance(item, list):
            children = item
        else:
            continue
        deepest = max(deepest, level)
        if level <= TOML_DEPTH:
            stack.extend((child, level + 1) for child in children)
    return deepest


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


def _partition_from_mapping(data: Any) -> Partition:
    if isinstance(data, Partition):
        return data
    if not isinstance(data, Mapping):
        raise UserInputError(
            f"each partition must be a table with x, bottom, top, got {data!r}")
    known = ("x", "bottom", "top")
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise UserInputError(f"unknown partitions keys: {unknown}; allowed: {list(known)}")
    missing = [k for k in known if k not in data]
    if missing:
        raise UserInputError(f"partitions table is missing keys: {missing} (needs x, bottom, top)")
    return Partition(**data)
