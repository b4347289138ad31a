"""Property-based checks of the command line: wrong input ends in exit code 2 and one line.

Every typed option and every choice of every subcommand is found by walking the parser of
:func:`mpc_parafoil.cli.parser.build_parser`, so an option added later is fuzzed too. Hypothesis
draws

* strings that the option's own converter refuses (malformed or non-finite numbers, out of
  range, wrong count of comma-separated values, unknown target kinds) and values outside the
  choices: :func:`~mpc_parafoil.cli.parser.main` must return 2 and print exactly one line
  ``mpc-parafoil: error: ...`` naming the option on standard error, and nothing on standard
  output;
* unknown options, missing files and files of random bytes handed to ``--vehicle``,
  ``study run`` and ``study replay``: the same.

The converters themselves must turn any text into a finite number or an ``ArgumentTypeError``.
Everything runs in-process and fails before any flight is flown. Every run draws the same
examples (``derandomize=True``, no example database).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpc_parafoil.cli.parser import EXIT_ERROR, build_parser, main

FUZZ = settings(max_examples=30, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FUZZ_EACH = settings(FUZZ, max_examples=8)  # per option: about 70 options
PREFIX = "mpc-parafoil: error: "
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with an output folder, a study file and a study folder without study.json."""
    folder = tmp_path_factory.mktemp("fuzz_cli")
    (folder / "out").mkdir()
    (folder / "not_a_study_run").mkdir()
    (folder / "study.toml").write_bytes((ROOT / "studies" / "horizon_tuning.toml").read_bytes())
    return folder


def _base(command: tuple[str, ...], work: Path) -> list[str]:
    """A valid command line of ``command`` (bad options are appended to it)."""
    out = str(work / "out")
    return {
        ("simulate",): ["simulate", "--out", out],
        ("trim",): ["trim"],
        ("polar",): ["polar", "--out", out],
        ("linearize",): ["linearize"],
        ("plan",): ["plan", "--release=-150,0,80", "--target", "window:0,0,10,180",
                    "--out", out],
        ("drop",): ["drop", "--out", out],
        ("vehicles",): ["vehicles"],
        ("identify",): ["identify", "--log", str(work / "log.csv"), "--params", "CD0"],
        ("codegen",): ["codegen", "lmpc", "--out", out],
        ("study", "run"): ["study", "run", str(work / "study.toml"), "--out", out],
        ("study", "replay"): ["study", "replay", str(work / "not_a_study_run"), "--drop", "0"],
    }[command]


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def assert_one_error_line(argv: list[str], *names: str) -> str:
    code, out, err = run_cli(argv)
    lines = err.splitlines()
    assert code == EXIT_ERROR, (argv, code, err)
    assert len(lines) == 1 and lines[0].startswith(PREFIX), (argv, err)
    assert out == "", (argv, out)
    for name in names:
        assert name in lines[0], (argv, lines[0])
    return lines[0][len(PREFIX):]


# ---------------------------------------------------------------------------- the parser's options
def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _commands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()
              ) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    subs = _subparsers(parser)
    if not subs and prefix:
        yield prefix, parser
    for name, sub in subs.items():
        yield from _commands(sub, (*prefix, name))


def _options() -> list[tuple[tuple[str, ...], argparse.Action]]:
    """(command, action) of every option with a converter or choices."""
    out = []
    for command, parser in _commands(build_parser()):
        for action in parser._actions:
            if action.option_strings and ((callable(action.type) and action.type is not Path)
                                          or action.choices is not None):
                out.append((command, action))
    return out


OPTIONS = _options()
OPTION_IDS = [f"{' '.join(c)} {a.option_strings[-1]}" for c, a in OPTIONS]
CONVERTERS = sorted({(a.option_strings[-1], a.type) for _, a in OPTIONS if callable(a.type)},
                    key=lambda p: p[0])


def _refused_by(convert: Callable[[str], Any]) -> Callable[[str], bool]:
    def refused(text: str) -> bool:
        try:
            convert(text)
        except argparse.ArgumentTypeError:
            return True
        return False

    return refused


_NUMBERISH = st.one_of(
    st.text(max_size=12),
    st.sampled_from(["nan", "-nan", "inf", "-inf", "1e999", "-1e999", "", " ", "0x10", "1,2",
                     "1_0", "--", "1e", "٣", "½", "0", "-0.0", "-1", "1.5", "2", "361", "1e-400",
                     "9" * 5000, "window:1,2", "ground:0,0", "window:a,b,c,d", "ground:0,0,nan"]),
    st.floats(allow_nan=True).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.lists(st.floats(-1e3, 1e3).map(repr), min_size=1, max_size=5).map(",".join),
)


def _bad_value(action: argparse.Action) -> st.SearchStrategy[str]:
    if action.choices is not None:
        return st.text(max_size=10).filter(lambda s: s not in action.choices)  # type: ignore
    return _NUMBERISH.filter(_refused_by(action.type))  # type: ignore[arg-type]


