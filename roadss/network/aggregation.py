"""Many passes, many cars: each segment's IRI with its 95 % interval, each car's bias, the changes.

Each pass of a car over a segment gives one IRI (and, where the estimate says, its own standard
deviation). Passes of one segment and direction differ by more than their own uncertainty (wheel
paths wander, cars differ, the estimate's own error), so the segment's value is a random-effects
mean, as meta-analysis combines studies:

1. **Screening.** A pass that differs from the mean of the segment's other passes by more than
   their scatter allows (the externally studentised residual beyond the t quantile at
   ``outlier_alpha``: one good pass in 10,000 is left out) is left out and counted (a drive that
   went wrong); with four passes or more.
2. **Between-pass variance** tau^2 by DerSimonian and Laird (1986) from the passes' own
   variances s_i^2 where they are given; where no pass says, the passes' sample variance
   (every s_i = 0).
3. **Mean and interval.** Weights 1 / (s_i^2 + tau^2); the interval is the mean +- t(n-1, 0.975)
   times the Hartung-Knapp standard error, never smaller than the weights' own (the
   Knapp-Hartung modification, which keeps the coverage when a few passes agree by chance;
   Jackson et al., 2017). With one pass, its own s_1 (normal quantile), or no interval. An error
   that all passes of a segment share (``systematic``, relative) is added in quadrature.
4. **Cars.** Each pass is compared with the mean of the *other* cars' passes of its segment;
   a car's bias is the mean over its segments of the relative difference, with a t interval
   from their scatter (a car's passes of one segment share one consensus: the segments are the
   independent draws). The car whose whole interval lies furthest beyond ``bias_tolerance`` is
   flagged (described wrongly: a spring, a mass, a sensor) and left out of the others'
   consensus, and so on until no car is beyond it (at least one car stays); the segments are
   screened again and aggregated without the flagged cars' passes (counted as such): a wrong
   car's passes decide neither a segment's mean nor which of the others' passes agree. A car
   whose own drives say that its model does not explain its data (``misfits``: the estimate's
   model check failed on most of them, :mod:`roadss.filter.model_check`) is flagged from the
   start, whatever its bias: a wrong spring changes the road's waveform more than its IRI, so
   its bias can stay within the tolerance while its model is plainly wrong.
5. **Periods.** With a period per pass, every segment is aggregated per period; the change
   between consecutive periods is the difference of the means, its half-interval the root sum
   of squares of the two half-intervals (conservative: the quantiles add in quadrature), and a
   segment got worse when the change's interval lies above zero and the relative change reaches
   ``rise``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from roadss.core.registry import PERIODS
from roadss.core.validation import check_choice, check_positive

__all__ = ["KEY", "PERIODS", "NetworkCondition", "aggregate_passes", "period_of"]

#: The columns that name a segment's side of the road: road, segment index, direction of travel.
KEY = ("road_id", "segment", "direction")


def period_of(time, period: str = "month") -> np.ndarray:
    """The period label of each time: ``"2026-03"``, ``"2026-Q1"`` or ``"2026"``.

    Parameters
    ----------
    time : array_like of datetime64 or str, shape (n,)
        When each pass was driven (UTC).
    period : {"month", "quarter", "year"}
        The period length.

    Returns
    -------
    ndarray of str, shape (n,)
        The labels, which sort in time order.
    """
    check_choice("period", period, PERIODS)
    stamps = pd.DatetimeIndex(pd.to_datetime(np.asarray(time), format="ISO8601"))
    if period == "month":
        return np.asarray(stamps.strftime("%Y-%m"), dtype=object)
    if period == "quarter":
        return np.asarray([f"{s.year}-Q{s.quarter}" for s in stamps], dtype=object)
    return np.asarray(stamps.strftime("%Y"), dtype=object)


@dataclass(frozen=True)
class NetworkCondition:
    """The condition of each segment from many passes, each car's bias, and the changes.

    Attributes
    ----------
    segments : pandas.DataFrame
        One row per segment, direction (and period): the key columns (:data:`KEY`, ``period``),
        ``passes`` (used), ``vehicles``, ``iri`` (the mean [m/km]), ``low`` and ``high`` (its
        95 % interval [m/km]), ``tau`` (the between-pass standard deviation [m/km]),
        ``outliers`` (passes left out by the screening) and ``flagged`` (passes of flagged
        cars left out).
    vehicles : pandas.DataFrame
        One row per car: ``vehicle``, ``passes`` and ``segments`` (compared with other
        cars'), ``bias``
        (relative, e.g. 0.05 reads 5 % high), ``low`` and ``high`` (its 95 % interval),
        ``flagged`` and ``misfit`` (flagged for its model, whatever its bias).
    changes : pandas.DataFrame
        With periods, one row per segment, direction and pair of consecutive periods:
        the key, ``period_from``, ``period_to``, ``change`` [m/km], ``low``, ``high``,
        ``relative`` (change / the earlier mean) and ``worse``.
    """

    segments: pd.DataFrame
    vehicles: pd.DataFrame
    changes: pd.DataFrame


def _t(n):
    """The two-sided 95 % t quantile with n - 1 degrees of freedom (NaN for n < 2)."""
    n = np.asarray(n, dtype=float)
    return np.where(n >= 2, stats.t.ppf(0.975, np.maximum(n - 1, 1)), np.nan)


def _screen(frame, groups, alpha) -> np.ndarray:
    """Which passes agree with the others of their group (step 1 of the module).

    Pass i's difference from the mean of the others, over the others' standard deviation times
    sqrt(1 + 1 / (n - 1)), is t-distributed with n - 2 degrees of freedom when the passes are
    normal: the passes beyond its 1 - alpha / 2 quantile are left out (with four passes or more).
    """
    y = frame["value"]
    n = y.groupby(groups).transform("size").to_numpy(dtype=float)
    s1 = y.groupby(groups).transform("sum").to_numpy()
    s2 = (y**2).groupby(groups).transform("sum").to_numpy()
    y = y.to_numpy()
    testable = n >= 4
    m = np.where(testable, n - 1, 1.0)
    others_mean = (s1 - y) / m
    others_var = np.maximum((s2 - y**2 - m * others_mean**2) / np.maximum(m - 1, 1.0), 0.0)
    score = np.abs(y - others_mean) / np.sqrt(others_var * (1 + 1 / m) + 1e-300)
    limit = stats.t.ppf(1 - alpha / 2, np.maximum(n - 2, 1))
    return ~testable | (score <= limit)


def _random_effects(frame, by, systematic) -> pd.DataFrame:
    """The random-effects mean and 95 % interval per group (steps 2-3 of the module)."""
    y, s2 = frame["value"], frame["sd"].fillna(0.0) ** 2
    groups = [frame[c] for c in by]
    n = y.groupby(groups).transform("size")
    known = s2.groupby(groups).transform("min") > 0  # every pass says its own variance
    w = pd.Series(np.where(known, 1.0 / np.where(known, s2, 1.0), 1.0), index=y.index)
    sw = w.groupby(groups).transform("sum")
    mean_w = (w * y).groupby(groups).transform("sum") / sw
    q = (w * (y - mean_w) ** 2).groupby(groups).transform("sum")
    c = sw - (w**2).groupby(groups).transform("sum") / sw
    sample_var = y.groupby(groups).transform("var").fillna(0.0)
    tau2 = np.where(known, np.maximum(0.0, (q - (n - 1)) / np.where(c > 0, c, 1.0)), sample_var)
    tau2 = pd.Series(np.where(n >= 2, tau2, 0.0), index=y.index)
    w_star = 1.0 / np.maximum(s2 + tau2, 1e-300)
    sw_star = w_star.groupby(groups).transform("sum")
    mean = (w_star * y).groupby(groups).transform("sum") / sw_star
    # Hartung-Knapp's variance, never below the weights' own 1 / sum(w*)
    hk = (w_star * (y - mean) ** 2).groupby(groups).transform("sum") / np.maximum(n - 1, 1)
    se = np.sqrt(np.maximum(hk, 1.0) / sw_star)
    one = np.where(known, stats.norm.ppf(0.975) * np.sqrt(s2), np.nan)  # a single pass
    half = np.where(n >= 2, _t(n) * se, one)
    # the error common to every pass of a segment, which no number of passes averages out
    half = np.hypot(half, stats.norm.ppf(0.975) * systematic * mean)
    table = frame[list(by)].assign(
        passes=n.to_numpy(),
        iri=mean.to_numpy(),
        half=half,
        tau=np.sqrt(tau2.to_numpy()),
    )
    return table.groupby(list(by), sort=True, as_index=False).first()


def _bias(frame, by, vehicles, reference) -> pd.DataFrame:
    """Each car's relative bias against the consensus of the other cars' reference passes."""
    groups = [frame[c] for c in by]
    y = frame["value"].where(reference, 0.0)
    counted = pd.Series(reference.astype(float), index=frame.index)
    per_car = groups + [frame["vehicle"]]
    others_total = y.groupby(groups).transform("sum") - y.groupby(per_car).transform("sum")
    others = counted.groupby(groups).transform("sum") - counted.groupby(per_car).transform("sum")
    consensus = others_total / others.where(others > 0)
    relative = (frame["value"] / consensus - 1.0).dropna()
    # one value per car and segment: a car's passes of one segment share its consensus, so
    # the segments, not the passes, are the independent draws
    keys = [frame.loc[relative.index, c] for c in list(by) + ["vehicle"]]
    per_segment = relative.groupby(keys).agg(["mean", "size"]).reset_index()
    summary = per_segment.groupby("vehicle").agg(
        segments=("mean", "size"), bias=("mean", "mean"), sd=("mean", "std"), passes=("size", "sum")
    )
    half = _t(summary["segments"]) * summary["sd"].fillna(np.inf) / np.sqrt(summary["segments"])
    out = pd.DataFrame(
        {
            "vehicle": summary.index,
            "passes": summary["passes"].to_numpy(),
            "segments": summary["segments"].to_numpy(),
            "bias": summary["bias"].to_numpy(),
            "low": (summary["bias"] - half).to_numpy(),
            "high": (summary["bias"] + half).to_numpy(),
        }
    )
    missing = sorted(set(vehicles) - set(out["vehicle"]))
    extra = pd.DataFrame({"vehicle": missing, "passes": 0, "segments": 0, "bias": np.nan})
    return pd.concat([out, extra], ignore_index=True) if missing else out


def _flag_cars(frame, by, tolerance, misfits=()):
    """The cars' biases, flagging the worst car beyond ``tolerance`` until none is left.

    One car at a time, because a car far off biases the others' consensus too: with it in,
    every other car would read low. The ``misfits`` are flagged first (unless they are all the
    cars: then none of them is, as there would be no consensus left).
    """
    names = frame["vehicle"].unique()
    flagged = set(misfits) & set(names)
    if len(flagged) >= len(names):
        flagged = set()
    while True:
        reference = ~frame["vehicle"].isin(flagged).to_numpy()
        cars = _bias(frame, by, names, reference)
        beyond = (cars["low"] > tolerance) | (cars["high"] < -tolerance)
        candidates = cars[beyond & ~cars["vehicle"].isin(flagged)]
        if candidates.empty or len(flagged) + 1 >= len(names):
            cars["flagged"] = cars["vehicle"].isin(flagged)
            cars["misfit"] = cars["vehicle"].isin(set(misfits))
            return cars
        flagged.add(candidates.loc[candidates["bias"].abs().idxmax(), "vehicle"])


def aggregate_passes(
    passes,
    value: str = "iri",
    sd: str | None = None,
    outlier_alpha: float = 1e-4,
    bias_tolerance: float = 0.03,
    rise: float = 0.2,
    systematic: float = 0.0,
    misfits=(),
) -> NetworkCondition:
    """Each segment's IRI with its 95 % interval from many passes of many cars.

    Parameters
    ----------
    passes : pandas.DataFrame
        One row per pass and segment: the key columns ``road_id``, ``segment``, ``direction``;
        ``vehicle`` (which car); ``value`` (its IRI [m/km]: ``iri``, ``mri``, ``iri_left``...);
        optionally ``sd`` (the pass's own standard deviation [m/km]) and ``period``.
    value : str
        The column to aggregate.
    sd : str, optional
        The column of each pass's own standard deviation [m/km]; default none (the passes'
        scatter alone).
    outlier_alpha : float
        The screening's false-alarm rate per good pass (0 < alpha < 1).
    bias_tolerance : float
        The relative bias a car described rightly stays within (0.03: 3 %); a car whose bias
        interval lies wholly beyond it is flagged.
    rise : float
        The relative rise between periods that makes a segment worse (0.2: 20 %).
    systematic : float
        Relative standard deviation of the error that every pass of a segment shares (the
        estimate's own on that stretch of road: no number of passes averages it out), added
        to the interval in quadrature; 0 leaves the passes' scatter alone.
    misfits : collection of str
        The cars whose model their own drives contradict (step 4 of the module): flagged and
        left out whatever their bias.

    Returns
    -------
    NetworkCondition
        Per segment (and period), per car, and the changes between periods.
    """
    if not isinstance(passes, pd.DataFrame):
        raise TypeError(f"passes: expected a pandas DataFrame, got {type(passes).__name__}")
    needed = list(KEY) + ["vehicle", value] + ([sd] if sd else [])
    missing = [c for c in needed if c not in passes.columns]
    if missing:
        raise ValueError(f"passes lacks column(s) {', '.join(missing)}; expected {needed}")
    if passes.empty:
        raise ValueError("passes: expected at least one pass")
    if not 0 < outlier_alpha < 1:
        raise ValueError(f"outlier_alpha must lie in (0, 1); got {outlier_alpha!r}")
    check_positive("bias_tolerance", bias_tolerance)
    check_positive("rise", rise)
    if not (np.isfinite(systematic) and systematic >= 0):
        raise ValueError(
            f"systematic must be a relative standard deviation >= 0; got {systematic!r}"
        )
    values = pd.to_numeric(passes[value], errors="coerce")
    if not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"passes[{value!r}]: expected finite IRI values >= 0 [m/km]")
    by = list(KEY) + (["period"] if "period" in passes.columns else [])
    frame = passes[by + ["vehicle"]].copy()
    frame["value"] = values.to_numpy(dtype=float)
    frame["sd"] = passes[sd].to_numpy(dtype=float) if sd else np.nan
    kept = _screen(frame, [frame[c] for c in by], outlier_alpha)
    vehicles = _flag_cars(frame[kept], by, bias_tolerance, misfits)
    bad = frame["vehicle"].isin(vehicles.loc[vehicles["flagged"], "vehicle"]).to_numpy()
    if bad.any():  # screened again without the flagged cars: they must not decide who agrees
        good = frame[~bad]
        kept = np.zeros(len(frame), dtype=bool)
        kept[~bad] = _screen(good, [good[c] for c in by], outlier_alpha)
    use = frame[kept & ~bad]
    table = _random_effects(use, by, systematic) if not use.empty else pd.DataFrame(columns=by)
    counts = frame.assign(outliers=~kept & ~bad, flagged=bad).groupby(by, as_index=False)
    counts = counts.agg(
        outliers=("outliers", "sum"), flagged=("flagged", "sum"), vehicles=("vehicle", "nunique")
    )
    segments = counts.merge(table, on=by, how="left")
    segments["passes"] = segments["passes"].fillna(0).astype(int)
    segments["low"] = segments["iri"] - segments["half"]
    segments["high"] = segments["iri"] + segments["half"]
    segments = segments[
        by + ["passes", "vehicles", "iri", "low", "high", "tau", "outliers", "flagged"]
    ]
    return NetworkCondition(segments, vehicles, _changes(segments, _half(segments), rise))


def _half(segments) -> np.ndarray:
    """Half the 95 % interval of each segment's mean [m/km], shape (n_segments,)."""
    return ((segments["high"] - segments["low"]) / 2).to_numpy()


def _changes(segments, half, rise) -> pd.DataFrame:
    """The change of each segment between consecutive periods (step 5 of the module)."""
    columns = list(KEY) + ["period_from", "period_to", "change", "low", "high", "relative", "worse"]
    if "period" not in segments.columns:
        return pd.DataFrame(columns=columns)
    table = segments.assign(half=half).sort_values(list(KEY) + ["period"])
    table = table[np.isfinite(table["iri"].to_numpy(dtype=float))]
    previous = table.groupby(list(KEY)).shift(1)
    pair = previous["period"].notna()
    now, before = table[pair], previous[pair]
    change = now["iri"].to_numpy(float) - before["iri"].to_numpy(float)
    half = np.sqrt(now["half"].to_numpy(float) ** 2 + before["half"].to_numpy(float) ** 2)
    relative = change / before["iri"].to_numpy(float)
    out = now[list(KEY)].assign(
        period_from=before["period"].to_numpy(),
        period_to=now["period"].to_numpy(),
        change=change,
        low=change - half,
        high=change + half,
        relative=relative,
        worse=(change - half > 0) & (relative >= rise),
    )
    return out.reset_index(drop=True)[columns]
