"""The packed per-disc rows: columns, alignment and the saved form."""

import numpy as np

from granular_clock.config import SimulationConfig
from granular_clock.md import layout
from granular_clock.md.simulation import Simulation
from granular_clock.md.state import aligned_array, running_state, saved_state


def test_columns_are_distinct_and_fit_in_a_row():
    floats = set(layout.FDISC_COLUMNS)
    ints = set(layout.IDISC_COLUMNS)
    assert len(floats) == layout.NF and len(ints) == layout.NI
    assert not floats & ints
    assert max(floats | ints) < layout.ROW
    # what a neighbour scan reads of a candidate is one cache line
    scan = {layout.X, layout.Y, layout.VX, layout.VY, layout.T_LOCAL, layout.RADIUS,
            layout.NXT, layout.COUNTER}
    assert {c * 8 // layout.ROW_ALIGN for c in scan} == {0}
    assert layout.ROW * 8 % layout.ROW_ALIGN == 0


def test_rows_start_on_cache_lines_and_views_share_memory():
    sim = Simulation(SimulationConfig(duration=1.0))
    fd, idd = sim.state["fdisc"], sim.state["idisc"]
    assert fd.ctypes.data == idd.ctypes.data
    assert fd.ctypes.data % layout.ROW_ALIGN == 0
    assert fd.strides[0] == layout.ROW * 8
    fd[3, layout.X] = 1.25
    assert idd[3, layout.X] == np.float64(1.25).view(np.int64)


def test_large_arrays_start_on_huge_pages():
    a = aligned_array((3 << 20,), np.int64, -1)
    assert a.ctypes.data % (2 << 20) == 0
    assert np.all(a == -1)


def test_saved_form_round_trips_bit_for_bit():
    sim = Simulation(SimulationConfig(duration=1.0, seed=4))
    sim.advance(20.0)
    saved = saved_state(sim.state)
    assert saved["fdisc"].shape == (sim.n, layout.NF)
    assert saved["idisc"].shape == (sim.n, layout.NI)
    np.testing.assert_array_equal(saved["fdisc"][:, layout.FDISC_NAMES.index("x")],
                                  sim.disc("x"))
    again = saved_state(running_state(saved))
    for name, arr in saved.items():
        assert arr.dtype == again[name].dtype
        assert arr.tobytes() == again[name].tobytes(), name


def test_resumed_saved_state_continues_the_same_trajectory():
    cfg = SimulationConfig(duration=1.0, seed=6)
    a = Simulation(cfg)
    a.advance(10.0)
    b = Simulation(cfg, state=a.state_dict())
    a.advance(30.0)
    b.advance(30.0)
    assert a.state_dict()["fdisc"].tobytes() == b.state_dict()["fdisc"].tobytes()
