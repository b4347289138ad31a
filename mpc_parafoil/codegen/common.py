"""Build and measure helpers shared by the generators: sources, Makefile, drivers, sizes.

A generated controller is a folder holding C99 sources, the headers, a ``Makefile`` rendered from
``solvers/Makefile.in`` and copies of the hand-written test and timing drivers of ``solvers/``.
:func:`build` runs ``make`` in it (``gcc -std=c99 -Wall -Wextra -O2``); :func:`run_driver`,
:func:`run_timing` and :func:`run_valgrind` feed it rows of ``[x, ref]`` through text files;
:func:`sizes` and :func:`external_symbols` read the static library with binutils' ``size`` and
``nm``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SolverError

__all__ = [
    "ALLOWED_SYMBOLS",
    "FINITE_ALL_C",
    "CodegenError",
    "GeneratedLibrary",
    "affine_map",
    "build",
    "casadi_sources",
    "external_symbols",
    "lmpc_fallback_c",
    "run_driver",
    "run_timing",
    "run_valgrind",
    "sizes",
    "solvers_dir",
    "write_project",
]

Array = npt.NDArray[np.float64]

HARNESS = ("driver.c", "timing.c", "malloc_count.c", "malloc_count.h")
"""Hand-written files of ``solvers/`` copied next to every generated library."""

ALLOWED_SYMBOLS = frozenset({
    "sincos",  # gcc fuses sin and cos of one argument into glibc's sincos
    "memcpy", "memset", "memmove", "memcmp", "sqrt", "fabs", "sin", "cos", "tan", "atan2",
    "atan", "asin", "acos", "exp", "log", "pow", "tanh", "sinh", "cosh", "floor", "ceil", "fmin",
    "fmax", "copysign", "fmod", "erf", "log1p", "expm1", "hypot", "round",
})
"""libc / libm functions the controller libraries may call (checked by the tests)."""


class CodegenError(SolverError):
    """Generating, compiling or running a controller library failed."""


@dataclass(frozen=True)
class GeneratedLibrary:
    """A generated controller library folder.

    Attributes
    ----------
    name : str
        Controller name (``lmpc`` or ``nmpc``): the C prefix is ``pf_<name>_``.
    folder : Path
        The output folder (sources, Makefile, and after :func:`build` the binaries).
    nx, nref, nu : int
        Lengths of the state, reference and command vectors of ``pf_<name>_step``.
    nz : int
        Length of the solution vector of ``pf_<name>_solution``.
    settings : dict
        The controller settings the code was generated for (field name to value).
    layout : dict
        Start and length of each named block of ``ref`` (empty: see the header).
    """

    name: str
    folder: Path
    nx: int
    nref: int
    nu: int
    nz: int
    settings: dict[str, Any]
    layout: dict[str, tuple[int, int]] = field(default_factory=dict)

    def write_manifest(self) -> Path:
        """Write ``library.json`` (name, vector lengths, settings) into the folder."""
        path = self.folder / "library.json"
        data = {"name": self.name, "nx": self.nx, "nref": self.nref, "nu": self.nu,
                "nz": self.nz, "settings": self.settings,
                "layout": {k: list(v) for k, v in self.layout.items()}}
        path.write_text(json.dumps(data, indent=2) + "\n")
        return path

    @classmethod
    def load(cls, folder: Path) -> GeneratedLibrary:
        """The library generated into ``folder`` (from its ``library.json``).

        Raises
        ------
        CodegenError
            If the folder holds no readable ``library.json``.
        """
        path = Path(folder) / "library.json"
        try:
            data = json.loads(path.read_text())
            return cls(name=str(data["name"]), folder=Path(folder), nx=int(data["nx"]),
                       nref=int(data["nref"]), nu=int(data["nu"]), nz=int(data["nz"]),
                       settings=dict(data["settings"]),
                       layout={k: (int(v[0]), int(v[1]))
                               for k, v in data.get("layout", {}).items()})
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise CodegenError(f"{path}: expected the manifest of a generated library, got "
                               f"{exc}") from exc

    @property
    def header(self) -> Path:
        """The API header ``pf_<name>.h``."""
        return self.folder / f"pf_{self.name}.h"

    @property
    def static_library(self) -> Path:
        """``libpf_<name>.a`` (after :func:`build`)."""
        return self.folder / f"libpf_{self.name}.a"

    @property
    def shared_library(self) -> Path:
        """``libpf_<name>.so`` (after :func:`build`), for :mod:`ctypes`."""
        return self.folder / f"libpf_{self.name}.so"


def solvers_dir() -> Path:
    """The hand-written C side: ``$MPC_PARAFOIL_SOLVERS`` or the checkout's ``solvers/``.

    Raises
    ------
    CodegenError
        If the folder or one of the driver files is missing.
    """
    env = os.environ.get("MPC_PARAFOIL_SOLVERS")
    path = Path(env) if env else Path(__file__).resolve().parents[2] / "solvers"
    missing = [f for f in (*HARNESS, "Makefile.in") if not (path / f).is_file()]
    if missing:
        raise CodegenError(f"solvers folder {path}: expected {', '.join(missing)}, got none "
                           f"(set MPC_PARAFOIL_SOLVERS to the checkout's solvers/)")
    return path


def casadi_sources(functions: Sequence[ca.Function], folder: Path, stem: str) -> list[Path]:
    """Write ``functions`` as one C file ``<stem>.c`` with its header ``<stem>.h``.

    Parameters
    ----------
    functions : sequence of casadi.Function
        Functions to export (their names become the C entry points).
    folder : Path
        Output folder.
    stem : str
        File name without extension.

    Returns
    -------
    list of Path
        The C file and the header.
    """
    gen = ca.CodeGenerator(f"{stem}.c", {"with_header": True, "casadi_int": "int"})
    for f in functions:
        gen.add(f)
    gen.generate(str(folder) + os.sep)
    c_file = folder / f"{stem}.c"
    # CasADi's entry points keep their work-array and memory arguments even when unused
    c_file.write_text("#if defined(__GNUC__)\n#pragma GCC diagnostic ignored "
                      "\"-Wunused-parameter\"\n#endif\n" + c_file.read_text())
    return [c_file, folder / f"{stem}.h"]


def affine_map(fun: Callable[[Array], Array], n_in: int, *, seed: int = 0,
               what: str = "map") -> tuple[Array, Array]:
    """``(c, M)`` with ``fun(v) = c + M v``, found by evaluating ``fun`` at 0 and at unit vectors.

    Parameters
    ----------
    fun : callable
        The map, affine by construction (a QP's vectors as a function of the parameters).
    n_in : int
        Length of its argument.
    seed : int
        Seed of the random points at which affinity is checked.
    what : str
        Name used in the error message.

    Raises
    ------
    CodegenError
        If ``fun`` differs from ``c + M v`` by more than ``1e-12 (1 + |fun(v)|)`` at three random
        points.
    """
    c = np.asarray(fun(np.zeros(n_in)), dtype=float)
    M = np.zeros((c.size, n_in))
    for i in range(n_in):
        e = np.zeros(n_in)
        e[i] = 1.0
        M[:, i] = np.asarray(fun(e), dtype=float) - c
    rng = np.random.default_rng(seed)
    for _ in range(3):
        v = rng.normal(size=n_in)
        got = np.asarray(fun(v), dtype=float)
        err = float(np.max(np.abs(got - (c + M @ v)) / (1.0 + np.abs(got))))
        if err > 1e-12:
            raise CodegenError(f"{what}: expected an affine map (error <= 1e-12), got {err:.3g}")
    M[np.abs(M) < 1e-300] = 0.0
    return c, M


def write_project(lib: GeneratedLibrary, sources: Sequence[str], includes: Sequence[str]
                  ) -> None:
    """Copy the drivers, write ``pf_controller.h`` and the ``Makefile`` into ``lib.folder``.

    Parameters
    ----------
    lib : GeneratedLibrary
        The library being generated.
    sources : sequence of str
        Its C files, relative to the folder.
    includes : sequence of str
        Include folders, relative to the folder.
    """
    src = solvers_dir()
    for name in HARNESS:
        shutil.copyfile(src / name, lib.folder / name)
    n = lib.name
    (lib.folder / "pf_controller.h").write_text(
        f"/* The controller the drivers of solvers/ are built against. */\n"
        f"#ifndef PF_CONTROLLER_H\n#define PF_CONTROLLER_H\n#include \"pf_{n}.h\"\n"
        f"#define PF_NX PF_{n.upper()}_NX\n#define PF_NREF PF_{n.upper()}_NREF\n"
        f"#define PF_NU PF_{n.upper()}_NU\n#define PF_INFO pf_{n}_info\n"
        f"#define PF_INIT pf_{n}_init\n#define PF_STEP pf_{n}_step\n"
        f"#define PF_RESET pf_{n}_reset\n#endif\n")
    template = (src / "Makefile.in").read_text()
    text = (template.replace("@NAME@", n)
            .replace("@INCLUDES@", " ".join(f"-I{i}" for i in includes))
            .replace("@SOURCES@", " \\\n       ".join(sources))
            .replace("@HEADERS@", " ".join(f"$(wildcard {i}/*.h)" for i in includes if i != ".")))
    (lib.folder / "Makefile").write_text(text)


def _run(cmd: Sequence[str], cwd: Path, what: str, timeout: float = 600.0,
         ok: tuple[int, ...] = (0,)) -> subprocess.CompletedProcess[str]:
    try:
        proc = subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True, check=False,
                              timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise CodegenError(f"{what} ({' '.join(cmd)}): expected to run, got {exc}") from exc
    if proc.returncode not in ok:
        raise CodegenError(f"{what} ({' '.join(cmd)}): expected exit code {ok[0]}, got "
                           f"{proc.returncode}: {(proc.stderr or proc.stdout).strip()[-2000:]}")
    return proc


def build(lib: GeneratedLibrary, jobs: int = 2) -> dict[str, list[str]]:
    """Compile the library, the shared library and both drivers with ``make``.

    Parameters
    ----------
    lib : GeneratedLibrary
        The generated folder.
    jobs : int
        Parallel compiler jobs (``make -j``).

    Returns
    -------
    dict
        The compiler's warning lines: ``"controller"`` about the generated controller sources
        (``pf_*.c``, required to be empty by the tests) and ``"qp_solver"`` about the QP
        solver's own (vendored, unchanged) sources: OSQP's or DAQP's.

    Raises
    ------
    CodegenError
        If ``make`` or ``gcc`` is missing or the build fails.
    """
    if shutil.which("make") is None or shutil.which("gcc") is None:
        raise CodegenError("build: expected make and gcc on the PATH, got "
                           f"make={shutil.which('make')}, gcc={shutil.which('gcc')}")
    proc = _run(["make", f"-j{jobs}", "all"], lib.folder, "make")
    lines = [ln for ln in proc.stderr.splitlines() if "warning:" in ln]
    own = [ln for ln in lines if re.match(r"pf_\w+\.c:", ln)]
    return {"controller": own, "qp_solver": [ln for ln in lines if ln not in own]}


def _write_rows(path: Path, rows: Array, resets: Sequence[int] = ()) -> None:
    lines = []
    for k, row in enumerate(rows):
        if k in resets:
            lines.append("reset")
        lines.append(" ".join(repr(float(v)) for v in row))
    path.write_text("\n".join(lines) + "\n")


def run_driver(lib: GeneratedLibrary, rows: Array, resets: Sequence[int] = ()
               ) -> tuple[Array, dict[str, int]]:
    """Run the test driver on ``rows`` (each ``[x, ref]``).

    Parameters
    ----------
    lib : GeneratedLibrary
        A built library.
    rows : (K, nx + nref) array
        The steps.
    resets : sequence of int
        Steps before which ``pf_<name>_reset()`` is called.

    Returns
    -------
    outputs : (K, nu + 7) array
        Per step: the commands, status, fallback, iterations, cost, primal and dual residual,
        SQP iterations.
    counts : dict
        ``steps``, ``alloc_calls_total`` and ``alloc_calls_after_init`` from the driver.

    Raises
    ------
    CodegenError
        If the driver fails, or counts an allocation after init (exit code 3).
    """
    _check_rows(lib, rows)
    _write_rows(lib.folder / "check_in.txt", rows, resets)
    proc = _run(["./driver", "check_in.txt", "check_out.txt"], lib.folder, "test driver",
                ok=(0, 3))
    counts = json.loads(proc.stderr.strip().splitlines()[-1])
    if proc.returncode == 3:
        raise CodegenError(f"test driver: expected 0 allocations after init, got "
                           f"{counts['alloc_calls_after_init']}")
    out = np.loadtxt(lib.folder / "check_out.txt", ndmin=2)
    return out, counts


def _check_rows(lib: GeneratedLibrary, rows: Array) -> None:
    if rows.ndim != 2 or rows.shape[1] != lib.nx + lib.nref:
        raise CodegenError(f"rows: expected shape (K, {lib.nx + lib.nref}) ([x, ref] of "
                           f"pf_{lib.name}_step), got {rows.shape}")


def run_timing(lib: GeneratedLibrary, rows: Array, repeats: int = 5) -> dict[str, float]:
    """Median, 99th percentile and largest ``pf_<name>_step`` time (us) over ``repeats`` runs:
    wall time (``median_us``, ...) and thread CPU time (``cpu_median_us``, ...).

    Parameters
    ----------
    lib : GeneratedLibrary
        A built library.
    rows : (K, nx + nref) array
        The steps (each run starts from ``pf_<name>_reset()``).
    repeats : int
        Number of runs of the sequence.
    """
    _check_rows(lib, rows)
    _write_rows(lib.folder / "timing_in.txt", rows)
    proc = _run(["./timing", "timing_in.txt", str(int(repeats))], lib.folder, "timing driver")
    result: dict[str, float] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


def run_valgrind(lib: GeneratedLibrary, rows: Array) -> dict[str, Any]:
    """Run the test driver under ``valgrind --tool=memcheck --leak-check=full``.

    Parameters
    ----------
    lib : GeneratedLibrary
        A built library.
    rows : (K, nx + nref) array
        The steps.

    Returns
    -------
    dict
        ``clean`` (no error and no definitely/indirectly lost block), ``errors`` (valgrind's
        error count) and ``summary`` (its ERROR SUMMARY line); ``clean = None`` without
        valgrind.
    """
    exe = shutil.which("valgrind") or ("/usr/bin/valgrind"
                                       if Path("/usr/bin/valgrind").exists() else None)
    if exe is None:
        return {"clean": None, "errors": None, "summary": "valgrind not found"}
    _check_rows(lib, rows)
    _write_rows(lib.folder / "valgrind_in.txt", rows)
    proc = _run([exe, "--tool=memcheck", "--leak-check=full", "--error-exitcode=9",
                 "./driver", "valgrind_in.txt", "valgrind_out.txt"], lib.folder, "valgrind",
                timeout=1200.0, ok=(0, 9))
    summary = next((ln.split("== ", 1)[-1] for ln in proc.stderr.splitlines()
                    if "ERROR SUMMARY" in ln), "")
    m = re.search(r"ERROR SUMMARY: (\d+) errors", summary)
    errors = int(m.group(1)) if m else -1
    lost = re.findall(r"(definitely|indirectly) lost: ([\d,]+) bytes", proc.stderr)
    leaked = sum(int(b.replace(",", "")) for _, b in lost)
    return {"clean": proc.returncode == 0 and errors == 0 and leaked == 0, "errors": errors,
            "summary": summary.strip()}


def sizes(lib: GeneratedLibrary) -> dict[str, int]:
    """Code and static RAM of the static library, from binutils ``size``.

    Parameters
    ----------
    lib : GeneratedLibrary
        A built library.

    Returns
    -------
    dict
        ``code_bytes`` (text: code and read-only data, bytes) and ``static_ram_bytes`` (data
        and bss, bytes), summed over the library's objects.
    """
    proc = _run(["size", "--format=berkeley", "--totals", lib.static_library.name],
                lib.folder, "size")
    total = next(ln for ln in proc.stdout.splitlines() if "(TOTALS)" in ln).split()
    text, data, bss = (int(v) for v in total[:3])
    return {"code_bytes": text, "static_ram_bytes": data + bss}


def external_symbols(lib: GeneratedLibrary) -> list[str]:
    """Functions the static library needs from outside itself (``nm -u``), sorted.

    They must all be libc / libm functions of :data:`ALLOWED_SYMBOLS`.

    Parameters
    ----------
    lib : GeneratedLibrary
        A built library.
    """
    proc = _run(["nm", "-u", lib.static_library.name], lib.folder, "nm")
    defined = _run(["nm", "--defined-only", lib.static_library.name], lib.folder, "nm")
    have = {ln.split()[-1] for ln in defined.stdout.splitlines() if len(ln.split()) == 3}
    need = {ln.split()[-1] for ln in proc.stdout.splitlines()
            if ln.strip() and not ln.endswith(":")}
    return sorted(need - have - {"_GLOBAL_OFFSET_TABLE_"})


FINITE_ALL_C = """/* 1 when the n values of v are all finite, else 0 */
static int finite_all(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}
"""
"""C of ``finite_all``, shared by the generated steps."""


def lmpc_fallback_c(forget: str = "") -> str:
    """C of the linear MPC's ``fallback``: the previous plan shifted by one step while it lasts,
    else the safe command 0, with NaN residuals (the OSQP and the DAQP step share it).

    Parameters
    ----------
    forget : str
        C statements run first after counting the fallback (e.g. dropping a warm start).
    """
    return ("static void fallback(double *u, pf_lmpc_info *info, int status)\n{\n"
            "    fallbacks_++;\n" + forget + """    if (plan_len_ > 1) {
        plan_start_++;
        plan_len_--;
        u[0] = plan_[plan_start_];
        info->fallback = PF_LMPC_FALLBACK_SHIFTED_PLAN;
    } else {
        plan_len_ = 0;
        u[0] = 0.0;
        info->fallback = PF_LMPC_FALLBACK_SAFE_COMMAND;
    }
    info->status = status;
    info->cost = NAN;
    info->primal_residual = NAN;
    info->dual_residual = NAN;
    info->fallbacks = fallbacks_;
}
""")


STATUS_CODES = ("solved", "solved_inaccurate", "max_iter", "time_limit", "infeasible", "failed")
"""``info.status`` values in order (those of :class:`~mpc_parafoil.control.base.SolveStatus`)."""
FALLBACK_CODES = ("none", "shifted_plan", "safe_command")
"""``info.fallback`` values in order (those of :class:`~mpc_parafoil.control.base.Fallback`)."""


def c_api_block(name: str, iterations: str) -> str:
    """The status and fallback codes, the info struct and the prototypes of ``pf_<name>.h``.

    Parameters
    ----------
    name : str
        Controller name.
    iterations : str
        What ``info.iterations`` counts, for its comment.
    """
    up = name.upper()
    status = "\n".join(f"#define PF_{up}_STATUS_{s.upper()} {i}" for i, s in
                       enumerate(STATUS_CODES))
    fallback = "\n".join(f"#define PF_{up}_FALLBACK_{s.upper()} {i}" for i, s in
                         enumerate(FALLBACK_CODES))
    return f"""/* info.status: the solver outcome (mpc_parafoil.control.base.SolveStatus) */
{status}

