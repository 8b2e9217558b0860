"""
The statistic by which `make bench` ranks the 2 kHz message losses.

``benchmarks/node_latency.more_lost_p``: a one-sided paired sign-flip permutation test over
alternating block pairs (node, echo). Checked against enumerations done by hand.
"""

from pathlib import Path
import sys

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'benchmarks'))
from node_latency import more_lost_p  # noqa: E402, I100 (benchmarks/ is put on the path first)


def test_consistent_excess_is_significant():
    # every one of 8 pairs worse: only the observed signs reach the sum -> 1 / 2^8
    assert more_lost_p([5] * 8, [0] * 8) == 1 / 256
    assert more_lost_p([1, 2, 1, 3, 1, 2, 1, 1], [0] * 8) == 1 / 256


def test_one_burst_is_not():
    # a single 10-message burst in one pair: its sign alone decides -> 1/2
    assert more_lost_p([10, 0, 0, 0, 0, 0, 0, 0], [0] * 8) == 0.5


def test_fewer_or_equal_losses_give_one():
    assert more_lost_p([0] * 8, [3] * 8) == 1.0
    assert more_lost_p([2, 0], [0, 2]) == 1.0


def test_small_case_by_enumeration():
    # d = (3, -1): sign sums 2, 4, -4, -2; observed 2 -> two of four reach it
    assert more_lost_p([3, 0], [0, 1]) == pytest.approx(0.5)
    # the standalone run the README quotes: d = (6, 3, -4, 21, -1, -11), observed sum 14;
    # 22 of the 64 sign assignments reach it (counted separately) -> p = 0.34
    assert more_lost_p([6, 5, 0, 21, 0, 1], [0, 2, 4, 0, 1, 12]) == 22 / 64
