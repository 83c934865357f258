"""Fuzzing of the text and array inputs (hypothesis; docs/robustness.md): the configuration parser,
terrain knots and CSV text, transitions files and build checkpoints. Whatever the input, the result
is a valid object or a ValueError naming the problem: never a crash, a hang or a silent NaN.
Bounded so the whole file runs in a few seconds; CGOPT_FUZZ_EXAMPLES=n runs n examples per test."""

import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cgopt

EXAMPLES = int(os.environ.get("CGOPT_FUZZ_EXAMPLES", "150"))
fuzz = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# --- the configuration parser ---------------------------------------------------------------------

DEFAULTS = cgopt.Config.parse("").to_ini(every_key=True)  # every key, the options too
SECTIONS = re.findall(r"^\[(\w+)\]$", DEFAULTS, re.M)
KEYS = {}  # section -> [key]
for block in DEFAULTS.split("\n["):
    name = block.lstrip("[").split("]", 1)[0]
    KEYS[name] = re.findall(r"^(\w+) = ", block, re.M)

numbers = st.one_of(
    st.integers(-(10**20), 10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(
        [
            "0",
            "-0",
            "1e308",
            "1e309",
            "-1e400",
            "nan",
            "inf",
            "-inf",
            "0x10",
            "1e-320",
            "9.3e18",
            "2e9",
            "1.5",
            " 7 ",
            "",
            "1,2",
            "٣",
            "1_000",
        ]
    ),
)
words = st.sampled_from(
    [
        "flat",
        "slope",
        "preset",
        "csv",
        "rough",
        "steps",
        "stairs",
        "gaps",
        "odeint",
        "cvode",
        "jacobi",
        "modified_pi",
        "mpi",
        "gauss_seidel",
        "fixed",
        "n_step",
        "best_node",
        "auto",
        "none",
        "given",
        "policy_nearest",
        "value_lookahead",
        "/nonexistent.csv",
    ]
)
junk = st.text(st.characters(blacklist_categories=("Cs",)), max_size=30)


@st.composite
def ini_lines(draw):
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return "[" + draw(st.one_of(st.sampled_from(SECTIONS), junk)) + "]"
    if kind == 1:
        return draw(junk)
    if kind == 2:
        return draw(st.sampled_from([";", "#"])) + draw(junk)
    section = draw(st.sampled_from(SECTIONS))
    key = draw(st.one_of(st.sampled_from(KEYS[section]), junk))
    value = draw(st.one_of(numbers, words, junk))
    sep = draw(st.sampled_from([" = ", "=", ": ", " =  "]))
    return f"{key}{sep}{value}"


@st.composite
def ini_texts(draw):
    lines, current = [], None
    for line in draw(st.lists(ini_lines(), max_size=25)):
        if line.startswith("[") and line.endswith("]"):
            current = line
        elif current is None and draw(st.booleans()):
            current = "[" + draw(st.sampled_from(SECTIONS)) + "]"
            lines.append(current)
        lines.append(line)
    return draw(st.sampled_from(["\n", "\r\n"])).join(lines)


def parse_or_config_error(text):
    try:
        c = cgopt.Config.parse(text, "fuzz.ini")
    except cgopt.ConfigError as e:
        assert str(e), "an error without a message"
        assert isinstance(e, ValueError)
        return None
    # A configuration that parses writes out a resolved text that parses to the same thing.
    resolved = c.to_ini()
    assert cgopt.Config.parse(resolved, "resolved.ini").to_ini() == resolved
    return c


@pytest.mark.slow
@fuzz
@given(ini_texts())
def test_the_config_parser_accepts_or_names_the_problem(text):
    parse_or_config_error(text)


@fuzz
@given(st.text(max_size=400))
def test_the_config_parser_survives_arbitrary_text(text):
    parse_or_config_error(text)


@fuzz
@given(st.binary(max_size=400))
def test_the_config_parser_survives_arbitrary_bytes(data):
    parse_or_config_error(data)  # bytes reach the parser as they are


@fuzz
@given(section=st.sampled_from(SECTIONS), value=st.one_of(numbers, words, junk), data=st.data())
def test_every_key_takes_any_value_or_names_itself(section, value, data):
    key = data.draw(st.sampled_from(KEYS[section]))
    try:
        cgopt.Config.parse(f"[{section}]\n{key} = {value}\n", "one.ini")
    except cgopt.ConfigError as e:
        assert "one.ini" in str(e)


def test_very_long_lines_and_many_lines_are_handled():
    for text in (
        "[model]\nm = " + "1" * 10000 + "\n",
        "[model]\n" + "m = 2\n" * 20000,
        "[" * 5000,
        "x" * 100000,
        "[model]\n" + "\n" * 100000 + "m = 2\n",
        "\0" * 100,
    ):
        parse_or_config_error(text)


# --- terrain input ------------------------------------------------------------------------------------

wild = st.floats(allow_nan=True, allow_infinity=True)
tame = st.floats(-10.0, 10.0)


def check_terrain(t):
    """A terrain that was accepted answers finite heights over a period."""
    x = np.linspace(0.0, t.period, 57)
    h = t.height(x)
    assert np.all(np.isfinite(h)), (t, h)
    assert np.all(np.isfinite(t.slope_at(x)))
    assert t.period > 0


@fuzz
@given(
    xs=st.lists(st.one_of(tame, wild), max_size=8),
    hs=st.lists(st.one_of(tame, wild), max_size=8),
    period=st.one_of(st.floats(0.1, 20.0), wild),
    grade=st.one_of(st.floats(-1, 1), wild),
    gaps=st.lists(st.tuples(st.one_of(tame, wild), st.one_of(tame, wild)), max_size=3),
    steps=st.lists(st.tuples(st.one_of(tame, wild), st.one_of(tame, wild)), max_size=3),
)
def test_terrain_from_random_knots_is_valid_or_a_value_error(xs, hs, period, grade, gaps, steps):
    try:
        t = cgopt.Terrain.from_knots(xs, hs, period, grade, gaps, steps)
    except ValueError as e:
        assert str(e).startswith("terrain:")
        return
    check_terrain(t)


@fuzz
@given(n=st.integers(1, 12), data=st.data())
def test_terrain_from_sorted_knots_with_extreme_heights(n, data):
    xs = np.sort(np.unique(np.concatenate([[0.0], data.draw(st.lists(st.floats(0.0, 6.99), max_size=n))])))
    hs = data.draw(st.lists(st.floats(-1e308, 1e308), min_size=len(xs), max_size=len(xs)))
    try:
        t = cgopt.Terrain.from_knots(xs.tolist(), hs, 7.0)
    except ValueError:
        return
    check_terrain(t)


@st.composite
def csv_lines(draw):
    num = st.one_of(tame.map(repr), numbers)
    kind = draw(st.integers(0, 7))
    if kind <= 2:
        return f"{draw(num)},{draw(num)}"
    if kind == 3:
        return f"{draw(st.sampled_from(['gap', 'step']))},{draw(num)},{draw(num)}"
    if kind == 4:
        return f"{draw(st.sampled_from(['grade', 'grade_deg']))},{draw(num)}"
    if kind == 5:
        return draw(st.sampled_from(["x,h", "# comment", "", "  ", "step", "gap,1", ",,", "0,0,0"]))
    return draw(junk)


@fuzz
@given(lines=st.lists(csv_lines(), max_size=15), period=st.one_of(st.floats(0.1, 20.0), wild))
def test_terrain_csv_text_is_valid_or_a_value_error_naming_the_line(lines, period):
    try:
        t = cgopt.Terrain.from_csv_text("\n".join(lines), period, "fuzz.csv")
    except ValueError as e:
        assert "fuzz.csv" in str(e) or str(e).startswith("terrain:")
        return
    check_terrain(t)


@fuzz
@given(st.text(max_size=300))
def test_terrain_csv_survives_arbitrary_text(text):
    try:
        check_terrain(cgopt.Terrain.from_csv_text(text))
    except ValueError:
        pass


def test_a_terrain_csv_path_that_is_not_a_file_is_refused(tmp_path):
    for path in ("/dev/zero", "/dev/stdin", str(tmp_path)):
        with pytest.raises(ValueError, match="not a regular file"):
            cgopt.load_terrain_csv(path)


# --- files: transitions and checkpoints -----------------------------------------------------------

TINY = cgopt.MeshSpec([7, 4, 4, 4], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])
ACTIONS = cgopt.ActionSet([math.radians(28), math.radians(34)], [2.0])


