"""Every refusal of the command line names an option to change (the library's messages name a
field, the command line adds the option that sets it)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mpc_parafoil._argtypes import with_remedy
from mpc_parafoil.cli.parser import main
from mpc_parafoil.errors import SimulationError, StudyError, TrimError, VehicleError

OPTION = re.compile(r"(^|[\s(;])--[a-z]")


@pytest.mark.parametrize(("exc", "command", "expected"), [
    (VehicleError("vehicle: expected a name"), "trim", "; change --vehicle"),
    (TrimError("no steady turn"), "trim", "; change --brake, --aileron"),
    (TrimError("no steady turn"), "polar", "; change --turn-brake"),
    (SimulationError("x0: expected airspeed"), "simulate", "; change --u0, --w0"),
    (PermissionError("[Errno 13] Permission denied: 'x'"), "simulate", "; change --out"),
], ids=["vehicle", "trim", "polar-trim", "simulation", "unwritable"])
def test_remedy_appended_to_a_field_message(exc: Exception, command: str, expected: str
                                            ) -> None:
    message = with_remedy(str(exc), exc, command)
    assert message.startswith(str(exc)) and expected in message


def test_message_naming_an_option_is_kept() -> None:
    message = "--settings f.toml: expected a readable TOML file"
    assert with_remedy(message, StudyError(message), "drop") == message
    # a class without a remedy (the study file is the positional argument the message names)
    assert with_remedy("s.toml: bad", StudyError("s.toml: bad"), "study") == "s.toml: bad"


@pytest.mark.parametrize("argv", [
    ["trim", "--vehicle", "no-such-vehicle"],
    ["simulate", "--vehicle", "no-such-vehicle", "--duration", "1"],
    ["codegen", "lmpc", "--vehicle", "no-such-vehicle"],
    ["simulate", "--u0", "0", "--w0", "0", "--duration", "1", "--out", "{tmp}/sim"],
    ["simulate", "--duration", "0.1", "--out", "{tmp}/a_file"],
    ["drop", "--settings", "{tmp}/none.toml"],
    ["drop", "--horizon", "0"],
], ids=["trim-vehicle", "simulate-vehicle", "codegen-vehicle", "simulation", "out-file",
        "settings-missing", "horizon"])
def test_refusals_name_an_option(argv: list[str], tmp_path: Path,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a_file").write_text("")
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("mpc-parafoil: error: ")
    assert OPTION.search(err[0]), err[0]
