"""The event-driven engine: geometry, event prediction, queue, the numba loop and
the Python :class:`Simulation` front."""
