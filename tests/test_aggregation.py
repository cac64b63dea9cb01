"""Per-segment IRI from many passes: random-effects means, intervals, screening, car biases and
changes between periods, against closed forms and the t distribution's exact coverage."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from roadss.network.aggregation import aggregate_passes, period_of


def _passes(n_segments, n_passes, noise, seed, n_cars=3, truth=None, bias=None, period=None):
    """Passes of cars over segments: each pass the true IRI times 1 + a normal relative error."""
    rng = np.random.default_rng(seed)
    truth = rng.uniform(1.0, 6.0, n_segments) if truth is None else truth
    seg = np.repeat(np.arange(n_segments), n_passes)
    car = np.tile(np.arange(n_passes) % n_cars, n_segments)
    factor = 1.0 + rng.normal(0.0, noise, seg.size)
    if bias is not None:
        factor *= 1.0 + np.asarray(bias)[car]
    frame = pd.DataFrame(
        {
            "road_id": "r1",
            "segment": seg,
            "direction": 1,
            "vehicle": [f"car{c}" for c in car],
            "iri": truth[seg] * factor,
        }
    )
    if period is not None:
        frame["period"] = period
    return frame, truth


def test_equal_passes_without_their_own_sd_give_the_t_interval():
    frame, _ = _passes(1, 7, 0.05, seed=1)
    row = aggregate_passes(frame, outlier_alpha=1e-12).segments.iloc[0]  # no screening
    y = frame["iri"].to_numpy()
    low, high = stats.t.interval(0.95, y.size - 1, loc=y.mean(), scale=stats.sem(y))
    assert row["iri"] == pytest.approx(y.mean(), rel=1e-12)
    assert (row["low"], row["high"]) == pytest.approx((low, high), rel=1e-10)
    assert row["tau"] == pytest.approx(y.std(ddof=1), rel=1e-10)


def test_passes_with_their_own_sd_and_no_excess_scatter_give_the_weighted_mean():
    # DerSimonian-Laird: Q below n - 1 means tau^2 = 0; the mean is the inverse-variance one,
    # its standard error 1 / sqrt(sum w) (Hartung-Knapp's is smaller here and not used)
    y, sd = np.array([3.0, 3.02, 2.99, 3.01]), np.array([0.05, 0.1, 0.05, 0.1])
    frame = pd.DataFrame(
        {"road_id": "r", "segment": 0, "direction": 1, "vehicle": list("abcd"), "iri": y, "s": sd}
    )
    row = aggregate_passes(frame, sd="s").segments.iloc[0]
    w = 1 / sd**2
    assert row["iri"] == pytest.approx(np.sum(w * y) / w.sum(), rel=1e-12)
    half = stats.t.ppf(0.975, 3) / np.sqrt(w.sum())
    assert row["high"] - row["iri"] == pytest.approx(half, rel=1e-10) and row["tau"] == 0


@pytest.mark.parametrize("n_passes", [2, 3, 5, 10])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_interval_covers_the_truth_95_percent_of_the_time(n_passes, seed):
    # normal errors: the t interval's coverage is exactly 95 %; over 6000 segments the binomial
    # standard deviation is 0.28 %, so 94-96 % holds at 3.5 standard deviations (a screening
    # that left good passes out would narrow the intervals and fail here: one at 1e-3 did)
    frame, truth = _passes(6000, n_passes, 0.05, seed)
    seg = aggregate_passes(frame).segments
    inside = (seg["low"] <= truth[seg["segment"]]) & (truth[seg["segment"]] <= seg["high"])
    assert 0.94 <= inside.mean() <= 0.96


def test_one_bad_pass_is_left_out_and_counted():
    frame, truth = _passes(200, 6, 0.03, seed=4)
    bad = frame.index[::6][:50]  # one pass in 50 segments read 3 times too high
    frame.loc[bad, "iri"] *= 3.0
    seg = aggregate_passes(frame).segments
    assert seg.loc[:49, "outliers"].eq(1).all()
    assert seg.loc[50:, "outliers"].sum() <= 1  # one good pass in 10,000 is left out
    error = np.abs(seg["iri"] / truth[seg["segment"]] - 1)
    assert error.max() < 0.1  # 5 passes at 3 %: the mean's sd 1.3 %; kept, the bad one was +40 %


def test_a_car_described_wrongly_is_flagged_and_does_not_move_the_consensus():
    bias = [0.0, 0.0, 0.0, 0.0, 0.15]  # car4 reads 15 % high (a spring +40 %, say)
    frame, truth = _passes(400, 10, 0.04, seed=5, n_cars=5, bias=bias)
    condition = aggregate_passes(frame)
    cars = condition.vehicles.set_index("vehicle")
    assert cars.loc["car4", "flagged"]
    assert not cars.loc[["car0", "car1", "car2", "car3"], "flagged"].any()
    assert cars.loc["car4", "low"] < 0.15 < cars.loc["car4", "high"]
    seg = condition.segments
    assert seg["flagged"].le(2).all() and seg["flagged"].sum() >= 790  # car4's, bar outliers
    clean, _ = _passes(400, 10, 0.04, seed=5, n_cars=5, bias=[0.0] * 5)
    unbiased = aggregate_passes(clean[clean["vehicle"] != "car4"]).segments
    np.testing.assert_allclose(seg["iri"], unbiased["iri"], rtol=1e-12)


def test_a_car_whose_model_its_drives_contradict_is_flagged_whatever_its_bias():
    """A car within the bias tolerance (2 % high: a wrong spring's IRI moves little) but named
    a misfit is flagged and left out: the consensus is the other cars' alone. If every car is a
    misfit, none is flagged (there would be no consensus)."""
    frame, _ = _passes(200, 10, 0.04, seed=7, n_cars=5, bias=[0.0, 0.0, 0.0, 0.0, 0.02])
    assert not aggregate_passes(frame).vehicles["flagged"].any()
    condition = aggregate_passes(frame, misfits={"car4"})
    cars = condition.vehicles.set_index("vehicle")
    assert cars.loc["car4", "flagged"] and cars.loc["car4", "misfit"]
    assert not cars.loc[["car0", "car1", "car2", "car3"], ["flagged", "misfit"]].any().any()
    without = aggregate_passes(frame[frame["vehicle"] != "car4"]).segments
    np.testing.assert_allclose(condition.segments["iri"], without["iri"], rtol=1e-12)
    everyone = {f"car{k}" for k in range(5)}
    cars = aggregate_passes(frame, misfits=everyone).vehicles
    assert not cars["flagged"].any() and cars["misfit"].all()


def test_a_flagged_cars_passes_do_not_decide_which_other_passes_are_screened_out():
    """Segment 0: car6 read 50 % high, and so did the misfit car7; the consensus must be the
    other cars' passes alone (a second formulation). With car7 in the screening, car6's pass
    looks like one of two and is kept; without it, it is one in seven and left out."""
    frame, _ = _passes(20, 8, 0.01, seed=8, n_cars=8)
    frame.loc[(frame["segment"] == 0) & frame["vehicle"].isin(["car6", "car7"]), "iri"] *= 1.5
    condition = aggregate_passes(frame, misfits={"car7"})
    without = aggregate_passes(frame[frame["vehicle"] != "car7"]).segments
    np.testing.assert_allclose(condition.segments["iri"], without["iri"], rtol=1e-12)
    first = condition.segments.iloc[0]
    assert (first["outliers"], first["flagged"], first["passes"]) == (1, 1, 6)


def test_segments_that_got_worse_are_found():
    rng = np.random.default_rng(6)
    truth = rng.uniform(1.0, 6.0, 500)
    later = truth.copy()
    worse = rng.random(500) < 0.1
    later[worse] *= 1.4
    first, _ = _passes(500, 8, 0.04, seed=7, truth=truth, period="2026-Q1")
    second, _ = _passes(500, 8, 0.04, seed=8, truth=later, period="2026-Q2")
    changes = aggregate_passes(pd.concat([first, second], ignore_index=True)).changes
    found = changes.set_index("segment")["worse"].sort_index().to_numpy()
    assert found[worse].mean() >= 0.95 and found[~worse].mean() <= 0.05
    rel = changes.set_index("segment")["relative"].sort_index().to_numpy()
    assert np.median(np.abs(rel[worse] - 0.4)) < 0.03


def test_period_labels_sort_in_time():
    times = ["2026-01-31T23:00", "2026-02-01T00:30", "2026-07-04", "2027-01-01"]
    assert list(period_of(times, "month")) == ["2026-01", "2026-02", "2026-07", "2027-01"]
    assert list(period_of(times, "quarter")) == ["2026-Q1", "2026-Q1", "2026-Q3", "2027-Q1"]
    assert list(period_of(times, "year")) == ["2026", "2026", "2026", "2027"]
    with pytest.raises(ValueError, match="period"):
        period_of(times, "week")


def test_bad_input_names_what_is_wrong():
    frame, _ = _passes(3, 3, 0.05, seed=1)
    with pytest.raises(ValueError, match="lacks column.*vehicle"):
        aggregate_passes(frame.drop(columns="vehicle"))
    with pytest.raises(ValueError, match="finite IRI values"):
        aggregate_passes(frame.assign(iri=-1.0))
    with pytest.raises(TypeError, match="DataFrame"):
        aggregate_passes(frame.to_dict())
    with pytest.raises(ValueError, match="outlier_alpha"):
        aggregate_passes(frame, outlier_alpha=1.5)


def test_an_error_all_passes_share_widens_the_interval_in_quadrature():
    frame, _ = _passes(1, 8, 0.05, seed=2)
    plain = aggregate_passes(frame, outlier_alpha=1e-12).segments.iloc[0]
    shared = aggregate_passes(frame, outlier_alpha=1e-12, systematic=0.02).segments.iloc[0]
    half = (plain["high"] - plain["low"]) / 2
    expected = np.hypot(half, stats.norm.ppf(0.975) * 0.02 * plain["iri"])
    assert shared["iri"] == plain["iri"]
    assert (shared["high"] - shared["low"]) / 2 == pytest.approx(expected, rel=1e-12)
    with pytest.raises(ValueError, match="systematic"):
        aggregate_passes(frame, systematic=-0.1)