/* info.fallback: what gave u when the solve did not (mpc_parafoil.control.base.Fallback) */
{fallback}

typedef struct {{
    int status;             /* PF_{up}_STATUS_* */
    int fallback;           /* PF_{up}_FALLBACK_* */
    int iterations;         /* {iterations} */
    int sqp_iterations;     /* outer iterations: SQP iterations of the NMPC step (1, or up to
                               cold_iterations from a cold start); 1 for the linear MPC */
    int fallbacks;          /* steps that applied a fallback since init (reset keeps it) */
    double cost;            /* objective value of the solution (NaN on a fallback) */
    double primal_residual; /* solver primal residual (NaN on a fallback) */
    double dual_residual;   /* solver dual residual (NaN on a fallback) */
}} pf_{name}_info;

/* Prepare the static workspace; call once before the first step (and never again is needed).
   Returns 0 on success. No function of the library allocates memory. */
int pf_{name}_init(void);

/* One control step: the command u for the state x and the reference ref (layouts above).
   Returns 0, or 1 when x or ref hold a non-finite number (then a fallback is applied). */
int pf_{name}_step(const double *x, const double *ref, double *u, pf_{name}_info *info);

/* Forget the previous solution, multipliers and plan: the next step starts cold. */
void pf_{name}_reset(void);

