"""The answer of a ``drops`` study in a few lines: the best cell, its interval, and whether it
beats the runner-up at 95 %, with a warning when the drops per cell are too few to tell.

The cells (one controller in one grid cell) are ranked by window hit rate when the target is a
window, ties (and ground targets) broken by CEP50. "Beats" means the 95 % interval of the
difference excludes 0: Newcombe's interval of the hit-rate difference
(:func:`~mpc_parafoil.montecarlo.stats.newcombe_difference`), or for a ground target
non-overlapping bootstrap intervals of CEP50.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from mpc_parafoil.montecarlo.stats import newcombe_difference

__all__ = ["drops_to_separate", "study_answer"]

_MAX_DROPS = 10_000


def drops_to_separate(rate_1: float, rate_2: float) -> int | None:
    """Fewest drops per cell at which hit rates ``rate_1 > rate_2`` (as observed) would be
    told apart at 95 % by Newcombe's interval; ``None`` if equal or beyond 10,000."""
    if not rate_1 > rate_2:
        return None
    n = 1
    while n <= _MAX_DROPS:
        _, low, _ = newcombe_difference(round(rate_1 * n), n, round(rate_2 * n), n)
        if low > 0.0 and round(rate_1 * n) > round(rate_2 * n):
            return n
        n = n + 1 if n < 64 else int(n * 1.1) + 1
    return None


def _name(cell: dict[str, Any]) -> str:
    values = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in cell["values"].items())
    return f"{cell['controller']}" + (f" ({values})" if values else "")


def _finite(x: Any) -> float:
    return float(x) if isinstance(x, int | float) and math.isfinite(x) else math.inf


def study_answer(cells: Sequence[dict[str, Any]], n_per_cell: int) -> dict[str, Any] | None:
    """The best cell against the runner-up, and the warnings.

    Parameters
    ----------
    cells : sequence of dict
        ``summary["cells"]``: per controller and cell, with ``hits``, ``n_window``,
        ``hit_rate``, ``hit_rate_ci95``, ``cep50_m``, ``cep50_ci95``.
    n_per_cell : int
        Drops per controller and cell.

    Returns
    -------
    dict or None
        ``None`` without any cell that flew. Else ``by`` (``hit_rate`` or ``cep50_m``),
        ``best`` and ``runner_up`` (name, hit rate and interval, CEP50 and interval),
        ``difference`` (and its 95 % interval), ``beats_runner_up`` (bool), ``lines`` (the
        text the command line prints) and ``warnings``.
    """
    flown = [c for c in cells if c.get("n", 0) > 0]
    if not flown:
        return None
    window = all(c.get("n_window", 0) > 0 for c in flown)
    by = "hit_rate" if window else "cep50_m"
    ranked = sorted(flown, key=lambda c: ((-c["hit_rate"] if window else 0.0),
                                          _finite(c["cep50_m"])))
    best = ranked[0]
    runner = ranked[1] if len(ranked) > 1 else None
    out: dict[str, Any] = {"by": by, "best": _brief(best), "runner_up": None,
                           "difference": None, "beats_runner_up": False, "warnings": []}
    lines = [f"best: {_name(best)}: " + _describe(best, window)]
    if runner is not None:
        out["runner_up"] = _brief(runner)
        lines.append(f"runner-up: {_name(runner)}: " + _describe(runner, window))
        if window:
            d, low, high = newcombe_difference(best["hits"], best["n_window"],
                                               runner["hits"], runner["n_window"])
            beats = low > 0.0
            out["difference"] = {"hit_rate": d, "ci95": [low, high]}
            lines.append(f"{'beats' if beats else 'does not beat'} the runner-up at 95 %: "
                         f"hit-rate difference {d:+.2f}, interval [{low:+.2f}, {high:+.2f}]")
        else:
            beats = _finite(best["cep50_ci95"][1]) < float(runner["cep50_ci95"][0])
            lines.append(f"{'beats' if beats else 'does not beat'} the runner-up at 95 %: "
                         f"CEP50 intervals {'apart' if beats else 'overlap'}")
        out["beats_runner_up"] = bool(beats)
        if not beats:
            out["warnings"].append(_too_few(best, runner, n_per_cell, window))
    out["lines"] = lines
    return out


def _brief(c: dict[str, Any]) -> dict[str, Any]:
    return {"cell": c["cell"], "controller": c["controller"], "values": c["values"],
            "hit_rate": c["hit_rate"], "hit_rate_ci95": c["hit_rate_ci95"],
            "cep50_m": c["cep50_m"], "cep50_ci95": c["cep50_ci95"]}


def _describe(c: dict[str, Any], window: bool) -> str:
    cep = (f"CEP50 {c['cep50_m']:.3f} m [{c['cep50_ci95'][0]:.3f}, {c['cep50_ci95'][1]:.3f}]"
           if math.isfinite(c["cep50_m"]) else "CEP50 -")
    if not window:
        return cep
    low, high = c["hit_rate_ci95"]
    return (f"hit rate {c['hits']}/{c['n_window']} = {c['hit_rate']:.2f}, Wilson 95 % "
            f"[{low:.2f}, {high:.2f}]; {cep}")


def _too_few(best: dict[str, Any], runner: dict[str, Any], n: int, window: bool) -> str:
    head = (f"{n} drop{'s' * (n != 1)} per cell {'is' if n == 1 else 'are'} too few to "
            f"separate the cells")
    if not window:
        return f"{head}: the CEP50 intervals overlap; run more with --n"
    need = drops_to_separate(best["hit_rate"], runner["hit_rate"])
    if need is None:
        return (f"{head}: the best two hit at the same rate ({best['hit_rate']:.2f}), so the "
                f"choice between them is noise; run more with --n")
    return (f"{head}: telling {best['hit_rate']:.2f} from {runner['hit_rate']:.2f} at 95 % "
            f"takes about {need} drops per cell (--n {need})")
