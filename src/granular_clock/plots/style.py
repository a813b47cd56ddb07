"""Axis labels in the package's reduced units, and log axes whose tick labels do not collide.

The reduced units (``granular_clock.units``): lengths in ``sigma_1`` (the small disc's
diameter), masses in ``m``, times in ``sqrt(sigma_1/g)``, energies and granular
temperatures in ``m g sigma_1``.  A labelled axis reads ``quantity / unit`` in mathtext,
e.g. ``TIME`` is ``$t\\ /\\ \\sqrt{\\sigma_1/g}$``; a quantity without a unit (a fraction,
``gamma``) is named without one.

[`log_axis`][granular_clock.plots.style.log_axis] replaces matplotlib's default ticks of a log
axis spanning about one decade or less: the default labels the minor ticks (``2 x 10^-1``,
``3 x 10^-1``, ``4 x 10^-1``, ...) in scientific notation, wide labels close together that
overlap.  Instead the major ticks are placed at ``1, 2, 3, 4, 5, 6, 8 x 10^k``, or ``1, 2, 3,
5``, or ``1, 2, 5``, or ``1, 3``, or decades only, or every n-th decade: the densest of these
that gives at most ``max_ticks`` ticks in the axis's range with room for each label beside its
neighbours (the labels' sizes estimated from their characters and the font size, against the
axis's length before the layout shrinks it, taken as 70 % of it); they are labelled as plain
numbers between 1e-3 and 1e4 (``0.2``, ``0.005``), and the minor ticks carry no label.
"""

from __future__ import annotations

import math
from typing import Any

#: time axis of the simulation
TIME = r"$t\ /\ \sqrt{\sigma_1/g}$"
#: a period of the simulation's clock
PERIOD = r"$T\ /\ \sqrt{\sigma_1/g}$"
#: the driving (floor temperature ``T_G = gamma m g H``), a pure number
GAMMA = r"$\gamma$ (driving)"
#: a length
LENGTH_UNIT = r"\sigma_1"
#: a granular temperature or energy
TEMPERATURE_UNIT = r"m\,g\,\sigma_1"

_SUBS = ((1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0), (1.0, 2.0, 3.0, 5.0), (1.0, 2.0, 5.0),
         (1.0, 3.0), (1.0,))

#: share of an Axes' size at which its ticks are chosen that it keeps once laid out
#: (constrained layout shrinks an Axes to make room for labels and colour bars)
_LAYOUT_SHRINK = 0.7


def _label_extent(label: str, fontsize: float, along_x: bool) -> float:
    """Rough extent in inches of a tick label along its axis: its width on an x axis
    (0.62 em a character, mathtext markup not counted), its height on a y axis."""
    if not along_x:
        return 1.3 * fontsize / 72.0
    shown = label.replace(r"\times", "x").replace("$", "").replace("{", "").replace("}", "")
    return 0.62 * fontsize / 72.0 * len(shown)


def log_ticks(lo: float, hi: float, max_ticks: int = 6, *, length: float | None = None,
              fontsize: float = 10.0, along_x: bool = True) -> list[float]:
    """Tick positions of a log axis over ``[lo, hi]`` (either order, both > 0): the
    densest of ``1, 2, 3, 4, 5, 6, 8 x 10^k``, ``1, 2, 3, 5 x 10^k``, ``1, 2, 5 x 10^k``,
    ``1, 3 x 10^k``, ``10^k``, every second, third, ... decade, with at most ``max_ticks``
    ticks in the range and, if ``length`` (the axis's length in inches) is given, room
    between neighbours for their labels
    ([`tick_label`][granular_clock.plots.style.tick_label] at ``fontsize`` points: widths on
    an x axis, heights on a y axis, ``along_x``).  Never fewer than one tick: the first of
    the densest set where no two fit, and in a range with no such value inside, the
    ``1, 2, 5`` value nearest its middle."""
    lo, hi = sorted((float(lo), float(hi)))
    if not (lo > 0 and math.isfinite(hi)):
        return []
    k0, k1 = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    span = math.log10(hi / lo)

    def fits(ticks: list[float]) -> bool:
        if not 1 <= len(ticks) <= max_ticks:
            return False
        if length is None or len(ticks) < 2 or span <= 0:
            return True
        size = [_label_extent(tick_label(v), fontsize, along_x) for v in ticks]
        for i in range(len(ticks) - 1):
            gap = math.log10(ticks[i + 1] / ticks[i]) / span * length
            if gap < 0.5 * (size[i] + size[i + 1]) + 0.4 * fontsize / 72.0:
                return False
        return True

    def inside(cand: list[float]) -> list[float]:
        return [v for v in cand if lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9)]

    crowded: list[float] = []  # the densest candidate with a tick in the range
    for subs in _SUBS:
        ticks = inside([s * 10.0**k for k in range(k0, k1 + 1) for s in subs])
        crowded = crowded or ticks
        if fits(ticks):
            return ticks
    for step in range(2, max(k1 - k0, 2) + 1):
        ticks = inside([10.0**k for k in range(math.ceil(k0 / step) * step, k1 + 1, step)])
        if fits(ticks):
            return ticks
    if crowded:  # too little room for two labels: one tick
        return crowded[:1]
    mid = math.sqrt(lo * hi)
    cand = [s * 10.0**k for k in range(k0 - 1, k1 + 1) for s in (1.0, 2.0, 5.0)]
    return [min(cand, key=lambda v: abs(math.log(v / mid)))]


