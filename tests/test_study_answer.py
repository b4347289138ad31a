"""The printed answer of a study: Newcombe's interval of a hit-rate difference, the drops
needed to separate two rates, and the verdict on the best cell against the runner-up."""

from __future__ import annotations

import math

import pytest

from mpc_parafoil.montecarlo.answer import drops_to_separate, study_answer
from mpc_parafoil.montecarlo.stats import newcombe_difference, wilson_interval


@pytest.mark.parametrize(
    ("counts", "expected"),
    [((56, 70, 48, 80), (0.0524, 0.3339)), ((9, 10, 3, 10), (0.1705, 0.8090)),
     ((6, 7, 2, 7), (0.0582, 0.8062)), ((5, 56, 0, 29), (-0.0381, 0.1926))],
    ids=["a", "b", "c", "d"],
)
def test_newcombe_difference_matches_the_published_table(
        counts: tuple[int, int, int, int], expected: tuple[float, float]) -> None:
    """Newcombe (1998), Statistics in Medicine 17, 873-890, Table II, method 10."""
    d, low, high = newcombe_difference(*counts)
    assert d == pytest.approx(counts[0] / counts[1] - counts[2] / counts[3])
    assert (round(low, 4), round(high, 4)) == expected


def test_drops_to_separate_is_the_first_n_whose_interval_excludes_zero() -> None:
    # all hits against none: one drop each cannot tell them apart, two can
    assert newcombe_difference(1, 1, 0, 1)[1] < 0.0 < newcombe_difference(2, 2, 0, 2)[1]
    assert drops_to_separate(1.0, 0.0) == 2
    n = drops_to_separate(0.9, 0.5)
    assert n is not None
    assert newcombe_difference(round(0.9 * n), n, round(0.5 * n), n)[1] > 0.0
    assert all(newcombe_difference(round(0.9 * k), k, round(0.5 * k), k)[1] <= 0.0
               or round(0.9 * k) == round(0.5 * k) for k in range(1, n))
    closer = drops_to_separate(0.6, 0.5)
    assert closer is not None and closer > n  # closer rates need more drops
    assert drops_to_separate(0.5, 0.5) is None


def _cell(cell: int, hits: int, n: int, cep50: float) -> dict:
    return {"cell": cell, "controller": "lmpc", "values": {"lmpc.horizon_s": 3.0 * (cell + 1)},
            "n": n, "n_window": n, "hits": hits, "hit_rate": hits / n,
            "hit_rate_ci95": list(wilson_interval(hits, n)), "cep50_m": cep50,
            "cep50_ci95": [0.8 * cep50, 1.2 * cep50]}


def test_answer_names_a_winner_only_when_the_interval_excludes_zero() -> None:
    sure = study_answer([_cell(0, 5, 20, 2.0), _cell(1, 19, 20, 0.4), _cell(2, 10, 20, 1.0)],
                        20)
    assert sure is not None
    assert sure["best"]["cell"] == 1 and sure["runner_up"]["cell"] == 2
    assert sure["beats_runner_up"] and not sure["warnings"]
    assert sure["difference"]["ci95"][0] > 0.0
    assert any("beats the runner-up at 95 %" in line for line in sure["lines"])
    assert "Wilson 95 % [0.76, 0.99]" in sure["lines"][0]  # 19/20


def test_answer_warns_that_one_drop_per_cell_cannot_separate_the_cells() -> None:
    """``--n 1`` with every drop missing (the issue's case): a tie broken by CEP50 only."""
    noise = study_answer([_cell(k, 0, 1, 1.0 + k) for k in range(27)], 1)
    assert noise is not None
    assert noise["best"]["cell"] == 0  # the tie broken by CEP50
    assert not noise["beats_runner_up"]
    assert len(noise["warnings"]) == 1
    assert "1 drop per cell is too few" in noise["warnings"][0]
    assert "noise" in noise["warnings"][0]


def test_answer_says_how_many_drops_would_separate_close_rates() -> None:
    close = study_answer([_cell(0, 7, 8, 0.5), _cell(1, 5, 8, 0.9)], 8)
    assert close is not None and not close["beats_runner_up"]
    need = drops_to_separate(7 / 8, 5 / 8)
    assert f"--n {need}" in close["warnings"][0]


def test_answer_of_a_ground_target_uses_cep50() -> None:
    def ground(cell: int, cep50: float) -> dict:
        return {**_cell(cell, 0, 10, cep50), "n_window": 0, "hit_rate": math.nan}

    apart = study_answer([ground(0, 2.0), ground(1, 1.0)], 10)  # [0.8, 1.2] vs [1.6, 2.4]
    assert apart is not None and apart["by"] == "cep50_m"
    assert apart["best"]["cell"] == 1 and apart["beats_runner_up"]
    overlap = study_answer([ground(0, 1.1), ground(1, 1.0)], 10)  # [0.8, 1.2] vs [0.88, 1.32]
    assert overlap is not None and not overlap["beats_runner_up"]
    assert "overlap" in overlap["lines"][-1] and overlap["warnings"]
