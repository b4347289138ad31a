"""Bit-exact fingerprints of seeded drops, controller steps and generated C libraries.

A restructuring of the package (controller contract, model layer, flight loop, plots) must not
change a single number. This module flies a few seeded drops, runs the controllers on seeded
rows and generates the C libraries, and reduces each to a compact fingerprint: SHA-256 of the
raw bytes of every logged array (wall-clock solve times excluded), the final state and the
metrics as ``float.hex`` strings, and the SHA-256 of every generated file (without OSQP's
generation date line).

The vehicle is ``warg-2006-seed-inertia`` (a frozen copy of today's default), so that changes of
the default vehicle's data do not move the fingerprints.

``python tests/renovation_fingerprints.py --check`` compares with
``tests/data/renovation_baseline.json`` and writes nothing; ``python
tests/renovation_fingerprints.py`` rewrites it: run that only on a commit whose numbers are the
reference (it was recorded before the restructuring).
Entries were re-recorded since, each for a change of numbers made on purpose elsewhere:
``nmpc_osqp/pf_nmpc.c`` (the generated OSQP path maps the inaccurate infeasibility statuses as
the shared status map does) and the ``lmpc_light_realistic`` drop (the EKF's prediction with
chained sub-step Jacobians, merged from the branch that made it: equal to rounding, so the
estimated drop moves in the last bits). The two NMPC manifests (``library.json``) were
re-recorded when the settings gained the implicit integrator's fields (``integrator``,
``integrator_steps``, ``newton_iterations``), which the manifest lists; their C is unchanged.
The four drops were re-recorded when the air-relative planner replaced the earlier one (their
plans changed on purpose; the libraries and the controller steps did not move). The three
libraries' ``Makefile`` (the ``arm`` target of the Cortex-M7 build) and the NMPC's ``pf_nmpc.h``
(it names the shooting interval) were re-recorded when those were added; the C sources and the
steps did not move. The DAQP NMPC's ``pf_nmpc.c``, ``pf_nmpc_funcs.c``/``.h`` and
``pf_nmpc_daqp_alloc.c`` and the OSQP NMPC's ``pf_nmpc.c`` were re-recorded when the DAQP
library's condensing moved into the C, interval by interval (for its static RAM; the arena
sized without the spare quarter) and both libraries' shifted guess into ``grad_``; the Python
steps, the drops and the linear MPC's library did not move. The DAQP NMPC's ``pf_nmpc.c``,
``pf_nmpc.h``, its steps and the ``nmpc_perfect`` drop were re-recorded when the NMPC's DAQP
solves started from the last working set shifted by one interval (in Python and in the C): the
same QP solutions to rounding (the drop's metrics move in the last bits; its saturation
fraction, a count of commands at a rate or box bound, by 1.5 % of the steps, commands that sit
on a bound to the last bit); the other drops, the OSQP NMPC's and the linear MPC's libraries
did not move. Both NMPC libraries' files and the OSQP NMPC's rows and steps were re-recorded
when the RK4 sub-step chained its Jacobians in SX (``nmpc_rk4_sub(x, u, wind, A, B)``; the
OSQP twin's steps move in the last bits); the DAQP NMPC's steps and the drops did not move.
Both NMPC libraries (files, rows, steps), the ``nmpc_perfect`` drop and the linear MPC's
``pf_lmpc.h`` (the shared info struct's comment on ``sqp_iterations``) were re-recorded when the
RTI's cold start was bounded (``cold_iterations = 3`` on the first ``cold_steps = 4`` steps, in
Python and in the C): the drop's window errors moved by 4e-7 and 5e-6 m; the other drops, the
controller steps and the linear MPC's library C did not move. The ``nmpc_perfect`` drop was
re-recorded when the NMPC autopilot's energy feedforward brake started counting the rest of the
path segment by segment (``feedforward="path"``): an intended change of the flight; the
libraries, the controller steps and the other drops did not move.
``tests/test_renovation_baseline.py`` recomputes the fingerprints and compares them bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

VEHICLE = "warg-2006-seed-inertia"
BASELINE = Path(__file__).parent / "data" / "renovation_baseline.json"

# name -> (controller, DropScenario keywords)
DROPS: dict[str, tuple[str, dict[str, Any]]] = {
    "lmpc_perfect": ("lmpc", {}),
    "pp_perfect": ("pp", {}),
    "nmpc_perfect": ("nmpc", {}),
    "lmpc_light_realistic": ("lmpc", {"turbulence": "light", "sensors": "realistic",
                                      "seed": 1}),
}
ROWS = 12  # seeded controller rows per library


def _sha(*arrays: Any) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a))
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _hex(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value).hex() if math.isfinite(value) else repr(float(value))
    if isinstance(value, dict):
        return {str(k): _hex(v) for k, v in sorted(value.items())}
    if isinstance(value, list | tuple | np.ndarray):
        return [_hex(v) for v in np.asarray(value).ravel().tolist()]
    return repr(value)


def drop_fingerprint(name: str) -> dict[str, Any]:
    """The fingerprint of one drop of :data:`DROPS`."""
    from mpc_parafoil.flight.drop import DropScenario, run_drop

    controller, kwargs = DROPS[name]
    result = run_drop(DropScenario(vehicle=VEHICLE, **kwargs), controller)
    log = result.log
    refs = {k: _sha(np.asarray(v, float)) for k, v in sorted(log.references.items())}
    return {
        "end": log.end,
        "samples": len(log.t),
        "final_x": _hex(log.x[-1]),
        "u_cmd_sum": _hex(np.sum(log.u_cmd, axis=0)),
        "plant": _sha(log.t, log.x, log.u_cmd, log.u, log.wind, log.saturated),
        "navigation": _sha(log.est_t, log.est_x, log.est_wind),
        "control": _sha(log.ctrl_t, log.iterations),
        "status": hashlib.sha256("|".join(map(str, log.status)).encode()).hexdigest(),
        "fallback": hashlib.sha256("|".join(map(str, log.fallback)).encode()).hexdigest(),
        "references": refs,
        "metrics": _hex({k: v for k, v in result.metrics.items() if "solve_time" not in k}),
    }


def _file_sha(path: Path) -> str:
    """SHA-256 of a generated file without OSQP's generation-time stamp line."""
    lines = path.read_bytes().splitlines(keepends=True)
    return hashlib.sha256(b"".join(line for line in lines
                                   if b"autogenerated by OSQP on" not in line)).hexdigest()


