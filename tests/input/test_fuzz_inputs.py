"""Fuzzing every input: malformed values are refused naming themselves.

Hypothesis mutates the shipped and bundled case files, the TOML cases,
checkpoints, ``--set`` values and the other command-line options.  Each
property says the same: the input is either refused with a ValueError (exit
status 2 on the command line) whose message names the file, line or key and
the value, or it is accepted and the run stays inside the stated ranges;
never a traceback, a signal, a hang or a runaway allocation.  The checks
that run the compiled core do so in a child process under a memory limit
and a timeout, so that a crash fails the test instead of the test run.

The default run takes a few dozen examples of each property (the same ones
every time); ``pytest --fuzz-long`` takes thousands, with fresh seeds.
"""

from __future__ import annotations

import math
import os
import re
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from conftest import CASES_DIR, REPO
from sphysics2d.input.case import loads_case
from sphysics2d.input.casefile import read_case_file
from sphysics2d.cli.common import parse_overrides
from sphysics2d.input.generator import generate
from sphysics2d.limits import particle_limit
from sphysics2d.options import OPTIONS

BUNDLED = REPO / "cases"
#: Original case files that generate in well under a second (Case7's
#: trapezoid takes several).
QUICK_CASES = [CASES_DIR / f"Case{n}.txt" for n in (1, 2, 3, 4, 6, 8)]
TOML_CASES = sorted(BUNDLED.glob("*coarse.toml"))
#: A child run may use this much memory and time before it counts as a
#: runaway (a refused input answers in a second; a run is stopped after
#: two steps).
CHILD_MEMORY = 4 * 2**30
CHILD_SECONDS = 120
#: The particle limit the in-process checks generate under.
FUZZ_MAX_PARTICLES = 300_000


def examples(quick: int) -> int:
    """``quick`` examples in the default run, thousands under ``--fuzz-long``
    (its Hypothesis profile is loaded before this module is imported)."""
    return quick if settings.default.max_examples < 1000 else max(50 * quick,
                                                                 2000)


def need_cases():
    if not CASES_DIR.is_dir():
        pytest.skip(f"original SPHysics2D case files not found at {CASES_DIR}")


# ------------------------------------------------------------ what to inject
#: Tokens that have broken readers: overflow, underflow, signs, NaN, words,
#: separators, control characters, Fortran and C number forms.
NASTY = ["1e308", "-1e308", "1e-320", "0", "-0", "-1", "1e999", "nan", "NaN",
         "inf", "-inf", "Infinity", "q", "", " ", ",", "1,,2", ",,", "1_0",
         "0x10", "1d300", "1.0D-400", "99999999999999999999", "+", "-", ".",
         "1e", "\x00", "\r", "\x0c", "\x85", "\t", "'", '"', "/", "*", "1*",
         "2*3", "é", "1" * 5000]

nasty_token = st.one_of(
    st.sampled_from(NASTY),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-2**70, 2**70).map(str),
    st.text(max_size=12))


def one_line(err: str) -> str:
    """The last non-empty line of a message."""
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else ""


# ------------------------------------------------------------ --set values
@given(name=st.sampled_from(sorted(OPTIONS)), text=nasty_token)
@settings(max_examples=examples(300))
def test_set_value_is_refused_naming_it_or_is_in_range(name, text):
    item = f"{name}={text}"
    try:
        value = parse_overrides([item])[name]
    except ValueError as err:
        assert f"--set {item}"[:40] in str(err), str(err)
        return
    assert OPTIONS[name].problem(value) is None
    assert math.isfinite(value)


# ------------------------------------------------------------ case files
def mutate_lines(text: str, data) -> str:
    """One of: a value replaced, a line removed or repeated, a character
    injected, the file cut short."""
    lines = text.split("\n")
    i = data.draw(st.integers(0, len(lines) - 1), label="line")
    how = data.draw(st.sampled_from(["replace", "delete", "repeat", "inject",
                                     "truncate"]), label="how")
    if how == "replace":
        words = lines[i].split()
        if words:
            k = data.draw(st.integers(0, len(words) - 1), label="word")
            words[k] = data.draw(nasty_token, label="token")
            lines[i] = " ".join(words)
    elif how == "delete":
        del lines[i]
    elif how == "repeat":
        lines.insert(i, lines[i])
    elif how == "inject":
        pos = data.draw(st.integers(0, len(lines[i])), label="pos")
        ch = data.draw(st.sampled_from(["\r", "\x0c", "\x85", "\x00", "\x0b",
                                        "\u2028", ","]), label="char")
        lines[i] = lines[i][:pos] + ch + lines[i][pos:]
    else:
        return "\n".join(lines[:i])
    return "\n".join(lines)


