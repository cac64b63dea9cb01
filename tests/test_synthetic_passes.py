"""Synthetic passes (roadss.network.synthetic) into stores of every period length.

References: a drive's start read back by :func:`~roadss.network.aggregation.period_of` is its
period's label; the fraction of segments that got worse is drawn with probability
``worsened`` (binomial: over 170 segments and directions or more, sigma <= 0.031, so
0.2 +- 0.12 holds four sigma).
"""

import numpy as np
import pytest

from roadss.network.aggregation import period_of
from roadss.network.fleet import synthetic_network
from roadss.network.store import add_passes, create_store, read_store
from roadss.network.synthetic import synthetic_passes


@pytest.mark.parametrize(
    "periods, length",
    [
        (("2026-01", "2026-02"), "month"),
        (("2026-Q1", "2026-Q2"), "quarter"),
        (("2025", "2026"), "year"),
    ],
)
def test_passes_of_any_period_length_make_a_store(tmp_path, periods, length):
    network = synthetic_network(10, random_state=1)
    drives, passes = synthetic_passes(network, periods=periods, random_state=2, worsened=0.2)
    if length == "month":
        assert list(period_of(drives["start"].to_numpy(), "month")) == [
            p for p in periods for _ in range(3)
        ]
    store = tmp_path / "store.gpkg"
    create_store(store, network, 100.0, length)
    add_passes(store, drives, passes.drop(columns="true_mri"))
    assert sorted(read_store(store, ("segments",)).segments["period"].unique()) == list(periods)
    true = passes.pivot_table("true_mri", ["road_id", "segment", "direction"], "period")
    worse = np.mean(true[periods[1]] > true[periods[0]] * 1.0001)
    assert len(true) > 170 and abs(worse - 0.2) < 0.12