def tick_label(v: float) -> str:
    """A tick value as a plain number (``0.2``, ``1``, ``0.005``, ``20``) between 1e-3 and
    1e4, in mathtext scientific notation (``$2\\times10^{-5}$``) outside."""
    if v == 0 or 1e-3 <= abs(v) < 1e4:
        return f"{v:g}"
    e = math.floor(math.log10(abs(v)))
    m = v / 10.0**e
    if abs(m - round(m)) < 1e-9 and round(m) == 1:
        return rf"$10^{{{e}}}$"
    return rf"${m:g}\times10^{{{e}}}$"


def _axis_length(ax: Any, name: str) -> float:
    """Length in inches of ``ax``'s x or y axis as laid out so far, times the share it
    keeps after a constrained layout (``_LAYOUT_SHRINK``)."""
    box = ax.get_position()
    w, h = ax.figure.get_size_inches()
    return _LAYOUT_SHRINK * (box.width * w if name == "x" else box.height * h)


def _tick_fontsize(axis: Any) -> float:
    """Font size in points of ``axis``'s tick labels."""
    return float(axis.get_major_ticks()[0].label1.get_fontsize())


def log_axis(ax: Any, which: str = "x", max_ticks: int = 6) -> None:
    """Put ``ax``'s ``which`` axis (``"x"``, ``"y"``, or ``"both"``) on a log scale with
    the ticks of [`log_ticks`][granular_clock.plots.style.log_ticks] over its present view
    limits (call it after the data are drawn and the limits set), labelled with
    [`tick_label`][granular_clock.plots.style.tick_label]; minor ticks unlabelled."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, NullFormatter

    for name in ("x", "y") if which == "both" else (which,):
        axis = ax.xaxis if name == "x" else ax.yaxis
        if axis.get_scale() != "log":
            (ax.set_xscale if name == "x" else ax.set_yscale)("log")
        lo, hi = (ax.get_xlim() if name == "x" else ax.get_ylim())
        ticks = log_ticks(lo, hi, max_ticks, length=_axis_length(ax, name),
                          fontsize=_tick_fontsize(axis), along_x=name == "x")
        axis.set_major_locator(FixedLocator(ticks))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos: tick_label(v)))
        axis.set_minor_locator(LogLocator(subs=tuple(range(2, 10))))
        axis.set_minor_formatter(NullFormatter())
        # the limits stay where the data put them (a FixedLocator does not move them)
        (ax.set_xlim if name == "x" else ax.set_ylim)(lo, hi)


def log_colorbar(colorbar: Any, max_ticks: int = 6) -> None:
    """The ticks of [`log_ticks`][granular_clock.plots.style.log_ticks] on the long axis of
    a colour bar of a ``LogNorm``, labelled as by [`log_axis`][granular_clock.plots.style.log_axis];
    minor ticks unlabelled."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    norm = colorbar.norm
    name = "y" if colorbar.orientation == "vertical" else "x"
    axis = colorbar.ax.yaxis if name == "y" else colorbar.ax.xaxis
    colorbar.set_ticks(log_ticks(norm.vmin, norm.vmax, max_ticks,
                                 length=_axis_length(colorbar.ax, name),
                                 fontsize=_tick_fontsize(axis), along_x=name == "x"))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: tick_label(v)))
    axis.set_minor_formatter(NullFormatter())