@given(data=st.data())
@settings(max_examples=examples(40))
def test_mutated_case_file_is_refused_naming_it_or_generates(tmp_path_factory,
                                                              data):
    need_cases()
    source = data.draw(st.sampled_from(QUICK_CASES + sorted(BUNDLED.glob("*.txt"))),
                       label="case")
    text = mutate_lines(source.read_text(errors="surrogateescape"), data)
    path = tmp_path_factory.mktemp("case") / source.name
    path.write_text(text, errors="surrogateescape")
    try:
        with particle_limit(FUZZ_MAX_PARTICLES):
            gen = generate(read_case_file(path), search_dirs=[CASES_DIR])
    except ValueError as err:
        assert path.name in str(err) or "motion" in str(err) or \
            "particles" in str(err), str(err)
        return
    assert 0 < gen.np_total <= FUZZ_MAX_PARTICLES


# ------------------------------------------------------------ TOML cases
toml_value = st.one_of(
    st.sampled_from(["1e308", "-1e308", "1e-320", "0", "-1", "nan", "inf",
                     "-inf", "1e30", "1e999", "'x'", "true", "[]", "{}",
                     "99999999999999999999", "0.0", "[1e308, 1e308]"]),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda v: "nan" if v != v else ("inf" if v == math.inf else
                                        "-inf" if v == -math.inf else repr(v))),
    st.integers(-2**63, 2**63 - 1).map(str))

_TOML_ASSIGNMENT = re.compile(r"^(\s*[A-Za-z_][A-Za-z0-9_]*\s*=\s*)(.+)$")


@given(data=st.data())
@settings(max_examples=examples(40))
def test_mutated_toml_case_is_refused_naming_it_or_builds(data):
    source = data.draw(st.sampled_from(TOML_CASES), label="case")
    lines = source.read_text().split("\n")
    keyed = [i for i, ln in enumerate(lines) if _TOML_ASSIGNMENT.match(ln)]
    i = data.draw(st.sampled_from(keyed), label="line")
    head = _TOML_ASSIGNMENT.match(lines[i]).group(1)
    lines[i] = head + data.draw(toml_value, label="value")
    try:
        with particle_limit(FUZZ_MAX_PARTICLES):
            case = loads_case("\n".join(lines), source=str(source))
            parts = case.particles()
    except ValueError as err:
        assert source.name in str(err), str(err)
        return
    arrays = parts.arrays()
    assert 0 < len(arrays["x"]) <= FUZZ_MAX_PARTICLES
    for key in ("x", "z", "rho", "mass"):
        assert np.isfinite(arrays[key]).all()


# ------------------------------------------------------------ child runs
def run_child(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """``sphysics2d ARGS`` in a child process under a memory limit and a
    timeout (a runaway allocation fails with MemoryError, not the host)."""

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY, CHILD_MEMORY))

    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONFAULTHANDLER="1")
    return subprocess.run([sys.executable, "-m", "sphysics2d", *args],
                          cwd=cwd, capture_output=True, text=True,
                          timeout=CHILD_SECONDS, preexec_fn=limit, env=env,
                          stdin=subprocess.DEVNULL)


def assert_clean_outcome(proc: subprocess.CompletedProcess, names=()):
    """Exit 0, 3 or 4 (a run), or 2 with a one-line message; never a
    signal, a traceback or a bare failure."""
    err = proc.stderr
    assert proc.returncode in (0, 2, 3, 4), (proc.returncode, err[-2000:])
    assert "Traceback" not in err and "Fatal Python error" not in err, err[-2000:]
    if proc.returncode == 2:
        line = one_line(err)
        assert line.startswith("sphysics2d"), err[-2000:]
        if names:
            assert any(n in err for n in names), (names, err[-2000:])


