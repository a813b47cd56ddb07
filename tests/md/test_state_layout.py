"""The packed per-disc rows: columns, alignment and the saved form."""

import numpy as np

from granular_clock.config import SimulationConfig
from granular_clock.md import layout
from granular_clock.md.simulation import Simulation
from granular_clock.md.state import aligned_array, running_state, saved_state


def _bytes(col, size):
    return set(range(col * size, (col + 1) * size))


def test_columns_are_distinct_and_fit_in_a_row():
    floats = [c for c in layout.FDISC_COLUMNS if c is not None]  # (mass: the species')
    ints = list(layout.IDISC_COLUMNS)
    assert len(set(floats)) == len(floats) and len(set(ints)) == len(ints)
    taken: set[int] = set()
    for c in floats:
        assert not taken & _bytes(c, 8)
        taken |= _bytes(c, 8)
    for c in ints:
        assert not taken & _bytes(c, 4)
        taken |= _bytes(c, 4)
    assert max(taken) < layout.ROW * 8
    # what a neighbour scan reads of a candidate is one cache line
    scan = _bytes(layout.X, 8) | _bytes(layout.Y, 8) | _bytes(layout.VX, 8) | _bytes(
        layout.VY, 8) | _bytes(layout.T_LOCAL, 8) | _bytes(layout.RADIUS, 8) | _bytes(
        layout.NXT, 4) | _bytes(layout.COUNTER, 4)
    assert {b // layout.ROW_ALIGN for b in scan} == {0}
    assert layout.ROW * 8 == 2 * layout.ROW_ALIGN


def test_rows_start_on_cache_lines_and_views_share_memory():
    sim = Simulation(SimulationConfig(duration=1.0))
    fd, idd = sim.state["fdisc"], sim.state["idisc"]
    assert fd.ctypes.data == idd.ctypes.data
    assert fd.ctypes.data % layout.ROW_ALIGN == 0
    assert fd.strides[0] == layout.ROW * 8
    assert idd.dtype == np.int32 and idd.shape == (sim.n, 2 * layout.ROW)
    fd[3, layout.X] = 1.25
    assert idd[3, 2 * layout.X : 2 * layout.X + 2].view(np.float64)[0] == 1.25


def test_large_arrays_start_on_huge_pages():
    a = aligned_array((3 << 20,), np.int64, -1)
    assert a.ctypes.data % (2 << 20) == 0
    assert np.all(a == -1)


def test_saved_form_round_trips_bit_for_bit():
    sim = Simulation(SimulationConfig(duration=1.0, seed=4))
    sim.advance(20.0)
    saved = saved_state(sim.state, sim.mass)
    assert saved["fdisc"].shape == (sim.n, layout.NF)
    assert saved["idisc"].shape == (sim.n, layout.NI)
    np.testing.assert_array_equal(saved["fdisc"][:, layout.FDISC_NAMES.index("x")],
                                  sim.disc("x"))
    again = saved_state(running_state(saved), sim.mass)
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


def test_counters_wrap_at_32_bits_and_stay_comparable():
    """Counters are compared for equality only: a saved counter past 2**31 loads
    as its 32-bit wrap and the run goes on (stale events still recognised)."""
    cfg = SimulationConfig(duration=1.0, seed=8)
    a = Simulation(cfg)
    a.advance(5.0)
    saved = a.state_dict()
    col = layout.IDISC_NAMES.index("counter")
    pcol = layout.IDISC_NAMES.index("ev_pcount")
    qcol = layout.IDISC_NAMES.index("pair_pcount")
    shift = np.int64(3 * 2**32)  # a multiple of 2**32: the same 32-bit values
    for c in (col, pcol, qcol):
        saved["idisc"][:, c] += shift
    b = Simulation(cfg, state=saved)
    a.advance(15.0)
    b.advance(15.0)
    assert a.state_dict()["fdisc"].tobytes() == b.state_dict()["fdisc"].tobytes()


def _corrupted(saved, name, disc, value):
    out = {k: v.copy() for k, v in saved.items()}
    out["idisc"][disc, layout.IDISC_NAMES.index(name)] = value
    return out


def test_saved_states_with_broken_cell_lists_are_refused():
    """The engine follows the links without checking them, so a resume checks
    them first: a loop, a link out of range, a disc listed in another cell or
    in none all stop with a FileFormatError."""
    import pytest

    from granular_clock.errors import FileFormatError

    cfg = SimulationConfig(duration=1.0, seed=9)
    sim = Simulation(cfg)
    sim.advance(3.0)
    saved = sim.state_dict()
    Simulation(cfg, state=saved)  # intact: accepted
    nxt = saved["idisc"][:, layout.IDISC_NAMES.index("nxt")]
    member = int(np.flatnonzero(nxt >= 0)[0])  # a disc with a successor
    cx = saved["idisc"][member, layout.IDISC_NAMES.index("cx")]
    for broken in (
        _corrupted(saved, "nxt", member, member),  # a loop
        _corrupted(saved, "nxt", member, sim.n + 5),  # out of range
        _corrupted(saved, "prv", int(nxt[member]), -1),  # a back link lost
        _corrupted(saved, "cx", member, (cx + 3) % sim.levels["nx"]),  # another cell
    ):
        with pytest.raises(FileFormatError):
            Simulation(cfg, state=broken)
    lost = {k: v.copy() for k, v in saved.items()}
    lost["heads"][np.flatnonzero(lost["heads"] >= 0)[0]] = -1  # a whole list dropped
    with pytest.raises(FileFormatError):
        Simulation(cfg, state=lost)


def test_mass_column_is_the_species_and_read_only():
    sim = Simulation(SimulationConfig(duration=1.0))
    mass = sim.disc("mass")
    np.testing.assert_array_equal(mass, sim.mass)
    assert not mass.flags.writeable
    saved = sim.state_dict()
    np.testing.assert_array_equal(saved["fdisc"][:, layout.FDISC_NAMES.index("mass")], sim.mass)
