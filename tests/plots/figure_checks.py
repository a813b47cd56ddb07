"""Checks of a drawn figure shared by the figure tests: no two texts overlap, no legend
entry without something drawn."""

from __future__ import annotations

import itertools

import numpy as np


def _texts(fig):
    """Every visible, non-empty text of ``fig`` (tick labels, axis labels, titles,
    annotations, legend texts) with its window extent, after a draw."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    out = []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not (lo - 1e-12 * abs(hi) <= tick.get_loc() <= hi + 1e-12 * abs(hi)):
                    continue
                for label in (tick.label1, tick.label2):
                    if label.get_visible() and label.get_text():
                        out.append(("tick", ax, label))
        for t in ax.texts:
            if t.get_visible() and t.get_text():
                out.append(("text", ax, t))
    from matplotlib.text import Text

    # Text's own extent: an Annotation's would include its arrow
    return [(kind, ax, t, Text.get_window_extent(t, renderer)) for kind, ax, t in out]


def overlapping_texts(fig, pad: float = 0.5):
    """Pairs ``(text, text)`` of ``fig`` whose bounding boxes overlap (by more than
    ``pad`` pixels each way): tick labels of one axis among themselves, tick labels of the
    x and y axes of one Axes, and any annotation or text against any other text."""
    texts = _texts(fig)
    bad = []
    for (k1, a1, t1, b1), (k2, a2, t2, b2) in itertools.combinations(texts, 2):
        if k1 == k2 == "tick" and a1 is not a2:
            continue  # neighbouring panels' tick labels: the layout's business
        w = min(b1.x1, b2.x1) - max(b1.x0, b2.x0)
        h = min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
        if w > pad and h > pad:
            bad.append((t1.get_text(), t2.get_text()))
    return bad


def _drawn(artist) -> bool:
    """Whether the artist behind a legend entry has anything on the canvas."""
    from matplotlib.container import Container
    from matplotlib.lines import Line2D

    if isinstance(artist, Container):
        return any(_drawn(a) for a in artist.get_children() if a is not None)
    if isinstance(artist, Line2D):
        x = np.asarray(artist.get_xdata(), dtype=float)
        y = np.asarray(artist.get_ydata(), dtype=float)
        return bool(np.any(np.isfinite(x) & np.isfinite(y)))
    return artist.get_visible()


def empty_legend_entries(fig):
    """Labels of the legend entries of ``fig`` whose label is empty or whose artist
    draws nothing (a line of NaN only)."""
    bad = []
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        shown = [t.get_text() for t in legend.get_texts()]
        handles, labels = ax.get_legend_handles_labels()
        for label in shown:
            if not label.strip():
                bad.append(label)
        for handle, label in zip(handles, labels, strict=True):
            if label in shown and not _drawn(handle):
                bad.append(label)
    return bad
