"""Onboard size of a generated library: the same sources cross-compiled for a Cortex-M7.

:func:`arm_sizes` runs the generated Makefile's ``arm`` target (``arm-none-eabi-gcc -std=c99
-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -O2``, an STM32H7-class flight
computer with a double-precision FPU) into ``arm/libpf_<name>.a`` and reads its sections with
``arm-none-eabi-size``: ``.text`` (code and read-only data: flash), ``.data`` (initialized
data: flash and RAM) and ``.bss`` (zeroed data: RAM). Where the cross compiler is missing
the report says so and carries no numbers; the host figures (``code_bytes``,
``static_ram_bytes``) are measured either way.
"""

from __future__ import annotations

import shutil
import subprocess
from typing import Any

from mpc_parafoil.codegen.common import CodegenError, GeneratedLibrary

__all__ = ["ARM_CC", "ARM_FLAGS", "arm_sizes"]

ARM_CC = "arm-none-eabi-gcc"
ARM_FLAGS = "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -O2"
"""Target flags of the Makefile's ``arm`` target (besides ``-std=c99 -Wall -Wextra``)."""


def _run(cmd: list[str], lib: GeneratedLibrary, what: str) -> str:
    try:
        proc = subprocess.run(cmd, cwd=lib.folder, capture_output=True, text=True, check=False,
                              timeout=1800.0)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise CodegenError(f"{what} ({' '.join(cmd)}): expected to run, got {exc}") from exc
    if proc.returncode != 0:
        raise CodegenError(f"{what} ({' '.join(cmd)}): expected exit code 0, got "
                           f"{proc.returncode}: {(proc.stderr or proc.stdout).strip()[-2000:]}")
    return proc.stdout


def arm_sizes(lib: GeneratedLibrary, jobs: int = 2) -> dict[str, Any]:
    """Cross-compile ``lib`` for a Cortex-M7 and report its sections.

    Parameters
    ----------
    lib : GeneratedLibrary
        A generated library (its ``Makefile`` has the ``arm`` target).
    jobs : int
        Parallel compiler jobs.

    Returns
    -------
    dict
        ``arm_compiler`` (the compiler's version line, ``None`` when it is missing),
        ``arm_flags``, ``arm_text_bytes``, ``arm_data_bytes``, ``arm_bss_bytes`` and
        ``arm_ram_bytes`` (data + bss), summed over the library's objects (``None`` without
        the compiler, with ``arm_note`` saying why).

    Raises
    ------
    CodegenError
        If the cross compiler is there but the build fails.
    """
    cc, size = shutil.which(ARM_CC), shutil.which("arm-none-eabi-size")
    if cc is None or size is None or shutil.which("make") is None:
        return {"arm_compiler": None, "arm_flags": ARM_FLAGS, "arm_text_bytes": None,
                "arm_data_bytes": None, "arm_bss_bytes": None, "arm_ram_bytes": None,
                "arm_note": f"{ARM_CC} not found (Debian package gcc-arm-none-eabi): no "
                            f"Cortex-M7 sizes; the host sizes are code_bytes and "
                            f"static_ram_bytes"}
    version = _run([cc, "--version"], lib, ARM_CC).splitlines()[0].strip()
    _run(["make", f"-j{jobs}", "arm"], lib, "make arm")
    out = _run([size, "--format=berkeley", "--totals", f"arm/libpf_{lib.name}.a"], lib,
               "arm-none-eabi-size")
    total = next(ln for ln in out.splitlines() if "(TOTALS)" in ln).split()
    text, data, bss = (int(v) for v in total[:3])
    return {"arm_compiler": version, "arm_flags": ARM_FLAGS, "arm_text_bytes": text,
            "arm_data_bytes": data, "arm_bss_bytes": bss, "arm_ram_bytes": data + bss}