cli_option = st.one_of(
    st.tuples(st.just("--until"), nasty_token),
    st.tuples(st.just("--max-steps"), nasty_token),
    st.tuples(st.just("--max-wall"), nasty_token),
    st.tuples(st.just("--threads"), nasty_token),
    st.tuples(st.just("--max-particles"), nasty_token),
    st.tuples(st.just("--set"), st.builds(lambda n, t: f"{n}={t}",
                                         st.sampled_from(sorted(OPTIONS)),
                                         nasty_token)),
    st.tuples(st.just("--format"), st.sampled_from(["", ",", "vtk", "hdf5,x"])),
)


@given(options=st.lists(cli_option, min_size=1, max_size=3))
@settings(max_examples=8)
def test_command_line_options_in_a_child(tmp_path_factory, options):
    assume(all("\x00" not in v for _, v in options))
    out = tmp_path_factory.mktemp("run")
    args = ["run", str(BUNDLED / "granular_collapse_lajeunesse_coarse.toml"),
            "-o", str(out / "r"), "-q", "--max-steps", "2"]
    for flag, value in options:
        args += [flag, value]
    assert_clean_outcome(run_child(args, out))


@given(data=st.data())
@settings(max_examples=6)
def test_mutated_case_file_runs_or_is_refused_in_a_child(tmp_path_factory, data):
    need_cases()
    source = data.draw(st.sampled_from(QUICK_CASES), label="case")
    text = mutate_lines(source.read_text(errors="surrogateescape"), data)
    folder = tmp_path_factory.mktemp("case")
    path = folder / source.name
    path.write_text(text, errors="surrogateescape")
    proc = run_child(["run", str(path), "-o", str(folder / "r"), "-q",
                      "--max-steps", "2", "--max-particles",
                      str(FUZZ_MAX_PARTICLES), "--data-dir", str(CASES_DIR)],
                     folder)
    assert_clean_outcome(proc)


@pytest.fixture(scope="module")
def checkpoint_bytes(tmp_path_factory):
    """A real checkpoint of a short run of the coarse collapse."""
    out = tmp_path_factory.mktemp("ckpt")
    proc = run_child(["run", str(BUNDLED / "granular_collapse_lajeunesse_coarse.toml"),
                      "-o", str(out / "r"), "-q", "--max-steps", "3"], out)
    assert proc.returncode == 4, proc.stderr
    return (out / "r" / "checkpoint.npz").read_bytes()


@given(data=st.data())
@settings(max_examples=6)
def test_damaged_checkpoint_restarts_or_is_refused_in_a_child(
        tmp_path_factory, checkpoint_bytes, data):
    blob = bytearray(checkpoint_bytes)
    how = data.draw(st.sampled_from(["flip", "truncate", "zero"]), label="how")
    at = data.draw(st.integers(0, len(blob) - 1), label="at")
    if how == "flip":
        blob[at] ^= 1 << data.draw(st.integers(0, 7), label="bit")
    elif how == "truncate":
        del blob[at:]
    else:
        blob[at:at + 64] = bytes(len(blob[at:at + 64]))
    folder = tmp_path_factory.mktemp("restart")
    (folder / "r").mkdir()
    (folder / "r" / "checkpoint.npz").write_bytes(bytes(blob))
    proc = run_child(["run", str(BUNDLED / "granular_collapse_lajeunesse_coarse.toml"),
                      "-o", str(folder / "r"), "-q", "--max-steps", "2",
                      "--restart"], folder)
    assert_clean_outcome(proc, names=("checkpoint",))


# ------------------------------------------------------------ the long tier
@pytest.mark.fuzz_long
@given(data=st.data())
@settings(max_examples=300)
def test_long_mutated_case_files_in_a_child(tmp_path_factory, data):
    test_mutated_case_file_runs_or_is_refused_in_a_child.hypothesis.inner_test(
        tmp_path_factory, data)


@pytest.mark.fuzz_long
@given(options=st.lists(cli_option, min_size=1, max_size=4))
@settings(max_examples=300)
def test_long_command_line_options_in_a_child(tmp_path_factory, options):
    test_command_line_options_in_a_child.hypothesis.inner_test(
        tmp_path_factory, options)


@pytest.mark.fuzz_long
@given(data=st.data())
@settings(max_examples=300)
def test_long_damaged_checkpoints_in_a_child(tmp_path_factory, checkpoint_bytes,
                                             data):
    test_damaged_checkpoint_restarts_or_is_refused_in_a_child.hypothesis.inner_test(
        tmp_path_factory, checkpoint_bytes, data)
