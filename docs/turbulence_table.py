"""The lateral/vertical table of docs/guidance.md from a drops study's ``drops.csv``.

    python docs/turbulence_table.py results/turbulence [--by turbulence,sensors]

prints one markdown row per cell and controller: drops flown, window hits, the median absolute
lateral and vertical error at the facade plane (m), the mean number of successful re-plans and
the mean share of the flight with a brake saturated (the study's ``report.md`` has the hit rates
with their Wilson intervals and CEP50/CEP90 with bootstrap intervals).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--by", default="turbulence,sensors")
    a = ap.parse_args(argv)
    keys = a.by.split(",")
    rows = list(csv.DictReader((a.folder / "drops.csv").open(encoding="utf-8")))
    cells: dict[tuple[str, ...], list[dict[str, str]]] = defaultdict(list)
    for r in rows:
        cells[(*(r[k] for k in keys), r["controller"])].append(r)
    print(f"| {' | '.join(keys)} | controller | flown | hits | median abs lateral m "
          f"| median abs vertical m | re-plans per drop | brake saturated |")
    print("|" + "---|" * (len(keys) + 7))
    for cell, group in cells.items():
        flown = [r for r in group if r["window_vertical_error_m"] not in ("", "nan")]
        lat = [abs(float(r["window_lateral_error_m"])) for r in flown]
        ver = [abs(float(r["window_vertical_error_m"])) for r in flown]
        hits = sum(r["through_window"] == "true" for r in flown)
        rp = [float(r["replan_count"]) for r in flown]
        sat = [float(r["saturation_fraction"]) for r in flown]

        def med(v: list[float]) -> str:
            return f"{statistics.median(v):.2f}" if v else "-"

        def mean(v: list[float], fmt: str) -> str:
            return format(statistics.fmean(v), fmt) if v else "-"

        print(f"| {' | '.join(cell[:-1])} | {cell[-1]} | {len(flown)} of {len(group)} | {hits} "
              f"| {med(lat)} | {med(ver)} | {mean(rp, '.1f')} | {mean(sat, '.2f')} |")


if __name__ == "__main__":
    main(sys.argv[1:])