def _controllers() -> dict[str, tuple[Any, Any]]:
    """name -> (codegen module, controller) of the generated libraries."""
    import mpc_parafoil.codegen.lmpc as gen_l
    import mpc_parafoil.codegen.nmpc as gen_n
    from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
    from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
    from mpc_parafoil.model import build_model
    from mpc_parafoil.model.vehicle import load_vehicle

    model = build_model(load_vehicle(VEHICLE), "rigid6")
    return {
        "lmpc": (gen_l, LinearMPC(model, LinearMPCSettings())),
        "nmpc_daqp": (gen_n, NonlinearMPC(model, NMPCSettings())),
        "nmpc_osqp": (gen_n, NonlinearMPC(model, NMPCSettings(qp_solver="osqp"))),
    }


def library_fingerprints() -> dict[str, Any]:
    """SHA-256 of every generated file and of the Python controller on seeded rows."""
    out: dict[str, Any] = {}
    for name, (gen, ctrl) in _controllers().items():
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp) / name
            gen.generate(ctrl, folder, VEHICLE)
            files = {str(f.relative_to(folder)): _file_sha(f)
                     for f in sorted(folder.rglob("*")) if f.is_file()}
        rows = gen.sample_rows(ctrl, ROWS, 0)
        u, _, its = gen.python_steps(ctrl, rows)
        out[name] = {"files": files, "rows": _sha(rows), "steps": _sha(u, its),
                     "u_last": _hex(u[-1])}
    return out


def fingerprints() -> dict[str, Any]:
    """All fingerprints: ``{"drops": {...}, "libraries": {...}}``."""
    return {"vehicle": VEHICLE,
            "drops": {name: drop_fingerprint(name) for name in DROPS},
            "libraries": library_fingerprints()}


def _main(argv: list[str]) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="Record (or with --check compare) the fingerprints "
                                             "of tests/data/renovation_baseline.json.")
    ap.add_argument("--check", action="store_true",
                    help="compare with the recorded file and write nothing (exit 1 on a change)")
    args = ap.parse_args(argv)
    data = fingerprints()
    if args.check:
        recorded = json.loads(BASELINE.read_text())
        changed = sorted(f"{group}/{name}" for group in ("drops", "libraries")
                         for name in set(data[group]) | set(recorded[group])
                         if data[group].get(name) != recorded[group].get(name))
        print("\n".join(changed) if changed else "fingerprints unchanged", file=sys.stderr)
        return 1 if changed else 0
    BASELINE.parent.mkdir(parents=True, exist_ok=True)
    BASELINE.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    print(f"wrote {BASELINE}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
