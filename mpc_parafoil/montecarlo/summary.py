"""The summary of a study: per controller and cell, comparisons, factor breakdowns, tuning choice.

:func:`summarize` turns the rows of a study into the dictionary written as ``summary.json``
(and printed by ``study run --json``). Per controller and cell it gives ``n`` (drops flown to
the end), the refused (``n_guidance_error``) and failed (``n_error``: a package error, or a
flight that ended ``diverged``, ``pitch_singularity`` or ``stall``) drops, ``hit_rate``
through the window among the window drops flown with its Wilson 95 % interval, ``cep50_m`` and
``cep90_m`` with percentile-bootstrap 95 % intervals, the mean cross-track RMS, control effort,
saturation and solve times. Comparisons pair the drops two controllers flew with the same seed
(:mod:`~mpc_parafoil.montecarlo.stats`); in a study with a ``fault`` axis, each fault's drops are
also paired with the fault-free baseline's (same cell otherwise, same seeds).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import combinations
from typing import Any

import numpy as np

from mpc_parafoil.montecarlo.answer import study_answer
from mpc_parafoil.montecarlo.schema import NO_FAULT, Study
from mpc_parafoil.montecarlo.stats import (
    bootstrap_quantile,
    paired_quantile_difference,
    wilson_interval,
)
from mpc_parafoil.montecarlo.tasks import cell_values

__all__ = ["CHOOSE_METRICS", "MIN_PAIRS", "group_stats", "summarize"]

CHOOSE_METRICS: tuple[str, ...] = ("cep50_m", "cep90_m", "mean_miss_m", "cross_track_rms_m")
"""Summary metrics a tuning study may minimise (``[choose] metric``)."""

MIN_PAIRS = 5
"""Fewest paired drops before a comparison names a winner."""


def _seed(*parts: int) -> int:
    return int(np.random.SeedSequence([int(p) for p in parts]).generate_state(1)[0])


def _mean(rows: Sequence[dict[str, Any]], key: str) -> float:
    x = [float(r[key]) for r in rows if isinstance(r.get(key), int | float)
         and not isinstance(r.get(key), bool) and math.isfinite(float(r[key]))]
    return float(np.mean(x)) if x else math.nan


def _finite(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    out = []
    for r in rows:
        v = r.get(key)
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v):
            out.append(float(v))
    return out


def group_stats(rows: Sequence[dict[str, Any]], seed: int) -> dict[str, Any]:
    """Statistics of a group of drops (one controller in one cell, or any other grouping).

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`~mpc_parafoil.montecarlo.tasks.fly_drop`.
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        ``n``, ``n_guidance_error``, ``n_error``, ``n_window``, ``hits``, ``hit_rate``,
        ``hit_rate_ci95``, ``cep50_m``, ``cep50_ci95``, ``cep90_m``, ``cep90_ci95``,
        ``mean_miss_m``, ``cross_track_rms_m``, ``effort_da``, ``effort_rate``,
        ``saturation_fraction``, ``mean_solve_time_ms``, ``max_solve_time_ms``,
        ``mean_wall_time_s``.
    """
    ok = [r for r in rows if r.get("status") == "ok"]
    window = [r for r in ok if r.get("target") == "window"]
    hits = sum(bool(r.get("through_window")) for r in window)
    misses = _finite(ok, "miss_distance_m")
    c50 = bootstrap_quantile(misses, 0.5, seed)
    c90 = bootstrap_quantile(misses, 0.9, seed + 1)
    max_solve = _finite(ok, "max_solve_time_ms")
    return {
        "n": len(ok),
        "n_guidance_error": sum(r.get("status") == "guidance_error" for r in rows),
        "n_error": sum(r.get("status") not in ("ok", "guidance_error") for r in rows),
        "n_window": len(window),
        "hits": hits,
        "hit_rate": hits / len(window) if window else math.nan,
        "hit_rate_ci95": list(wilson_interval(hits, len(window))),
        "cep50_m": c50[0], "cep50_ci95": [c50[1], c50[2]],
        "cep90_m": c90[0], "cep90_ci95": [c90[1], c90[2]],
        "mean_miss_m": _mean(ok, "miss_distance_m"),
        "cross_track_rms_m": _mean(ok, "cross_track_rms_m"),
        "effort_da": _mean(ok, "effort_da"),
        "effort_rate": _mean(ok, "effort_rate"),
        "saturation_fraction": _mean(ok, "saturation_fraction"),
        "mean_solve_time_ms": _mean(ok, "mean_solve_time_ms"),
        "max_solve_time_ms": max(max_solve) if max_solve else math.nan,
        "mean_wall_time_s": _mean(rows, "wall_time_s"),
    }


def _compare(study: Study, cell: int, a: str, b: str, rows_a: list[dict[str, Any]],
             rows_b: list[dict[str, Any]]) -> dict[str, Any]:
    by_rep_b = {r["replicate"]: r for r in rows_b if r.get("status") == "ok"}
    pairs = [(r, by_rep_b[r["replicate"]]) for r in rows_a
             if r.get("status") == "ok" and r["replicate"] in by_rep_b
             and math.isfinite(r.get("miss_distance_m", math.nan))
             and math.isfinite(by_rep_b[r["replicate"]].get("miss_distance_m", math.nan))]
    ma = [p[0]["miss_distance_m"] for p in pairs]
    mb = [p[1]["miss_distance_m"] for p in pairs]
    diff, low, high = paired_quantile_difference(ma, mb, 0.5, _seed(study.seed, cell, 7))
    winner = None
    if len(pairs) >= MIN_PAIRS and math.isfinite(low) and (low > 0 or high < 0):
        winner = b if diff > 0 else a
    window = [p for p in pairs if p[0].get("target") == "window"]
    hits_a = sum(bool(p[0].get("through_window")) for p in window)
    hits_b = sum(bool(p[1].get("through_window")) for p in window)
    cep_b = float(np.quantile(mb, 0.5)) if mb else math.nan
    return {
        "cell": cell, "values": cell_values(study, cell), "a": a, "b": b, "pairs": len(pairs),
        "cep50_difference_m": diff, "cep50_difference_ci95": [low, high],
        "cep50_relative": diff / cep_b if cep_b and math.isfinite(cep_b) else math.nan,
        "hit_rate_difference": (hits_a - hits_b) / len(window) if window else math.nan,
        "winner": winner,
    }


def _fault_comparisons(study: Study, groups: dict[tuple[int, str], list[dict[str, Any]]]
                       ) -> list[dict[str, Any]]:
    """Each fault against the fault-free baseline, per controller, paired by replicate."""
    axis = next((a for a in study.grid if a.key == "fault"), None)
    if axis is None or NO_FAULT not in axis.values:
        return []
    def rest(values: dict[str, Any]) -> str:
        return repr({k: v for k, v in values.items() if k != "fault"})
    baseline = {rest(cell_values(study, c)): c for c in range(study.n_cells)
                if cell_values(study, c)["fault"] == NO_FAULT}
    out = []
    for cell in range(study.n_cells):
        values = cell_values(study, cell)
        if values["fault"] == NO_FAULT:
            continue
        base = baseline[rest(values)]
        for label in study.labels:
            c = _compare(study, cell, values["fault"], NO_FAULT, groups.get((cell, label), []),
                         groups.get((base, label), []))
            low, high = c["cep50_difference_ci95"]
            verdict = "no clear difference"
            if c["pairs"] >= MIN_PAIRS and math.isfinite(low):
                verdict = "worse" if low > 0 else "better" if high < 0 else verdict
            out.append({"cell": cell, "values": values, "fault": values["fault"],
                        "controller": label, "baseline_cell": base, "pairs": c["pairs"],
                        "cep50_difference_m": c["cep50_difference_m"],
                        "cep50_difference_ci95": c["cep50_difference_ci95"],
                        "cep50_relative": c["cep50_relative"],
                        "hit_rate_difference": c["hit_rate_difference"], "verdict": verdict})
    return out


def _choose(study: Study, cells: list[dict[str, Any]]) -> dict[str, Any] | None:
    metric = study.choose_metric
    if not metric:
        return None
    points = [c for c in cells if math.isfinite(c[metric])
              and math.isfinite(c["mean_solve_time_ms"])]
    front = []
    for c in points:
        dominated = any(o is not c and o[metric] <= c[metric]
                        and o["mean_solve_time_ms"] <= c["mean_solve_time_ms"]
                        and (o[metric] < c[metric]
                             or o["mean_solve_time_ms"] < c["mean_solve_time_ms"])
                        for o in points)
        if not dominated:
            front.append(c)
    allowed = [c for c in front if c["mean_solve_time_ms"] <= study.choose_max_solve_ms]
    best = min(allowed, key=lambda c: (c[metric], c["mean_solve_time_ms"]), default=None)
    return {
        "metric": metric,
        "max_mean_solve_time_ms": study.choose_max_solve_ms
        if math.isfinite(study.choose_max_solve_ms) else None,
        "pareto": [{"cell": c["cell"], "controller": c["controller"]} for c in front],
        "chosen": None if best is None else {
            "cell": best["cell"], "controller": best["controller"], "values": best["values"],
            metric: best[metric], "mean_solve_time_ms": best["mean_solve_time_ms"]},
    }


def _by_factor(study: Study, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    axes = [a for a in (*study.grid, *study.sample) if a.uniform is None and len(a.values) > 1]
    for k, axis in enumerate(axes):
        table: dict[str, Any] = {}
        for v in axis.values:
            recorded = " ".join(str(x) for x in v) if isinstance(v, tuple) else v  # as in rows
            table[str(v)] = {
                label: group_stats([r for r in rows if r.get(axis.key) == recorded
                                    and r["controller"] == label],
                                   _seed(study.seed, 1000 + k, j))
                for j, label in enumerate(study.labels)}
        out[axis.key] = table
    return out


def _simulate_summary(study: Study, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    keys = ("end", "duration_s", "distance_m", "altitude_lost_m", "mean_glide_ratio",
            "final_glide_ratio", "final_airspeed_m_s", "final_alpha_deg", "final_euler_deg_1",
            "final_body_velocity_m_s_0", "final_body_velocity_m_s_1",
            "final_body_velocity_m_s_2")
    flights = [{"case": study.cases[r["cell"]].name, "model": r["controller"],
                **{k: r.get(k) for k in keys}} for r in rows]
    return {"flights": flights,
            "figures": {c.name: list(c.figures) for c in study.cases}}


def summarize(study: Study, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Everything ``summary.json`` holds, from a study's rows.

    Parameters
    ----------
    study : Study
    rows : sequence of dict
        One per drop (any order).

    Returns
    -------
    dict
        ``study``, ``file``, ``kind``, ``master_seed``, ``n_per_cell``, ``drops``,
        ``status_counts``; for ``drops`` studies ``cells`` (per controller and cell: the
        :func:`group_stats` with ``cell``, ``values``, ``controller``), ``comparisons``
        (pairwise, per cell: paired CEP50 difference with its interval, and the winner when
        the interval excludes 0), ``by_factor`` and ``choice`` (tuning studies); for
        ``simulate`` studies ``flights`` and ``figures``. With a ``fault`` grid axis holding
        ``"none"``, also ``fault_comparisons``: per fault cell and controller, against the
        baseline cell (``baseline_cell``), ``pairs``, the paired CEP50 difference fault -
        baseline with its interval, ``cep50_relative``, ``hit_rate_difference`` and
        ``verdict`` (``worse`` or ``better`` when the interval excludes 0 over at least 5
        pairs).
    """
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    out: dict[str, Any] = {
        "study": study.name, "description": study.description, "file": study.path,
        "fingerprint": study.fingerprint(), "kind": study.kind, "master_seed": study.seed,
        "n_per_cell": study.n, "drops": len(rows), "planned_drops": study.n_drops,
        "status_counts": dict(sorted(statuses.items())),
    }
    if study.kind == "simulate":
        return {**out, **_simulate_summary(study, rows)}
    groups: dict[tuple[int, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((int(r["cell"]), str(r["controller"])), []).append(r)
    cells = []
    for cell in range(study.n_cells):
        for j, label in enumerate(study.labels):
            stats = group_stats(groups.get((cell, label), []), _seed(study.seed, cell, j))
            cells.append({"cell": cell, "values": cell_values(study, cell),
                          "controller": label, **stats})
    comparisons = [
        _compare(study, cell, a, b, groups.get((cell, a), []), groups.get((cell, b), []))
        for cell in range(study.n_cells) for a, b in combinations(study.labels, 2)]
    out.update({"cells": cells, "comparisons": comparisons,
                "by_factor": _by_factor(study, rows), "choice": _choose(study, cells),
                "answer": study_answer(cells, study.n)})
    faults = _fault_comparisons(study, groups)
    if faults:
        out["fault_comparisons"] = faults
    return out
