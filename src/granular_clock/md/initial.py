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
    check: bool = True,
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

    check : bool
        Refuse up front a region whose discs cover more than the placement
        reaches (`reachable_fraction`, `RSA_MIXTURE_BOUND`).

    Returns
    -------
    x, y : ndarray, shape [N]

    Raises
    ------
    UserInputError
        Before any try, when a region asks more than the placement reaches; or
        when a disc finds no free place after ``max_attempts`` tries.  Both name
        the packing fraction asked and the one reached.
    """
    n = radius.shape[0]
    if check:
        _check_packing(radius, regions, max_attempts)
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
            region = regions[i]
            area = (x1 - x0) * (y1 - y0)
            same = [j for j in range(n) if regions[j] == region]
            asked = float(np.sum(math.pi * radius[same] ** 2)) / area
            done = [j for j in same if not math.isnan(x[j])]
            reached = float(np.sum(math.pi * radius[done] ** 2)) / area
            raise UserInputError(
                f"could not place disc {placed + 1} of {n} (diameter {2 * r}) without "
                f"overlap after {max_attempts} tries: the discs placed in its region "
                f"x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}] reached a packing fraction "
                f"of {reached:.1%}, {asked:.1%} asked; the discs do not fit; use a larger "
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


#: The kinetics of random sequential placement near jamming (Pomeau 1980;
#: Swendsen 1981): the chance that a try lands in free space falls as
#: ``RSA_KINETICS * (RSA_JAMMING - theta)**3`` at coverage ``theta``.  Measured with
#: `place_discs` in a 100 x 185 region of discs of diameter 1 (free
#: fractions 0.018, 0.0037 and 0.00074 at coverages 0.41, 0.47 and 0.50; 12,000
#: discs, coverage 0.509, take 1.07e6 tries): 7, to within 10 %.
RSA_KINETICS = 7.0


def reachable_fraction(area: float, disc_area: float, max_attempts: int) -> float:
    """The coverage at which `place_discs` is expected to run out of tries
    in a region of ``area`` filled with equal discs of area ``disc_area``.

    A disc fails when its ``max_attempts`` tries all land on covered space, with
    probability ``exp(-max_attempts * phi(theta))`` at coverage ``theta`` (free
    fraction ``phi``, `RSA_KINETICS`); the reach is where the expected
    number of failures, ``area / disc_area`` times the integral of that
    probability over ``theta``, becomes 1.  Below `RSA_JAMMING`, and the
    closer to it the more tries a disc gets (0.52 for the paper's half box and
    20,000 tries).  A bounded region also loses a little at its walls, not
    counted here, so the estimate is on the generous side.
    """
    k = max_attempts * RSA_KINETICS
    per_theta = area / disc_area
    u = np.linspace(0.0, RSA_JAMMING, 4097)
    # failures expected beyond distance x from jamming: per_theta * int_x^J exp(-k u^3) du
    density = np.exp(-k * u**3)
    tail = np.concatenate([np.cumsum((density[1:] + density[:-1])[::-1])[::-1], [0.0]])
    tail *= 0.5 * (u[1] - u[0]) * per_theta
    below = np.flatnonzero(tail >= 1.0)
    if below.size == 0:  # fewer discs than could ever fail: jamming itself
        return RSA_JAMMING
    return float(RSA_JAMMING - u[below[-1]])


def _check_packing(radius: np.ndarray, regions: list[tuple[float, float, float, float]],
                   max_attempts: int = 20000) -> None:
    """Refuse at once a region whose discs cover more than random placement
    reaches (it would otherwise fail only after minutes of tries): for equal
    discs the estimate of `reachable_fraction`, for a mixture
    `RSA_MIXTURE_BOUND`."""
    groups: dict[tuple[float, float, float, float], list[int]] = {}
    for i, region in enumerate(regions):
        groups.setdefault(tuple(float(v) for v in region), []).append(i)
    for (x0, x1, y0, y1), members in groups.items():
        area = (x1 - x0) * (y1 - y0)
        r = radius[members]
        covered = float(np.sum(math.pi * r**2))
        mixed = bool(np.ptp(r) > 0)
        if area <= 0:
            continue
        if mixed:
            bound = RSA_MIXTURE_BOUND
        else:
            bound = reachable_fraction(area, math.pi * float(r[0]) ** 2, max_attempts)
        if covered / area > bound:
            raise UserInputError(
                f"{len(members)} discs cover {covered / area:.0%} of their region "
                f"x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}] (the packing fraction "
                f"asked); random placement reaches about {bound:.1%}"
                + (" for a mixture" if mixed else f" there with {max_attempts} tries a disc")
                + ": the discs do not fit; use a larger box (W, H) or fewer/smaller discs"
            )


def maxwell_velocities(
    mass: np.ndarray, temperature: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Maxwellian velocities at ``temperature``, shape [N] each."""
    scale = np.sqrt(temperature / mass)
    return scale * rng.standard_normal(mass.shape[0]), scale * rng.standard_normal(mass.shape[0])