def tiny_build(**kw):
    return cgopt.build_transitions(
        cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat(), TINY, ACTIONS, **kw
    )


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz") / "tiny.trn"
    T = tiny_build(threads=1)
    T.save(str(path))
    return T, path.read_bytes()


def same(a, b):
    return all(
        np.array_equal(getattr(a, n), getattr(b, n)) for n in ("successor", "weight", "reward", "outcome")
    )


@settings(
    max_examples=max(20, EXAMPLES // 3),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_a_damaged_transitions_file_is_refused(tiny, tmp_path, data):
    T, good = tiny
    bad = bytearray(good)
    how = data.draw(st.sampled_from(["flip", "truncate", "extend", "random"]))
    if how == "flip":
        for i in data.draw(st.lists(st.integers(0, len(good) - 1), min_size=1, max_size=4, unique=True)):
            bad[i] ^= data.draw(st.integers(1, 255))
    elif how == "truncate":
        bad = bad[: data.draw(st.integers(0, len(good) - 1))]
    elif how == "extend":
        bad += data.draw(st.binary(min_size=1, max_size=64))
    else:
        bad = bytearray(data.draw(st.binary(max_size=2000)))
    path = tmp_path / "bad.trn"
    path.write_bytes(bytes(bad))
    with pytest.raises(cgopt.TransitionsFileError):
        cgopt.Transitions.load(str(path), T.identity)


@settings(
    max_examples=max(10, EXAMPLES // 10),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_a_damaged_checkpoint_never_changes_the_result(tiny, tmp_path, data):
    T, _ = tiny
    path = tmp_path / "t.partial"
    path.unlink(missing_ok=True)
    with pytest.raises(ValueError, match="stopped"):
        tiny_build(
            threads=1,
            checkpoint=path,
            checkpoint_interval=0.0,
            progress_interval=0.0,
            progress=lambda done, total: done < 0.5 * total,
        )
    bad = bytearray(path.read_bytes())  # its length depends on where the build stopped:
    at = st.floats(0.0, 1.0, exclude_max=True)  # so positions are drawn as fractions
    for f, flip in data.draw(st.lists(st.tuples(at, st.integers(1, 255)), max_size=3)):
        bad[int(f * len(bad))] ^= flip
    bad = bad[: int(data.draw(st.floats(0.0, 1.0)) * len(bad))]
    path.write_bytes(bytes(bad))
    assert same(tiny_build(threads=data.draw(st.integers(1, 2)), checkpoint=path), T)
    assert not path.exists()
