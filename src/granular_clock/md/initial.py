"""Initial placement of discs: never overlapping, with a clear error when they do
not fit."""

from __future__ import annotations

import math

import numpy as np

from granular_clock.errors import UserInputError


class _Grid:
    """Hash grid for overlap checks during placement (cell side = largest diameter)."""

    def __init__(self, W: float, H: float, cell: float) -> None:
        self.cell = cell
        self.nx = max(1, int(W / cell) + 1)
        self.ny = max(1, int(H / cell) + 1)
        self.members: dict[tuple[int, int], list[int]] = {}

    def key(self, x: float, y: float) -> tuple[int, int]:
        return int(x / self.cell), int(y / self.cell)

    def add(self, i: int, x: float, y: float) -> None:
        self.members.setdefault(self.key(x, y), []).append(i)

    def near(self, x: float, y: float):
        kx, ky = self.key(x, y)
        for ix in range(kx - 1, kx + 2):
            for iy in range(ky - 1, ky + 2):
                yield from self.members.get((ix, iy), ())


def place_discs(
    radius: np.ndarray,
    regions: list[tuple[float, float, float, float]],
    W: float,
    H: float,
    wall_h: float,
    rng: np.random.Generator,
    max_attempts: int = 20000,
    *,
    segments: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Random sequential placement, biggest discs first.

    Parameters
    ----------
    radius : ndarray, shape [N]
        Disc radii.
    regions : list of (x0, x1, y0, y1), length N
        Box in which each disc's *whole* area must lie.
    W, H, wall_h : float
        Box size and partition height (discs never overlap the partition at
        ``x = W/2``).
    rng : numpy Generator
    segments : ndarray [n, 3], optional
        Partition segments ``(x, bottom, top)``
        ([`granular_clock.md.geometry`][granular_clock.md.geometry]) that discs never overlap,
        instead of the one given by ``wall_h``.

    Returns
    -------
    x, y : ndarray, shape [N]

    Raises
    ------
    UserInputError
        When a disc finds no free place after ``max_attempts`` tries.
    """
    n = radius.shape[0]
    _check_packing(radius, regions)
    x = np.full(n, np.nan)
    y = np.full(n, np.nan)
    grid = _Grid(W, H, 2.0 * float(radius.max()))
    order = np.argsort(-radius, kind="stable")
    if segments is None:
        segments = np.array([(0.5 * W, -math.inf, wall_h)] if wall_h > 0 else [],
                            dtype=np.float64).reshape(-1, 3)
    walls = [tuple(float(v) for v in row) for row in segments]
    for placed, i in enumerate(order):
        r = float(radius[i])
        x0, x1, y0, y1 = regions[i]
        lo_x, hi_x, lo_y, hi_y = x0 + r, x1 - r, y0 + r, y1 - r
        if lo_x > hi_x or lo_y > hi_y:
            raise UserInputError(
                f"a disc of diameter {2 * r} does not fit in its region "
                f"x in [{x0}, {x1}], y in [{y0}, {y1}]"
            )
        for _ in range(max_attempts):
            xi = rng.uniform(lo_x, hi_x)
            yi = rng.uniform(lo_y, hi_y)
            # the partition segments
            if any(math.hypot(xi - xs, max(yi - top, bottom - yi, 0.0)) < r
                   for xs, bottom, top in walls):
                continue
            ok = True
            for j in grid.near(xi, yi):
                if (xi - x[j]) ** 2 + (yi - y[j]) ** 2 < (r + radius[j]) ** 2:
                    ok = False
                    break
            if ok:
                x[i] = xi
                y[i] = yi
                grid.add(int(i), xi, yi)
                break
        else:
            raise UserInputError(
                f"could not place disc {placed + 1} of {n} (diameter {2 * r}) without "
                f"overlap after {max_attempts} tries: the discs do not fit; use a larger "
                f"box (W, H) or fewer/smaller discs"
            )
    return x, y


#: Coverage at which random sequential placement of equal discs jams (the
#: asymptotic RSA limit in 2-D, 0.5472; Hinrichsen, Feder and Jossang 1986):
#: no random placement gets past it, whatever the number of tries.
RSA_JAMMING = 0.5472
#: The same bound for a region holding discs of several sizes, placed biggest
#: first: small discs fill the gaps between big ones, so the limit is higher;
#: 0.70 is above what random placement of mixtures reaches in practice.
RSA_MIXTURE_BOUND = 0.70


def _check_packing(radius: np.ndarray, regions: list[tuple[float, float, float, float]]) -> None:
    """Refuse at once a region whose discs cover more than random placement can
    reach (it would otherwise fail only after minutes of tries)."""
    groups: dict[tuple[float, float, float, float], list[int]] = {}
    for i, region in enumerate(regions):
        groups.setdefault(tuple(float(v) for v in region), []).append(i)
    for (x0, x1, y0, y1), members in groups.items():
        area = (x1 - x0) * (y1 - y0)
        r = radius[members]
        covered = float(np.sum(math.pi * r**2))
        mixed = bool(np.ptp(r) > 0)
        bound = RSA_MIXTURE_BOUND if mixed else RSA_JAMMING
        if area > 0 and covered / area > bound:
            raise UserInputError(
                f"{len(members)} discs cover {covered / area:.0%} of their region "
                f"x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}]; random placement cannot "
                f"exceed about {bound:.0%}{' for a mixture' if mixed else ''}: the discs do "
                "not fit; use a larger box (W, H) or fewer/smaller discs"
            )


def maxwell_velocities(
    mass: np.ndarray, temperature: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Maxwellian velocities at ``temperature``, shape [N] each."""
    scale = np.sqrt(temperature / mass)
    return scale * rng.standard_normal(mass.shape[0]), scale * rng.standard_normal(mass.shape[0])
