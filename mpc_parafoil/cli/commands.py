"""The work behind each ``mpc-parafoil`` subcommand: call the library, print, write files.

:mod:`mpc_parafoil.cli.parser` parses the arguments and hands the namespace to one of the ``cmd_*``
functions here; each returns the exit code.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np

from mpc_parafoil._argtypes import EXIT_OK, PROG, SEED_VEHICLE
from mpc_parafoil.analysis.linearize import linearize
from mpc_parafoil.analysis.modes import linear_report
from mpc_parafoil.analysis.polar import TurnPerformance, glide_polar, turn_performance
from mpc_parafoil.analysis.stiffness import warn_fast_modes
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.errors import MpcParafoilError, SettingsError, TrimError
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.planner import (
    PlannerSettings,
    WindowTarget,
    plan,
)
from mpc_parafoil.jsonio import print_json, to_json
from mpc_parafoil.model import ModelOptions, ParafoilModel, build_model
from mpc_parafoil.model.vehicle import DEFAULT_VEHICLE, available_vehicles, load_vehicle
from mpc_parafoil.plots import (
    plot_comparison,
    plot_plan,
    plot_polar,
    plot_trajectory,
    plot_wind,
)
from mpc_parafoil.simulation.simulate import release_state, simulate
from mpc_parafoil.simulation.trajectory import FAILURE_STATUSES, Trajectory
from mpc_parafoil.world.wind import ConstantWind, wind_from_spec

__all__ = [
    "cmd_drop",
    "cmd_linearize",
    "cmd_plan",
    "cmd_polar",
    "cmd_simulate",
    "cmd_trim",
    "cmd_vehicles",
]


_TRIM_UNITS: dict[str, str] = {
    "airspeed": "m/s", "alpha_deg": "deg", "beta_deg": "deg", "theta_deg": "deg",
    "phi_deg": "deg", "u": "m/s", "v": "m/s", "w": "m/s", "glide_ratio": "",
    "sink_rate": "m/s", "turn_rate_deg_s": "deg/s", "residual": "",
}



# ---------------------------------------------------------------------------- helpers
def _model(vehicle: str | Path, formulation: str, munk: bool) -> ParafoilModel:
    model = build_model(load_vehicle(vehicle), formulation, ModelOptions(munk_moment=munk))
    warn_fast_modes(model)
    return model



def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}" if abs(value) >= 1e-12 else "0"  # no round-off noise as 1e-24
    return str(value)


def _table(columns: Sequence[Sequence[str]], rows: Sequence[Sequence[Any]],
           left: Sequence[int] = ()) -> list[str]:
    """Text table: a header line, a unit line, one line per row; columns in ``left`` are
    left-aligned, the others right-aligned."""
    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max(len(name), len(unit), *(len(r[k]) for r in cells))
              for k, (name, unit) in enumerate(columns)]
    lines = ["  ".join(text.ljust(w) if k in left else text.rjust(w)
                       for k, (text, w) in enumerate(zip(line, widths, strict=True)))
             for line in ([c[0] for c in columns], [c[1] for c in columns], *cells)]
    return ["  " + line.rstrip() for line in lines]


def _matrix(name: str, matrix: np.ndarray, rows: Sequence[str], cols: Sequence[str]) -> list[str]:
    """A labelled matrix, one line per row."""
    width = max(len(r) for r in rows)
    lines = [f"  {name}" + " " * (width - len(name)) + "".join(f"{c:>11}" for c in cols)]
    for label, row in zip(rows, matrix, strict=True):
        lines.append(f"  {label:<{width}}" + "".join(f"{v:>11.4g}" for v in row))
    return lines


def _out_folder(out: Path) -> Path:
    if out.exists() and not out.is_dir():
        raise OSError(f"--out: expected a folder, got the existing file {str(out)!r}")
    out.mkdir(parents=True, exist_ok=True)
    return out


# ---------------------------------------------------------------------------- subcommands
def _wind_field(args: argparse.Namespace, model: ParafoilModel) -> Any:
    """The wind of the simulate command: --wind plus --wind-speed/--shear/--turbulence."""
    if args.wind_speed == 0.0 and args.turbulence == "none" and args.wind is None:
        return None
    parts: list[Any] = []
    if args.wind is not None:
        parts.append(ConstantWind.from_neu(args.wind))
    if args.wind_speed > 0.0 or args.turbulence != "none":
        airspeed = sink = None
        if args.turbulence != "none":
            tp = trim(model, args.brake, 0.0)
            airspeed, sink = tp.airspeed, tp.sink_rate
        parts.append(wind_from_spec(
            speed=args.wind_speed, from_deg=args.wind_from, shear=args.shear,
            turbulence=args.turbulence, seed=args.seed, dt=args.dt, airspeed=airspeed,
            duration=args.duration + args.dt, release_altitude=args.altitude, sink_rate=sink))
    return parts[0] if len(parts) == 1 else sum(parts[1:], parts[0])


def cmd_simulate(args: argparse.Namespace, argv: Sequence[str]) -> int:
    controls = (args.brake, args.aileron)
    models = [_model(args.vehicle, args.formulation, args.munk)]
    wind = _wind_field(args, models[0])
    x0 = release_state(altitude=args.altitude, u=args.u0, w=args.w0, wind=wind)
    if args.compare:
        other = "seed6" if args.formulation == "rigid6" else "rigid6"
        # ninedof is compared with rigid6 of the same vehicle
        beside = args.vehicle if args.formulation == "ninedof" else DEFAULT_VEHICLE
        models.append(_model(SEED_VEHICLE if other == "seed6" else beside, other, args.munk))
    trajs: dict[str, Trajectory] = {}
    for model in models:  # the release state mapped to each model's states (ninedof: 18)
        traj = simulate(model, model.from_rigid6(x0), controls=controls, wind=wind,
                        t_final=args.duration, dt=args.dt, method=args.method,
                        compile=args.compile)
        trajs[f"{model.formulation} ({model.vehicle.name})"] = traj
    main_traj = next(iter(trajs.values()))

    out = _out_folder(args.out)
    outputs = [main_traj.to_csv(out / "trajectory.csv"), main_traj.to_npz(out / "trajectory.npz")]
    outputs += plot_trajectory(main_traj, out)
    if wind is not None:
        outputs.append(plot_wind(main_traj, out))
    summary: dict[str, Any] = {
        "vehicle": main_traj.meta.get("vehicle"),
        "formulation": main_traj.meta.get("formulation"),
        "munk_moment": args.munk,
        "delta_s": args.brake,
        "delta_a": args.aileron,
        "release_state": [float(v) for v in models[0].from_rigid6(x0)],
        "wind": {"constant_neu_m_s": list(args.wind) if args.wind is not None else None,
                 "speed_m_s": args.wind_speed, "from_deg": args.wind_from, "shear": args.shear,
                 "turbulence": args.turbulence, "seed": args.seed},
        "mean_wind_m_s": main_traj.wind.mean(axis=0).tolist(),
        "dt_s": args.dt,
        "method": args.method,
        "compiled": main_traj.meta.get("compiled", False),
        **main_traj.summary(),
    }
    if args.compare:
        other_traj = list(trajs.values())[1]
        outputs += [other_traj.to_csv(out / "compare_trajectory.csv"),
                    other_traj.to_npz(out / "compare_trajectory.npz")]
        outputs += plot_comparison(trajs, out, "compare_")
        summary["compare"] = {label: t.summary() for label, t in trajs.items()}
    summary["command"] = shlex.join([PROG, *argv])
    summary_path = out / "summary.json"
    outputs.append(summary_path)
    summary["outputs"] = [str(p) for p in outputs]
    summary_path.write_text(to_json(summary) + "\n",
                            encoding="utf-8")

    if args.json:
        print_json(summary)
        return EXIT_OK
    print(f"{summary['formulation']} on {summary['vehicle']}: delta_s = {args.brake:g}, "
          f"delta_a = {args.aileron:g}, release at {args.altitude:g} m, dt = {args.dt:g} s "
          f"({args.method})")
    for label, traj in trajs.items():
        s = traj.summary()
        print(f"  {label}: {s['status']} after {s['duration_s']:.2f} s, "
              f"{s['distance_m']:.1f} m flown, {s['altitude_lost_m']:.1f} m lost, "
              f"glide {_fmt(s['final_glide_ratio'])}, airspeed {s['final_airspeed_m_s']:.2f} m/s, "
              f"alpha {s['final_alpha_deg']:.2f} deg, sink {_fmt(s['final_sink_rate_m_s'])} m/s")
    print(f"  wrote {len(outputs)} files to {out}")
    return EXIT_OK


def cmd_trim(args: argparse.Namespace, argv: Sequence[str]) -> int:
    model = _model(args.vehicle, args.formulation, args.munk)
    point = trim(model, args.brake, args.aileron).to_dict()
    if args.json:
        print_json(point)
        return EXIT_OK
    print(f"trim of {model.vehicle.name} ({model.formulation}) at delta_s = {args.brake:g}, "
          f"delta_a = {args.aileron:g}")
    width = max(len(k) for k in point)
    for key, value in point.items():
        unit = _TRIM_UNITS.get(key, "")
        print(f"  {key:<{width}}  {_fmt(value)}{' ' + unit if unit else ''}")
    return EXIT_OK


# (row key, header, unit) of the readable polar tables
_GLIDE_COLUMNS = (("delta_s", "delta_s", ""), ("airspeed_m_s", "airspeed", "m/s"),
                  ("horizontal_speed_m_s", "horizontal", "m/s"), ("sink_rate_m_s", "sink", "m/s"),
                  ("glide_ratio", "glide", "ratio"), ("theta_deg", "theta", "deg"),
                  ("alpha_deg", "alpha", "deg"))
_TURN_COLUMNS = (("delta_a", "delta_a", ""), ("turn_rate_deg_s", "turn rate", "deg/s"),
                 ("bank_deg", "bank", "deg"), ("turn_radius_m", "radius", "m"),
                 ("sideslip_deg", "sideslip", "deg"), ("sink_rate_m_s", "sink", "m/s"),
                 ("airspeed_m_s", "airspeed", "m/s"))


def _row_table(columns: Sequence[tuple[str, str, str]], rows: Sequence[dict[str, Any]]) -> str:
    return "\n".join(_table([c[1:] for c in columns], [[r[c[0]] for c in columns] for r in rows]))


def cmd_polar(args: argparse.Namespace, argv: Sequence[str]) -> int:
    model = _model(args.vehicle, args.formulation, args.munk)
    polar = glide_polar(model, np.linspace(0.0, 1.0, args.brake_steps).round(12))
    turns: TurnPerformance | None = None
    unavailable: str | None = None
    try:
        ailerons = np.linspace(-1.0, 1.0, args.aileron_steps).round(12)
        turns = turn_performance(model, args.turn_brake, ailerons)
    except TrimError as exc:  # seed6 has no steady turn: report it, keep the glide polar
        unavailable = " ".join(str(exc).split())
    out = _out_folder(args.out)
    outputs = plot_polar(polar, turns, out)
    no_turns = {"max_turn_rate_deg_s": None, "min_turn_radius_m": None}
    result: dict[str, Any] = {
        "vehicle": polar.vehicle,
        "formulation": polar.formulation,
        "munk_moment": args.munk,
        "glide_polar": polar.rows(),
        "turn_brake": args.turn_brake,
        "turn_performance": turns.rows() if turns is not None else None,
        "turn_performance_unavailable": unavailable,
        "limits": {**polar.to_dict()["limits"],
                   **(turns.to_dict()["limits"] if turns is not None else no_turns)},
        "command": shlex.join([PROG, *argv]),
    }
    path = out / "polar.json"
    result["outputs"] = [str(p) for p in [*outputs, path]]
    path.write_text(to_json(result) + "\n",
                    encoding="utf-8")
    if args.json:
        print_json(result)
        return EXIT_OK
    limits = result["limits"]
    print(f"glide polar of {polar.vehicle} ({polar.formulation}), {len(polar)} brake settings")
    print(_row_table(_GLIDE_COLUMNS, result["glide_polar"]))
    print("  glide ratio {:.4g} .. {:.4g}, sink rate {:.4g} .. {:.4g} m/s, airspeed {:.4g} .. "
          "{:.4g} m/s".format(*limits["glide_ratio"], *limits["sink_rate_m_s"],
                              *limits["airspeed_m_s"]))
    where = (f"steady turns of {polar.vehicle} ({polar.formulation}) at delta_s = "
             f"{args.turn_brake:g}")
    if turns is None:
        print(f"{where}: unavailable ({unavailable})")
    else:
        print(f"{where}, {len(turns)} aileron settings")
        print(_row_table(_TURN_COLUMNS, result["turn_performance"]))
        print(f"  max turn rate {_cell(limits['max_turn_rate_deg_s'])} deg/s, min turn radius "
              f"{_cell(limits['min_turn_radius_m'])} m")
    print(f"  wrote {len(result['outputs'])} files to {out}")
    return EXIT_OK


def cmd_linearize(args: argparse.Namespace, argv: Sequence[str]) -> int:
    model = _model(args.vehicle, args.formulation, args.munk)
    point = trim(model, args.brake, args.aileron)
    lin = linearize(model, point, args.axes, keep_navigation=args.keep_navigation)
    report = linear_report(lin)
    disc = lin.discretize(args.dt) if args.dt is not None else None
    if disc is not None:
        report.update(Ad=disc.A.tolist(), Bd=disc.B.tolist(), dt=args.dt)
    if args.json:
        print_json(report)
        return EXIT_OK
    print(f"linearization of {model.vehicle.name} ({model.formulation}) at delta_s = "
          f"{args.brake:g}, delta_a = {args.aileron:g}: {args.axes} axes, {lin.nx} states "
          f"{' '.join(lin.state_names)}")
    print(f"  trim: airspeed {point.airspeed:.4g} m/s, glide ratio {point.glide_ratio:.4g}, "
          f"turn rate {_cell(math.degrees(point.turn_rate))} deg/s")
    rows = []
    for mode in report["modes"]:
        re_, im = mode["re"], mode["im"]
        eig = f"{re_:.4g} +/- {im:.4g}j" if im > 0.0 else f"{re_:.4g}"
        top = ", ".join(f"{k} {v:.2f}" for k, v in list(mode["participation"].items())[:3])
        rows.append([mode["name"], eig, mode["frequency_hz"], mode["damping"],
                     mode["time_constant_s"], top])
    columns = (("mode", ""), ("eigenvalue", "1/s"), ("frequency", "Hz"), ("damping", ""),
               ("time constant", "s"), ("top states", "share"))
    print("\n".join(_table(columns, rows, left=(0, 5))))
    if disc is not None:
        radius = float(np.max(np.abs(np.linalg.eigvals(disc.A))))
        print(f"zero-order-hold discretization, dt = {args.dt:g} s (spectral radius of Ad "
              f"{radius:.6g})")
        print("\n".join(_matrix("Ad", disc.A, lin.state_names, lin.state_names)))
        print("\n".join(_matrix("Bd", disc.B, lin.state_names, lin.input_names)))
    return EXIT_OK


def cmd_plan(args: argparse.Namespace, argv: Sequence[str]) -> int:
    model = _model(args.vehicle, args.formulation, args.munk)
    envelope = GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))
    wind = ConstantWind(args.wind_speed, args.wind_from).at(0.0, args.release)
    given = {"margin": args.margin, "final_length": args.final_length}
    kw: dict[str, Any] = {k: v for k, v in given.items() if v is not None}
    if args.final_length is not None:  # a short final also lowers the shortest one allowed
        kw["min_final_length"] = min(args.final_length, PlannerSettings().min_final_length)
    settings = PlannerSettings(**kw)
    result = plan(args.release, math.radians(args.heading), args.target, envelope, wind,
                  settings)
    out = _out_folder(args.out)
    outputs = plot_plan(result, out)
    doc: dict[str, Any] = {"vehicle": model.vehicle.name, "formulation": model.formulation,
                           "munk_moment": args.munk, **result.to_dict()}
    target = args.target
    if isinstance(target, WindowTarget):
        hit = target.crossing(result.path.waypoints)
        doc["window_crossing"] = None if hit is None else {
            "point": hit.point.tolist(), "lateral_m": hit.lateral, "vertical_m": hit.vertical,
            "inside": hit.inside}
    doc["command"] = shlex.join([PROG, *argv])
    path = out / "plan.json"
    doc["outputs"] = [str(p) for p in [*outputs, path]]
    path.write_text(to_json(doc) + "\n",
                    encoding="utf-8")
    if args.json:
        print_json(doc)
        return EXIT_OK
    what = (f"window at {_fmt(target.centre.tolist())} m, normal {target.normal_deg:g} deg"
            if isinstance(target, WindowTarget) else
            f"ground target at {_fmt(target.position.tolist())} m")
    totals = doc["totals"]
    print(f"plan for {model.vehicle.name} ({model.formulation}): {what}; release at "
          f"{_fmt(list(args.release))} m heading {args.heading:g} deg; wind "
          f"{args.wind_speed:g} m/s from {args.wind_from:g} deg")
    print(f"  {totals['pattern']}; turn radius {totals['turn_radius_m']:.1f} m, "
          f"{totals['loops']} loiter loops, authority {totals['authority']:.2f}, margin "
          f"{totals['margin']:g}")
    kinds = [result.leg_of_segment(i).kind for i in range(result.path.n_segments)]
    tracks = np.degrees(result.path.segment_tracks()) % 360.0
    glides = result.path.required_glide_ratios()
    rows = [[i, *(float(v) for v in wp),
             *((kinds[i], float(tracks[i]), float(glides[i])) if i < len(kinds) else
               (None, None, None))]
            for i, wp in enumerate(result.path.waypoints)]
    columns = (("wp", ""), ("north", "m"), ("east", "m"), ("up", "m"), ("next leg", ""),
               ("track", "deg"), ("glide", "ratio"))
    print("\n".join(_table(columns, rows, left=(4,))))
    print(f"  length {totals['length_m']:.1f} m, drop {totals['drop_m']:.1f} m, final "
          f"{totals['final_track_deg']:.1f} deg at glide ratio {totals['final_glide_ratio']:.3f}"
          + ("" if doc.get("window_crossing") is None else
             f"; window crossed {doc['window_crossing']['lateral_m']:+.2f} m lateral, "
             f"{doc['window_crossing']['vertical_m']:+.2f} m vertical"))
    print(f"  wrote {len(doc['outputs'])} files to {out}")
    return EXIT_OK


_DROP_KEYS = ("controller", "miss_distance_m", "window_lateral_error_m",
              "window_vertical_error_m", "through_window", "mean_solve_time_ms",
              "max_solve_time_ms", "saturation_fraction", "fallback_count")


def _drop_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The settings blocks of ``drop``: ``--settings`` on the drop's defaults, then
    ``--horizon`` and ``--dt`` on both MPCs."""
    from mpc_parafoil.flight.drop import DropScenario
    from mpc_parafoil.flight.settings_file import load_settings_file

    blocks = {} if args.settings is None else load_settings_file(args.settings)
    shortcuts = {k: v for k, v in (("horizon", args.horizon), ("dt", args.dt)) if v is not None}
    if shortcuts:
        defaults = DropScenario()
        given = " and ".join(f"--{k} {v:g}" for k, v in shortcuts.items())
        for name in ("lmpc", "nmpc"):
            try:
                blocks[name] = dataclasses.replace(blocks.get(name, getattr(defaults, name)),
                                                   **shortcuts)
            except MpcParafoilError as exc:
                raise SettingsError(f"{given}: change it; the {name} refuses it: {exc}"
                                    ) from exc
    return blocks


