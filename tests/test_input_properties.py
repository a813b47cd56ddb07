"""Property-based tests of the input seams: whatever a TOML file or the flags of
``granular-clock simulate`` hold, the result is a configuration or one line
(:class:`UserInputError`, or argparse's one-line error with exit status 2), never
a traceback or a hang.  Parsing and validation only (no run), each example under
a deadline; a handful of tiny runs at the end."""

import contextlib
import io
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granular_clock.cli import build_parser, main
from granular_clock.config import SimulationConfig
from granular_clock.errors import UserInputError
from granular_clock.io.preflight import size_warning
from granular_clock.md.commands import config_from_args

# derandomized: the same examples on every run (a failure is reproducible, CI is not a
# lottery); the deadline bounds each example generously for a busy 2-core machine
FAST = settings(max_examples=150, deadline=10_000, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

#: Numbers where the seams are: overflow, float resolution, int64, signs, zero.
EDGE_FLOATS = [0.0, -0.0, 1e-320, 1e-300, 1e-16, 1e-12, 1e-9, 0.5, 1.0, 8.0, 185.0, 1e6, 1e7,
               1e15, 1e100, 1e290, 1e308, -1.0, math.inf, -math.inf, math.nan]
EDGE_INTS = [0, 1, -1, 2, 7, 500, 12500, 2**31, 2**53 + 1, 2**63 - 1, 2**63, 2**64, 2**65,
             10**30]

numbers = st.one_of(st.sampled_from(EDGE_FLOATS), st.floats(allow_nan=True),
                    st.sampled_from(EDGE_INTS), st.integers(min_value=-(2**70), max_value=2**70))
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=8))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3), max_leaves=6)

build_parser()  # load the command modules once, outside the examples' deadline

KEYS = [f.name for f in SimulationConfig.__dataclass_fields__.values()
        if f.name not in ("species", "partitions")]


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return '"' + value.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    return "[" + ", ".join(_toml(v) for v in value) + "]"


species_tables = st.lists(
    st.dictionaries(st.sampled_from(["name", "count", "diameter", "mass", "colour"]), values,
                    max_size=5),
    max_size=3)


def _accepted_or_one_line(load) -> SimulationConfig | None:
    try:
        config = load()
    except UserInputError as exc:
        assert str(exc) and "\n" not in str(exc)
        return None
    assert isinstance(config, SimulationConfig)
    warning = size_warning(config)
    assert warning is None or "\n" not in warning
    return config


@FAST
@given(top=st.dictionaries(st.sampled_from(KEYS), values, max_size=6), species=species_tables)
def test_any_toml_table_gives_a_config_or_one_line(tmp_path_factory, top, species):
    lines = [f"{key} = {_toml(value)}" for key, value in top.items()]
    for table in species:
        lines.append("[[species]]")
        lines += [f"{key} = {_toml(value)}" for key, value in table.items()]
    path = tmp_path_factory.mktemp("toml") / "c.toml"
    path.write_text("\n".join(lines) + "\n")
    _accepted_or_one_line(lambda: SimulationConfig.from_toml(path))


edge_numbers = st.one_of(st.sampled_from(EDGE_FLOATS), st.sampled_from(EDGE_INTS))


@FAST
@given(top=st.dictionaries(st.sampled_from(KEYS), edge_numbers, min_size=1, max_size=4))
def test_edge_numbers_in_any_key_give_a_config_or_one_line(top):
    """Only the numbers at the seams, so each example is likely to hit one."""
    _accepted_or_one_line(lambda: SimulationConfig.from_dict(top))


@FAST
@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=200)))
def test_any_file_contents_give_a_config_or_one_line(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("toml") / "c.toml"
    path.write_bytes(text if isinstance(text, bytes)
                     else text.encode("utf-8", errors="surrogatepass"))
    _accepted_or_one_line(lambda: SimulationConfig.from_toml(path))


FLAGS = ["--gamma", "--alpha", "--duration", "--collisions", "--seed", "--t-c", "--W", "--H",
         "--size-ratio", "--n-small", "--n-big", "--sample-interval", "--snapshot-interval",
         "--checkpoint-interval", "--initial", "--floor", "--compartments",
         "--partition-height", "--floor-amplitude", "--floor-frequency",
         "--floor-restitution", "--log-interval"]
words = st.one_of(st.sampled_from(EDGE_FLOATS).map(repr), st.sampled_from(EDGE_INTS).map(str),
                  st.sampled_from(["nan", "inf", "-inf", "1e309", "0x10", "1_000", "", "-",
                                   "random", "vibrating", "elastic", "thermal", "segregated"]),
                  st.text(max_size=6))


@FAST
@given(pairs=st.lists(st.tuples(st.sampled_from(FLAGS), words), max_size=6))
def test_any_simulate_flags_give_a_config_or_one_line(pairs):
    argv = ["simulate"]
    for flag, word in pairs:
        argv.append(f"{flag}={word}")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:
            assert exc.code == 2
            lines = err.getvalue().splitlines()
            assert 1 <= len(lines) <= 2 and lines[0].startswith("granular-clock simulate: "
                                                                 "error: ")
            return
    _accepted_or_one_line(lambda: config_from_args(args))


TINY = ["--n-small", "20", "--n-big", "4", "--size-ratio", "3", "--W", "24", "--H", "24",
        "--quiet"]


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(gamma=st.sampled_from(["0.01", "0.58", "5", "1e4", "1e308", "-1"]),
       alpha=st.sampled_from(["0.5", "1", "0.95", "1.5"]),
       seed=st.sampled_from(["0", "7", str(2**63 - 1), str(2**64)]))
def test_a_few_tiny_runs_end_or_give_one_line(tmp_path_factory, gamma, alpha, seed):
    out = tmp_path_factory.mktemp("run") / "r.h5"
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main(["simulate", *TINY, "--gamma", gamma, "--alpha", alpha, "--seed", seed,
                       "--collisions", "200", "--duration", "50", "--out", str(out)])
    text = err.getvalue()
    assert "Traceback" not in text
    if status == 0:
        assert out.exists() and text == ""
    else:
        assert status == 2 and len(text.splitlines()) == 1, text


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(pytest.main([__file__]))