@pytest.mark.parametrize(("command", "action"), OPTIONS, ids=OPTION_IDS)
@FUZZ_EACH
@given(data=st.data())
def test_refused_option_value_is_one_line_naming_the_option(
        work: Path, command: tuple[str, ...], action: argparse.Action, data: st.DataObject
) -> None:
    value = data.draw(_bad_value(action), label="value")
    option = action.option_strings[-1]
    values = [value] + ["0"] * (action.nargs - 1) if isinstance(action.nargs, int) else [value]
    if value.startswith("-") and value not in ("-",):
        assert_one_error_line([*_base(command, work), option, *values])  # read as an option
    else:
        assert_one_error_line([*_base(command, work), option, *values], option)


@pytest.mark.parametrize(("option", "convert"), CONVERTERS, ids=[o for o, _ in CONVERTERS])
@FUZZ
@given(text=_NUMBERISH)
def test_converters_return_finite_values_or_argument_type_errors(
        option: str, convert: Callable[[str], Any], text: str) -> None:
    try:
        value = convert(text)
    except argparse.ArgumentTypeError as exc:
        assert "expected" in str(exc), str(exc)
        return
    values = value if isinstance(value, list) else [value]
    if hasattr(value, "position") or hasattr(value, "centre"):  # a target
        return
    assert all(isinstance(v, int | float) and math.isfinite(v) for v in values), (text, value)


@FUZZ
@given(command=st.sampled_from([c for c, _ in _commands(build_parser())]),
       name=st.text(st.characters(min_codepoint=97, max_codepoint=122), min_size=1, max_size=8))
def test_unknown_option_is_one_line(work: Path, command: tuple[str, ...], name: str) -> None:
    message = assert_one_error_line([*_base(command, work), f"--zz-{name}", "1"])
    assert "unrecognized arguments" in message, message


@FUZZ
@given(command=st.sampled_from(["simulate", "trim", "polar", "linearize", "plan", "drop",
                                "codegen"]),
       blob=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_vehicle_file_of_random_bytes_is_one_line(work: Path, command: str, blob: bytes) -> None:
    bad = work / "random_vehicle.toml"
    bad.write_bytes(blob)
    assert_one_error_line([*_base((command,), work), "--vehicle", str(bad)])


@FUZZ
@given(blob=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_study_file_of_random_bytes_is_one_line(work: Path, blob: bytes) -> None:
    bad = work / "random_study.toml"
    bad.write_bytes(blob)
    assert_one_error_line(["study", "run", str(bad), "--out", str(work / "out")], str(bad))


@pytest.mark.parametrize("argv", [
    ["trim", "--vehicle", "{w}/missing.toml"],
    ["simulate", "--vehicle", "{w}/missing.toml", "--out", "{w}/out"],
    ["drop", "--vehicle", "{w}/no_such_dir/v.toml", "--out", "{w}/out"],
    ["trim", "--vehicle", "x" * 5000],
    ["study", "run", "{w}/missing.toml", "--out", "{w}/out"],
    ["study", "run", "{w}", "--out", "{w}/out"],
    ["study", "replay", "{w}/missing_folder", "--drop", "0"],
    ["study", "replay", "{w}/not_a_study_run", "--drop", "0"],
    ["codegen", "lmpc", "--settings", "{w}/missing.toml", "--out", "{w}/out"],
    ["codegen", "nmpc", "--vehicle", "{w}/missing.toml", "--out", "{w}/out"],
], ids=["trim-vehicle", "simulate-vehicle", "drop-vehicle-dir", "vehicle-name-too-long",
        "study-file", "study-is-a-folder", "replay-folder", "replay-not-a-run",
        "codegen-settings", "codegen-vehicle"])
def test_missing_file_is_one_line(work: Path, argv: list[str]) -> None:
    assert_one_error_line([a.replace("{w}", str(work)) for a in argv])


@pytest.mark.parametrize("text", [b"horizon = " + b"9" * 5000 + b"\n", b"dt = \xff\n"],
                         ids=["huge-integer-literal", "not-utf8"])
def test_codegen_settings_file_not_toml_is_one_line(work: Path, text: bytes) -> None:
    bad = work / "bad_settings.toml"
    bad.write_bytes(text)
    assert_one_error_line(["codegen", "lmpc", "--settings", str(bad), "--out",
                           str(work / "out")], "--settings")


def test_every_command_has_a_base_line(work: Path) -> None:
    commands = [c for c, _ in _commands(build_parser())]
    assert {"simulate", "trim", "plan", "drop"} <= {c[0] for c in commands}
    for command in commands:
        _base(command, work)  # KeyError: a new command without a base line here
    assert len(OPTIONS) >= 30, OPTION_IDS
