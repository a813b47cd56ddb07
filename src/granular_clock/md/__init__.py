"""The event-driven engine: geometry, event prediction, queue, the numba loop and
the Python [`Simulation`][granular_clock.md.simulation.Simulation] front."""
