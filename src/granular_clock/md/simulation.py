"""The Python front of the engine: [`Simulation`][granular_clock.md.simulation.Simulation].

It owns validation, the static description of the system (radii, masses, cells)
and the dynamic state arrays, and calls the compiled loop of
``granular_clock.md.engine``.  A notebook uses it directly::

    sim = Simulation(SimulationConfig(gamma=0.58))
    sim.advance(100.0)
    sim.observe()["n_left"]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from granular_clock.config import SimulationConfig
from granular_clock.errors import FileFormatError
from granular_clock.md import engine, layout
from granular_clock.md.cells import build_levels, level_cells, pack_grid
from granular_clock.md.floor import plate_height
from granular_clock.md.geometry import (
    column_table,
    corner_table,
    segment_distance,
    segment_table,
)
from granular_clock.md.initial import maxwell_velocities, place_discs
from granular_clock.md.queue import new_tree, tree_build
from granular_clock.md.rng import seed_state
from granular_clock.md.state import (
    DYNAMIC_ARRAYS,
    check_cell_lists,
    empty_state,
    running_state,
    saved_shapes,
    saved_state,
)
from granular_clock.md.warmup import announce

EVENT_KINDS = engine.EVENT_KINDS

#: Gap, in sigma1, that a disc leaving the partition's tip or an elastic floor
#: always clears (its normal speed is at least ``sqrt(2 g REST_GAP)``): bounds the
#: bounce rate of a disc resting on a fixed point under gravity.  See
#: ``granular_clock.md.engine``.
REST_GAP = 1e-9

#: Return values of [`Simulation.step`][granular_clock.md.simulation.Simulation.step].
STOPPED_BY_TIME = 0
STOPPED_BY_COLLISIONS = 1
STOPPED_BY_EVENTS = 2
_STOPPED_BY_RECORD = 3  # (the crossing record is full: drained, and the call goes on)

#: Rows of the engine's crossing record between drains (a call that fills it
#: returns, is drained and goes on: where it stops changes nothing).
CROSSING_ROWS = 4096


class Simulation:
    """An event-driven run of inelastic hard discs in the partitioned box.

    Parameters
    ----------
    config : SimulationConfig
        The system and run parameters.
    state : dict of ndarray, optional
        Dynamic arrays of a saved state (a checkpoint); by default the initial
        state of ``config.initial`` is built from ``config.seed``.

    Notes
    -----
    Discs are numbered by species: the ``config.species[0].count`` first are
    species 0, and so on.
    """

    def __init__(self, config: SimulationConfig, *, state: dict[str, np.ndarray] | None = None):
        self.config = config
        counts = [s.count for s in config.species]
        self.species = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
        diam = np.array([s.diameter for s in config.species])
        self.diameter = diam[self.species]
        self.radius = 0.5 * self.diameter
        self.mass = np.array([s.mass for s in config.species])[self.species]
        self.n = int(self.species.shape[0])
        self.n_species = len(counts)
        levels = build_levels(config.W, config.H, diam, cell_size=config.base_cell_size)
        self.levels = levels
        self.segments = segment_table(config)
        self.corners = corner_table(config)
        self.edges = np.asarray(config.boundaries, dtype=np.float64)
        fp = np.zeros(layout.N_FLOAT_PARAMS + self.n_species)
        fp[layout.P_MASS :] = [s.mass for s in config.species]
        fp[layout.P_W] = config.W
        fp[layout.P_H] = config.H
        fp[layout.P_WALL_H] = config.wall_height
        fp[layout.P_G] = config.g
        fp[layout.P_TG] = config.T_G
        fp[layout.P_ALPHA] = config.alpha
        fp[layout.P_TC] = config.t_c
        fp[layout.P_C0] = levels["c0"]
        fp[layout.P_THERMAL] = 1.0 if config.floor == "thermal" else 0.0
        fp[layout.P_VMIN] = (2.0 * config.g * REST_GAP) ** 0.5
        if config.floor == "vibrating":
            fp[layout.P_VIBRATING] = 1.0
            fp[layout.P_FA] = config.floor_amplitude
            fp[layout.P_FOMEGA] = 2.0 * math.pi * config.floor_frequency
            fp[layout.P_FE] = config.plate_restitution
        fp[layout.P_NSEG] = self.segments.shape[0]
        fp[layout.P_SEG] = fp.shape[0]
        fp[layout.P_NCORNER] = self.corners.shape[0]
        fp[layout.P_CORNER] = fp.shape[0] + self.segments.size
        fp[layout.P_COLS] = fp[layout.P_CORNER] + self.corners.size
        self.columns = column_table(self.segments, self.corners, float(levels["c0"]),
                                    int(levels["nx"]), 0.5 * float(np.max(diam)))
        self.fp = np.concatenate([fp, self.segments.ravel(), self.corners.ravel(),
                                  self.columns.ravel()])
        # the vibrating plate [a, w, e] as an argument of its own, None for a fixed
        # floor: the compiled loop is then specialised without any plate code
        self.plate = (np.array([fp[layout.P_FA], fp[layout.P_FOMEGA], fp[layout.P_FE]])
                      if config.floor == "vibrating" else None)
        self.grid = pack_grid(levels)
        # work space of the neighbour scans (the discs of the cells in reach)
        self._scratch = np.empty(self.n + 1, dtype=np.int64)
        # the engine's crossing record (see md/engine.py), drained after every call
        self._xt = np.empty(CROSSING_ROWS, dtype=np.float64)
        self._xd = np.empty((CROSSING_ROWS, 3), dtype=np.int64)
        self._xn = np.zeros(2, dtype=np.int64)
        self._crossings: list[tuple[np.ndarray, np.ndarray]] = []
        if state is None:
            self.state = self._initial_state()
        else:
            self.state = self._checked_state(state)

    # -- construction ----------------------------------------------------------------
    def _initial_state(self) -> dict[str, np.ndarray]:
        cfg = self.config
        if cfg.initial == "file":
            return self._state_from_file(cfg.initial_file)
        rng = np.random.default_rng(cfg.seed)
        half = float(self.edges[0]) if self.edges.size else 0.5 * cfg.W
        if cfg.initial == "segregated":
            # the paper's Fig. 1a: species 0 in box L (the first compartment), the
            # others in the rest of the box
            regions = [
                (0.0, half, 0.0, cfg.H) if s == 0 else (half, cfg.W, 0.0, cfg.H)
                for s in self.species
            ]
        else:
            regions = [(0.0, cfg.W, 0.0, cfg.H)] * self.n
        x, y = place_discs(self.radius, regions, cfg.W, cfg.H, cfg.wall_height, rng,
                           segments=self.segments)
        x, y = self._spatially_ordered(x, y)
        t0 = cfg.initial_velocity_temperature or cfg.T_G
        vx, vy = maxwell_velocities(self.mass, t0, rng)
        self.set_discs(x, y, vx, vy, rng=seed_state(cfg.seed, stream=1))
        return self.state

    def _state_from_file(self, path: str) -> dict[str, np.ndarray]:
        """Start from the final state of the run file ``path`` (time reset to 0)."""
        from granular_clock.errors import UserInputError
        from granular_clock.io import read_run

        source = read_run(path)
        final = source.final
        if final["x"].shape[0] != self.n or not (
            np.array_equal(final["species"], self.species)
            and np.array_equal(final["diameter"], self.diameter)
        ):
            raise UserInputError(
                f"initial_file {path!r} holds other discs ({final['x'].shape[0]} discs) than "
                f"this configuration ({self.n} discs of the given species)"
            )
        cfg = self.config
        x, y, r = final["x"], final["y"], self.radius
        tol = 1e-9
        inside = (x >= r - tol) & (x <= cfg.W - r + tol) & (y >= r - tol) & (y <= cfg.H - r + tol)
        clear = segment_distance(x, y, self.segments) >= r - tol
        if not np.all(inside) or not np.all(clear):
            raise UserInputError(
                f"the discs of initial_file {path!r} do not fit this box "
                f"(W={cfg.W}, H={cfg.H}, partitions {_describe(cfg)})"
            )
        # a stream of its own: a chain of runs through initial_file with one seed
        # must not replay the floor noise of the run it starts from
        collisions = int(source.timeseries["collisions"][-1]) if source.n_samples else 0
        self.set_discs(x, y, final["vx"], final["vy"],
                       rng=seed_state(cfg.seed, stream=2 + collisions))
        return self.state

    def _spatially_ordered(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Renumber the discs of each species along a Z-order curve of their cells.

        Neighbours in space then sit close in memory, which keeps the event loop's
        reads in cache for large systems (discs of a granular bed keep their
        neighbours for a long time).  Species stay in contiguous blocks.
        """
        c0 = float(self.levels["c0"])
        cx = np.minimum((x / c0).astype(np.int64), int(self.levels["nx"]) - 1)
        cy = np.minimum((y / c0).astype(np.int64), int(self.levels["ny"]) - 1)
        key = np.zeros_like(cx)
        for bit in range(21):
            key |= ((cx >> bit) & 1) << (2 * bit)
            key |= ((cy >> bit) & 1) << (2 * bit + 1)
        order = np.arange(self.n)
        for s in range(self.n_species):
            block = np.flatnonzero(self.species == s)
            order[block] = block[np.argsort(key[block], kind="stable")]
        return x[order], y[order]

    def set_discs(
        self,
        x: np.ndarray,
        y: np.ndarray,
        vx: np.ndarray,
        vy: np.ndarray,
        t: float = 0.0,
        *,
        rng: np.ndarray | None = None,
    ) -> None:
        """Replace every disc's position and velocity (shape [N] each) at time ``t``.

        Cells, events and the queue are rebuilt; collision counters, TC clocks and
        event counts start afresh; the random stream is kept unless ``rng`` (a
        uint64[4] state of ``granular_clock.md.rng``) is given. The caller is responsible for a
        valid (non-overlapping, inside the box) configuration.
        """
        state = empty_state(self.n, int(self.levels["n_cells"]))
        state["rng"][:] = self.state["rng"] if rng is None else rng
        fd = state["fdisc"]
        for col, value in ((layout.X, x), (layout.Y, y), (layout.VX, vx), (layout.VY, vy)):
            fd[:, col] = np.asarray(value, dtype=np.float64)
        fd[:, layout.T_LOCAL] = t
        fd[:, layout.RADIUS] = self.radius
        state["idisc"][:, layout.SPECIES] = self.species
        state["clock"][0] = t
        announce()  # the notice of a cold numba cache, if asked for (md/warmup.py)
        engine.initialise(float(t), fd, state["idisc"], state["heads"], state["tree"],
                          state["tree_t"], self.fp, self.grid, self._scratch, self.plate)
        self.state = state

    def _checked_state(self, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        expected = saved_shapes(self.n, int(self.levels["n_cells"]))
        for name, dtype in DYNAMIC_ARRAYS.items():
            if name not in state:
                raise FileFormatError(f"saved state lacks the array {name!r}")
            arr = np.asarray(state[name])
            if arr.dtype != np.dtype(dtype) or arr.shape != expected[name]:
                raise FileFormatError(
                    f"saved state array {name!r} has dtype {arr.dtype} and shape {arr.shape}, "
                    f"expected {np.dtype(dtype)} and {expected[name]}: it belongs to "
                    "another system or another engine version"
                )
        saved = {name: np.asarray(state[name]) for name in DYNAMIC_ARRAYS}
        column = layout.FDISC_NAMES.index
        if (
            not np.array_equal(saved["fdisc"][:, column("radius")], self.radius)
            or not np.array_equal(saved["fdisc"][:, column("mass")], self.mass)
            or not np.array_equal(saved["idisc"][:, layout.IDISC_NAMES.index("species")],
                                  self.species)
        ):
            raise FileFormatError("saved state holds other discs than the configuration")
        problem = check_cell_lists(saved, self._level_cells(saved["idisc"]))
        if problem is None:
            problem = _check_queue(saved)
        if problem is not None:
            raise FileFormatError(f"saved state is not usable: {problem}")
        return running_state(saved)

    def _level_cells(self, idisc: np.ndarray) -> np.ndarray:
        """Index in ``heads`` of the cell each disc of a saved ``idisc`` table
        belongs in (``cells.level_cell`` for every disc; -1 if its cell is off
        the grid)."""
        col = layout.IDISC_NAMES.index
        species = np.clip(idisc[:, col("species")], 0, self.n_species - 1)
        out = np.empty(idisc.shape[0], dtype=np.int64)
        level_cells(np.ascontiguousarray(idisc[:, col("cx")]),
                    np.ascontiguousarray(idisc[:, col("cy")]), species, self.grid, out)
        return out

    def disc(self, name: str) -> np.ndarray:
        """View of one per-disc column of the state (``"x"``, ``"counter"``, ...;
        names in ``granular_clock.md.layout``), shape [N]; ``"mass"`` is a
        read-only copy (masses are the species')."""
        if name == "mass":
            # the species' (the engine keeps no per-disc mass): a read-only copy
            mass = self.mass.copy()
            mass.flags.writeable = False
            return mass
        if name in layout.FDISC_NAMES:
            return self.state["fdisc"][:, layout.FDISC_COLUMNS[layout.FDISC_NAMES.index(name)]]
        if name in layout.IDISC_NAMES:
            return self.state["idisc"][:, layout.IDISC_COLUMNS[layout.IDISC_NAMES.index(name)]]
        raise KeyError(f"no per-disc column {name!r}")

    # -- running -----------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Current simulated time."""
        return float(self.state["clock"][0])

    @property
    def collisions(self) -> int:
        """Disc--disc collisions so far."""
        return int(self.state["counts"][0])

    @property
    def event_counts(self) -> dict[str, int]:
        """Events so far by kind (see ``EVENT_KINDS``)."""
        return {k: int(v) for k, v in zip(EVENT_KINDS, self.state["counts"], strict=True)}

    def advance(self, t_stop: float, max_collisions: int | None = None) -> bool:
        """Run until time ``t_stop`` or until ``max_collisions`` disc--disc collisions in
        total (not counting from now).  Returns ``True`` if the collision budget
        stopped it."""
        while True:
            status = self.step(t_stop, max_collisions)
            if status != STOPPED_BY_EVENTS:
                return status == STOPPED_BY_COLLISIONS

    def step(
        self, t_stop: float, max_collisions: int | None = None, max_events: int | None = None
    ) -> int:
        """One call into the compiled loop: run until time ``t_stop``, ``max_collisions``
        disc--disc collisions in total, or ``max_events`` more events of any kind,
        whichever comes first.

        Returns ``STOPPED_BY_TIME`` (0), ``STOPPED_BY_COLLISIONS`` (1) or ``STOPPED_BY_EVENTS`` (2;
        the clock is then at the last event, before ``t_stop``). The event budget bounds the wall
        time of the call whatever the dynamics, so a caller serves signals and progress in time.
        """
        if t_stop < self.time:
            raise ValueError(f"t_stop must be >= the current time {self.time}, got {t_stop}")
        big = np.iinfo(np.int64).max
        limit = big if max_collisions is None else int(max_collisions)
        events = big if max_events is None else int(max_events)
        s = self.state
        announce()  # the notice of a cold numba cache, if asked for (md/warmup.py)
        while True:
            status = int(engine.run_events(
                float(t_stop), limit, events, s["fdisc"], s["idisc"], s["heads"], s["tree"],
                s["tree_t"], s["rng"], s["counts"], s["clock"], self.fp, self.grid,
                self._scratch, self.edges, self._xt, self._xd, self._xn, self.plate,
            ))
            self._drain_crossings()
            if status != _STOPPED_BY_RECORD:
                return status
            events -= int(self._xn[1])

    def _drain_crossings(self) -> None:
        n = int(self._xn[0])
        if n:
            self._crossings.append((self._xt[:n].copy(), self._xd[:n].copy()))
            self._xn[0] = 0

    def take_crossings(self) -> dict[str, np.ndarray]:
        """The crossings recorded since the last call (and forgotten here): every
        passage of a disc's centre from one compartment to another, found when the
        disc's flight was next brought forward (see ``granular_clock.md.engine``).

        Returns ``t`` [k] (exact time, float64), ``disc``, ``species``, ``from`` and
        ``to`` [k] (int64), sorted by time.  Crossings since a disc's last event are
        not in it yet:
        [`pending_crossings`][granular_clock.md.simulation.Simulation.pending_crossings] gives them.
        """
        from granular_clock.md.crossings import join_records

        out = join_records(self._crossings, self.species)
        self._crossings = []
        return out

    def pending_crossings(self) -> dict[str, np.ndarray]:
        """The crossings made since each disc's last event, up to now (the engine
        records them at the disc's next event): same keys as
        [`take_crossings`][granular_clock.md.simulation.Simulation.take_crossings]."""
        from granular_clock.md.crossings import pending_crossings

        fd = self.state["fdisc"]
        return pending_crossings(fd[:, layout.X], fd[:, layout.VX], fd[:, layout.T_LOCAL],
                                 self.time, self.edges, self.species)

    # -- measuring ---------------------------------------------------------------------
    def observe(self) -> dict[str, np.ndarray]:
        """Observables now: ``occupancy`` [S, K] (fraction of each species in each
        compartment), ``n_left`` [S] (its first column), ``temperature`` [S],
        ``compartment_temperature`` [S, K] and ``mean_height`` [S, K] (NaN where a
        compartment holds none of a species)."""
        k = self.edges.shape[0] + 1
        occupancy = np.zeros((self.n_species, k))
        temperature = np.zeros(self.n_species)
        compartment_temperature = np.zeros((self.n_species, k))
        mean_height = np.zeros((self.n_species, k))
        engine.observe(
            self.time, self.state["fdisc"], self.state["idisc"], self.n_species,
            self.edges, self.config.g, self.fp[layout.P_MASS : layout.P_MASS + self.n_species],
            occupancy, temperature, compartment_temperature, mean_height,
        )
        return {"n_left": occupancy[:, 0].copy(), "occupancy": occupancy,
                "temperature": temperature, "compartment_temperature": compartment_temperature,
                "mean_height": mean_height}

    def floor_height(self, t: float | None = None) -> float:
        """Height of the floor at time ``t`` (default now): 0, or the vibrating
        plate's ``a sin(2 pi f t)``."""
        if self.config.floor != "vibrating":
            return 0.0
        t = self.time if t is None else t
        return float(plate_height(self.fp[layout.P_FA], self.fp[layout.P_FOMEGA], t))

    def snapshot(self) -> dict[str, np.ndarray]:
        """Positions and velocities of all discs now, shape [N] each."""
        out = np.empty((self.n, 4))
        engine.positions_at(self.time, self.state["fdisc"], self.config.g, out)
        return {k: out[:, c].copy() for c, k in enumerate(("x", "y", "vx", "vy"))}

    def final_arrays(self) -> dict[str, np.ndarray]:
        """The ``final`` group of a run file: snapshot plus diameter, mass, species."""
        out = self.snapshot()
        out["diameter"] = self.diameter.copy()
        out["mass"] = self.mass.copy()
        out["species"] = self.species.copy()
        return out

    def energy(self) -> dict[str, float]:
        """Kinetic and potential (``m g y``) energy now."""
        snap = self.snapshot()
        kinetic = 0.5 * float(np.sum(self.mass * (snap["vx"] ** 2 + snap["vy"] ** 2)))
        potential = float(np.sum(self.mass * self.config.g * snap["y"]))
        return {"kinetic": kinetic, "potential": potential, "total": kinetic + potential}

    def geometry_violations(self) -> dict[str, Any]:
        """Worst violations of the hard-core constraints now, in units of ``sigma1``.

        ``overlap``: largest ``(r_i + r_j) - |r_ij|`` over pairs (<= 0 if none);
        ``outside``: largest distance a disc pokes out of the box (above the
        ceiling, beside the side walls, below the floor where it is now);
        ``partition``: largest overlap of a disc with a partition segment.
        """
        snap = self.snapshot()
        x, y, r = snap["x"], snap["y"], self.radius
        cfg = self.config
        floor = self.floor_height()
        outside = float(np.max(np.concatenate(
            [r - x, x + r - cfg.W, r - (y - floor), y + r - cfg.H])))
        partition = (float(np.max(r - segment_distance(x, y, self.segments)))
                     if self.segments.size else -math.inf)
        overlap = _max_overlap(x, y, r)
        return {"overlap": overlap, "outside": outside, "partition": partition}

    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of the dynamic arrays, in their saved form (a checkpoint: see
        ``granular_clock.md.state``)."""
        return saved_state(self.state, self.mass)


def _check_queue(saved: dict[str, np.ndarray]) -> str | None:
    """``None`` if the saved event queue is the tournament tree of the discs' event
    times (it always is, bit for bit: every node holds the winner of its
    children), else what is wrong.  A damaged queue (a zeroed ``tree``) would
    otherwise send the loop round one disc for ever."""
    ev_t = np.ascontiguousarray(saved["fdisc"][:, layout.FDISC_NAMES.index("ev_t")])
    tree, tree_t = new_tree(ev_t.shape[0])
    if tree.shape != saved["tree"].shape:
        return f"the event queue has {saved['tree'].shape[0]} nodes, expected {tree.shape[0]}"
    tree_build(tree, tree_t, ev_t)
    if not (np.array_equal(tree, saved["tree"]) and np.array_equal(tree_t, saved["tree_t"])):
        return "the event queue (tree, tree_t) does not match the discs' events (damaged)"
    return None


def _max_overlap(x: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Largest pair overlap, by a sort-and-sweep in x (O(N log N) for our densities)."""
    order = np.argsort(x)
    xs, ys, rs = x[order], y[order], r[order]
    reach = 2.0 * float(rs.max())
    worst = -math.inf
    n = xs.shape[0]
    for k in range(n):
        hi = np.searchsorted(xs, xs[k] + reach, side="right")
        if hi > k + 1:
            d = np.hypot(xs[k + 1 : hi] - xs[k], ys[k + 1 : hi] - ys[k])
            worst = max(worst, float(np.max(rs[k] + rs[k + 1 : hi] - d)))
    return worst


def _describe(config: SimulationConfig) -> str:
    """The partition segments as ``x [bottom, top]`` (for error messages)."""
    parts = ", ".join(f"x={p.x:g} [{p.bottom:g}, {p.top:g}]" for p in config.layout)
    return parts or "none"