def _drop_plan_only(args: argparse.Namespace, scenario: Any) -> int:
    from mpc_parafoil.flight.drop import plan_drop

    planned, _, _ = plan_drop(scenario, _model(args.vehicle, "rigid6", False))
    if args.json:
        print_json(planned.to_dict())
        return EXIT_OK
    t = planned.to_dict()["totals"]
    print(f"plan: {t['pattern']}; brake {t['brake']:.2f}, authority {t['authority']:.2f}"
          f"{' (last resort)' if t['last_resort'] else ''}; turn radius in the air "
          f"{t['turn_radius_m']:.1f} m; {t['length_m']:.1f} m of path, {t['segments']} segments")
    return EXIT_OK


def cmd_drop(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from mpc_parafoil.flight.drop import DropScenario, run_drop
    from mpc_parafoil.plots.flight import plot_drop

    scenario = DropScenario(
        vehicle=str(args.vehicle), target=args.target, wind_speed=args.wind_speed,
        wind_from_deg=args.wind_from, turbulence=args.turbulence, sensors=args.sensors,
        seed=args.seed, dispersion=args.dispersion, release_height=args.release_height,
        release_distance=args.release_distance, **_drop_settings(args),
    )
    if args.plan_only:
        return _drop_plan_only(args, scenario)
    controllers = cast(tuple[Literal["lmpc", "pp", "nmpc"], ...],
                       {"both": ("lmpc", "pp"), "all": ("lmpc", "pp", "nmpc")}.get(
                           args.controller, (args.controller,)))
    model = _model(args.vehicle, "rigid6", False)
    results = {c: run_drop(scenario, c, model=model)
               for c in controllers}
    out = _out_folder(args.out)
    first = next(iter(results.values()))
    outputs = plot_drop({c: r.log for c, r in results.items()}, out, target=first.target,
                        path=first.plan.path)
    if getattr(args, "flight_log", False):  # the identification log format
        from mpc_parafoil.identification.simlog import write_drop_logs
        outputs += write_drop_logs(results, out, args.seed)
    rows = []
    for c, r in results.items():
        row = {"controller": c, **r.metrics, "end_reason": r.log.end_reason,
               "replans": r.log.meta.get("replans", [])}
        rows.append({**{k: row[k] for k in _DROP_KEYS}, **row})
    summary: dict[str, Any] = {
        "scenario": {"vehicle": scenario.vehicle, "target": scenario.target,
                     "wind_speed_m_s": scenario.wind_speed,
                     "wind_from_deg": scenario.wind_from, "turbulence": scenario.turbulence,
                     "sensors": scenario.sensors, "seed": scenario.seed,
                     "release_height_m": scenario.release_height,
                     "release_distance_m": scenario.release_distance,
                     "window_centre_m": list(scenario.window_centre),
                     "window_normal_deg": scenario.window_normal_deg},
        "settings_file": None if args.settings is None else str(args.settings),
        "settings": {name: dataclasses.asdict(getattr(scenario, name))
                     for name in ("lmpc", "pole_placement", "nmpc", "planner")},
        "plan": first.plan.to_dict(),
        "results": rows,
        "command": shlex.join([PROG, *argv]),
    }
    summary_path = out / "drop.json"
    outputs.append(summary_path)
    summary["outputs"] = [str(p) for p in outputs]
    summary_path.write_text(to_json(summary) + "\n",
                            encoding="utf-8")
    if args.json:
        print_json(rows[0] if len(rows) == 1 else summary)
        return EXIT_OK
    print(f"guided drop of {scenario.vehicle}: {scenario.target} target, released "
          f"{scenario.release_height:g} m above and {scenario.release_distance:g} m before it, "
          f"wind {scenario.wind_speed:g} m/s from {scenario.wind_from:g} deg, turbulence "
          f"{scenario.turbulence}, {scenario.sensors} navigation, seed {scenario.seed}")
    cols = [("controller", ""), ("through window", ""), ("lateral error", "m"),
            ("vertical error", "m"), ("miss distance", "m"), ("mean solve", "ms"),
            ("max solve", "ms"), ("saturated", "fraction"), ("fallbacks", "")]
    def through(r: dict[str, Any]) -> str:
        if scenario.target != "window":
            return "-"
        return "yes" if r["through_window"] else "no"

    print("\n".join(_table(cols, [[r["controller"], through(r),
                                   r["window_lateral_error_m"], r["window_vertical_error_m"],
                                   r["miss_distance_m"], r["mean_solve_time_ms"],
                                   r["max_solve_time_ms"], r["saturation_fraction"],
                                   r["fallback_count"]] for r in rows], left=(0, 1))))
    for res in rows:
        if res["end"] in FAILURE_STATUSES:
            print(f"  {res['controller']}: failed flight, {res['end']}: {res['end_reason']} "
                  f"(no miss distance)")
    print(f"  wrote {len(outputs)} files to {out}")
    return EXIT_OK


def cmd_vehicles(args: argparse.Namespace, argv: Sequence[str]) -> int:
    listing = {name: load_vehicle(name).description for name in available_vehicles()}
    if args.json:
        print_json(listing)
        return EXIT_OK
    width = max((len(n) for n in listing), default=0)
    for name, description in listing.items():
        marker = " (default)" if name == DEFAULT_VEHICLE else ""
        print(f"{name:<{width}}  {description}{marker}")
    return EXIT_OK


