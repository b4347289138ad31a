"""The Cortex-M7 size report of a generated library: what the cross compiler builds, and what
``--check`` says without it."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from mpc_parafoil.cli import parser as cli
from mpc_parafoil.codegen import command, common, onboard
from mpc_parafoil.codegen import lmpc as gen
from mpc_parafoil.control.lmpc import LinearMPC
from mpc_parafoil.model import ParafoilModel


def test_without_the_cross_compiler_the_report_says_so(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    real = shutil.which
    monkeypatch.setattr(onboard.shutil, "which",
                        lambda name: None if name.startswith("arm-none-eabi") else real(name))
    lib = common.GeneratedLibrary(name="lmpc", folder=tmp_path, nx=4, nref=11, nu=1, nz=50,
                                  settings={})
    report = onboard.arm_sizes(lib)
    assert report["arm_compiler"] is None
    assert report["arm_text_bytes"] is None and report["arm_ram_bytes"] is None
    assert "arm-none-eabi-gcc not found" in report["arm_note"]
    assert "gcc-arm-none-eabi" in report["arm_note"]
    assert not (tmp_path / "arm").exists()  # nothing was built


@pytest.mark.cc
@pytest.mark.skipif(shutil.which(onboard.ARM_CC) is None or shutil.which("make") is None,
                    reason="needs arm-none-eabi-gcc and make")
def test_cortex_m7_build_of_the_linear_mpc(rigid6: ParafoilModel, tmp_path: Path) -> None:
    """The objects are Thumb code for a Cortex-M7 with the hard-float ABI, and the static RAM
    is the host's: the same arrays of doubles (8 bytes on both), only the few pointers in
    them are 4 bytes instead of 8."""
    lib = gen.generate(LinearMPC(rigid6), tmp_path / "lmpc", "warg-2006")
    common.build(lib)
    host = common.sizes(lib)
    report = onboard.arm_sizes(lib)
    assert report["arm_ram_bytes"] == report["arm_data_bytes"] + report["arm_bss_bytes"]
    assert 0.5 * host["static_ram_bytes"] <= report["arm_ram_bytes"] <= host["static_ram_bytes"]
    assert 0 < report["arm_text_bytes"] < host["code_bytes"]  # Thumb-2 is denser than x86-64
    attrs = subprocess.run(["arm-none-eabi-readelf", "-A", str(tmp_path / "lmpc" / "arm" /
                                                              "pf_lmpc.o")],
                           capture_output=True, text=True, check=True).stdout
    assert "Tag_CPU_arch: v7E-M" in attrs
    assert "Tag_ABI_VFP_args: VFP registers" in attrs
    assert "FPv5" in attrs


@pytest.mark.cc
@pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                    reason="needs gcc and make")
def test_check_reports_a_failed_cross_build_and_keeps_the_host_figures(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    def broken(lib: common.GeneratedLibrary) -> dict[str, object]:
        raise common.CodegenError("make arm: expected exit code 0, got 2: no such target")

    monkeypatch.setattr(onboard, "arm_sizes", broken)
    settings = tmp_path / "s.toml"
    settings.write_text("[lmpc]\nhorizon = 6\n")
    argv = ["codegen", "lmpc", "--settings", str(settings), "--out", str(tmp_path / "gen"),
            "--check", "--steps", "5", "--no-valgrind"]
    args = cli.build_parser().parse_args(argv)
    assert command.run(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["arm_compiler"] is None and result["arm_ram_bytes"] is None
    assert result["arm_note"].startswith("Cortex-M7 build failed: make arm")
    assert result["code_bytes"] > 0 and result["static_ram_bytes"] > 0
