"""Watch the clock tick: a live view of a running simulation and a replay of run
files in the browser (``granular-clock live``, ``granular-clock view``)."""
