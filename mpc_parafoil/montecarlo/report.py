"""``summary.json`` and ``report.md`` of a study: the command line, tables, comparisons, files."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mpc_parafoil.jsonio import jsonable
from mpc_parafoil.montecarlo.schema import Study

__all__ = ["jsonable", "write_report"]


def _f(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _ci(pair: Any, digits: int = 3) -> str:
    if not pair or any(v is None or not math.isfinite(v) for v in pair):
        return ""
    return f" [{pair[0]:.{digits}f}, {pair[1]:.{digits}f}]"


def _values(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                     for k, v in values.items()) or "(one cell)"


def _cells_table(summary: dict[str, Any]) -> list[str]:
    lines = ["| cell | controller | n | refused / failed | hits | hit rate [95 % CI] "
             "| CEP50 m [95 % CI] | CEP90 m [95 % CI] | cross-track RMS m | mean solve ms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in summary["cells"]:
        hits = f"{c['hits']}/{c['n_window']}" if c["n_window"] else "-"
        lines.append(
            f"| {_values(c['values'])} | {c['controller']} | {c['n']} | "
            f"{c['n_guidance_error']} / {c['n_error']} | {hits} | "
            f"{_f(c['hit_rate'], 2)}{_ci(c['hit_rate_ci95'], 2)} | "
            f"{_f(c['cep50_m'])}{_ci(c['cep50_ci95'])} | {_f(c['cep90_m'])}{_ci(c['cep90_ci95'])}"
            f" | {_f(c['cross_track_rms_m'])} | {_f(c['mean_solve_time_ms'])} |")
    return lines


def _comparisons(summary: dict[str, Any]) -> list[str]:
    if not summary["comparisons"]:
        return []
    lines = ["", "## Who wins where", "",
             "Paired over the drops both controllers flew with the same seed; CEP50 difference "
             "`a - b` with its paired-bootstrap 95 % interval; a winner is named only when the "
             "interval excludes 0 over at least 5 pairs.", "",
             "| cell | a | b | pairs | CEP50 a - b (m) [95 % CI] | relative to b | hit rate a - b "
             "| winner |", "|---|---|---|---|---|---|---|---|"]
    for c in summary["comparisons"]:
        rel = c["cep50_relative"]
        lines.append(
            f"| {_values(c['values'])} | {c['a']} | {c['b']} | {c['pairs']} | "
            f"{_f(c['cep50_difference_m'])}{_ci(c['cep50_difference_ci95'])} | "
            f"{_f(100 * rel, 0) + ' %' if isinstance(rel, float) and math.isfinite(rel) else '-'}"
            f" | {_f(c['hit_rate_difference'], 2)} | {c['winner'] or 'no clear winner'} |")
    return lines


def _fault_table(summary: dict[str, Any]) -> list[str]:
    faults = summary.get("fault_comparisons")
    if not faults:
        return []
    lines = ["", "## Faults against the fault-free baseline", "",
             "Each fault's drops paired with the baseline's (`fault = none`, same cell otherwise, "
             "same seeds); CEP50 difference `fault - baseline` with its paired-bootstrap 95 % "
             "interval; `worse` / `better` only when the interval excludes 0 over at least 5 "
             "pairs.", "",
             "| cell | controller | pairs | CEP50 fault - baseline (m) [95 % CI] | relative | "
             "hit rate fault - baseline | verdict |", "|---|---|---|---|---|---|---|"]
    for c in faults:
        rel = c["cep50_relative"]
        lines.append(
            f"| {_values(c['values'])} | {c['controller']} | {c['pairs']} | "
            f"{_f(c['cep50_difference_m'])}{_ci(c['cep50_difference_ci95'])} | "
            f"{_f(100 * rel, 0) + ' %' if isinstance(rel, float) and math.isfinite(rel) else '-'}"
            f" | {_f(c['hit_rate_difference'], 2)} | {c['verdict']} |")
    return lines


def _factors(summary: dict[str, Any]) -> list[str]:
    lines: list[str] = []
    for key, table in summary["by_factor"].items():
        lines += ["", f"### By {key}", "", "| value | controller | n | hit rate [95 % CI] | "
                  "CEP50 m [95 % CI] | CEP90 m |", "|---|---|---|---|---|---|"]
        for value, per in table.items():
            for label, s in per.items():
                lines.append(f"| {value} | {label} | {s['n']} | {_f(s['hit_rate'], 2)}"
                             f"{_ci(s['hit_rate_ci95'], 2)} | {_f(s['cep50_m'])}"
                             f"{_ci(s['cep50_ci95'])} | {_f(s['cep90_m'])} |")
    return ["", "## Breakdown by factor", *lines] if lines else []


def _choice(summary: dict[str, Any]) -> list[str]:
    choice = summary.get("choice")
    if not choice:
        return []
    chosen = choice["chosen"]
    limit = choice["max_mean_solve_time_ms"]
    text = "none within the budget" if chosen is None else (
        f"{_values(chosen['values'])} ({chosen['controller']}): {choice['metric']} = "
        f"{_f(chosen[choice['metric']])}, mean solve {_f(chosen['mean_solve_time_ms'])} ms")
    return ["", "## Tuning choice", "",
            f"Smallest `{choice['metric']}` on the Pareto front of {choice['metric']} against "
            f"mean solve time" + (f", within {limit:g} ms" if limit is not None else "") + ":",
            "", f"**{text}** ({len(choice['pareto'])} cells on the front; see `pareto.png`). "
            "Solve times are wall clock on this machine, so the front can move between runs."]


def _simulate(summary: dict[str, Any]) -> list[str]:
    lines = ["| case | model | end | duration s | mean glide ratio | final airspeed m/s | "
             "final alpha deg | final pitch deg | final u, v, w m/s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for f in summary["flights"]:
        uvw = ", ".join(_f(f.get(f"final_body_velocity_m_s_{k}"), 2) for k in range(3))
        lines.append(f"| {f['case']} | {f['model']} | {f['end']} | {_f(f['duration_s'], 2)} | "
                     f"{_f(f['mean_glide_ratio'], 2)} | {_f(f['final_airspeed_m_s'], 2)} | "
                     f"{_f(f['final_alpha_deg'], 2)} | {_f(f['final_euler_deg_1'], 2)} | "
                     f"{uvw} |")
    lines += ["", "Seed figures reproduced: "
              + "; ".join(f"{case}: {', '.join(figs) or '-'}"
                          for case, figs in summary["figures"].items())
              + ". The `<case>_fig4_1x_*.png` overlays use the layout of the seed's figures "
                "4.10-4.15 for every case (for `braking`, `braking_fig4_10_position.png`, "
                "`braking_fig4_11_body_velocity.png` and `braking_fig4_12_euler_angles.png` are "
                "the seed's 4.17-4.19); `<case>_inputs.png` are its figures 4.9 and 4.16."]
    return lines


def write_report(study: Study, summary: dict[str, Any], out: Path,
                 outputs: list[Path]) -> list[Path]:
    """Write ``summary.json`` and ``report.md``.

    Parameters
    ----------
    study : Study
    summary : dict
        From :func:`~mpc_parafoil.montecarlo.summary.summarize`, with ``command``.
    out : Path
        Output folder.
    outputs : list of Path
        Files already written (listed in both).

    Returns
    -------
    list of Path
        ``summary.json`` and ``report.md``.
    """
    summary_path, report_path = out / "summary.json", out / "report.md"
    files = [p.name for p in outputs] + [summary_path.name, report_path.name]
    summary["outputs"] = files
    summary_path.write_text(json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n",
                            encoding="utf-8")
    rate = summary.get("drops_per_minute")
    lines = [f"# Study `{study.name}`", "", study.description, "",
             "Command:", "", "```sh", summary.get("command", ""), "```", "",
             f"- definition: `{study.path}` (copied as `study.toml`), fingerprint "
             f"`{summary['fingerprint'][:16]}`",
             f"- master seed {study.seed}; {study.n} drop(s) per controller and cell; "
             f"{summary['drops']} of {summary['planned_drops']} drops recorded; statuses "
             f"{summary['status_counts']}",
             f"- this run flew {summary.get('flown_now', 0)} drops in "
             f"{_f(summary.get('wall_time_s'), 1)} s"
             + (f" ({rate:.1f} drops/min)" if rate else ""),
             "", "## Results", ""]
    lines += _simulate(summary) if study.kind == "simulate" else _cells_table(summary)
    if study.kind == "drops":
        lines += ["", "n: drops flown to the end; refused: the planner or the guidance refused "
                  "the drop (GuidanceError); failed: another package error, or a flight that "
                  "diverged, reached the pitch singularity or stalled. Hit rate among "
                  "window drops flown; CEP over the miss distances of the drops flown "
                  "(2000 bootstrap resamples, fixed seeds)."]
        lines += _comparisons(summary) + _fault_table(summary) + _factors(summary) \
            + _choice(summary)
    lines += ["", "## Files", ""] + [f"- `{name}`" for name in files] + [""]
    report_path.write_text("\n".join(lines), encoding="utf-8")
    return [summary_path, report_path]