/* The primal solution of the last successful step (PF_{up}_NZ values, layout above). */
const double *pf_{name}_solution(void);
"""


def measure_c(lib: GeneratedLibrary, rows: Array, repeats: int = 10, valgrind: bool = True,
              valgrind_steps: int | None = None) -> tuple[Array, dict[str, Any]]:
    """Run ``rows`` through the built library: outputs of the test driver, and the C-side
    report (timing, sizes, external symbols, allocations after init, valgrind).

    Parameters
    ----------
    lib : GeneratedLibrary
        A built library.
    rows : (K, nx + nref) array
        The steps, in order (one run from init).
    repeats : int
        Runs of the sequence for the timing.
    valgrind : bool
        Also run the test driver under valgrind memcheck.
    valgrind_steps : int, optional
        Run valgrind on the first rows only (default: all).

    Returns
    -------
    outputs : (K, nu + 7) array
        See :func:`run_driver`.
    report : dict
        ``c_step_us_median``, ``c_step_us_p99``, ``c_step_us_max`` (wall time, us),
        ``c_step_cpu_us_median``, ``c_step_cpu_us_p99`` (thread CPU time, us), ``code_bytes``,
        ``static_ram_bytes``, ``external_symbols``, ``alloc_calls_after_init`` and
        ``valgrind``.
    """
    out, counts = run_driver(lib, rows)
    timing = run_timing(lib, rows, repeats)
    report: dict[str, Any] = {
        "c_step_us_median": timing["median_us"], "c_step_us_p99": timing["p99_us"],
        "c_step_us_max": timing["max_us"], "c_step_cpu_us_median": timing["cpu_median_us"],
        "c_step_cpu_us_p99": timing["cpu_p99_us"], "c_timed_steps": int(timing["steps"]),
        **sizes(lib), "external_symbols": external_symbols(lib),
        "alloc_calls_after_init": counts["alloc_calls_after_init"],
    }
    if valgrind:
        steps = len(rows) if valgrind_steps is None else min(len(rows), valgrind_steps)
        report["valgrind"] = {**run_valgrind(lib, rows[:steps]), "steps": steps}
    else:
        report["valgrind"] = None
    return out, report
