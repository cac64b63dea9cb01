"""Profile fusion on synthetic lanes with known shifts, stretches and noise.

A lane's true tracks are ISO 8608 class C profiles; a pass reads them at its own chainage
``s = c + shift + stretch * c`` (so its error at c is ``shift + stretch * c``) and adds noise
of the road's own spectral shape (an independent ISO profile, band-passed to 1-50 m and scaled),
the estimate's error as it looks in that band.
"""

import dataclasses
import json

import numpy as np
import pytest
from cli_runner import run
from scipy import signal

from roadss.core.registry import WEIGHT_BANDS
from roadss.network.fleet import simulate_fleet
from roadss.network.fusion import (
    PassProfile,
    align_passes,
    fuse_lanes,
    fuse_passes,
    pass_profiles,
    write_fused,
)
from roadss.road import class_gd_n0, generate_spectral, read_profile
from roadss.road.roughness import iri

DX = 0.05
LENGTH = 300.0
_FINE = 0.01  # [m], the truth's grid (a pass interpolates it)


def _band(x, dx=DX):
    sos = signal.butter(2, [1 / 50, 1 / 1], btype="bandpass", fs=1 / dx, output="sos")
    return signal.sosfiltfilt(sos, x, axis=-1)


def _lane(seed):
    """The true tracks on a fine grid, 40 m beyond the lane at both ends, wavelengths of 0.5 m
    and longer (what a pass's grid of 5 cm holds without aliasing)."""
    rng = np.random.default_rng(seed)
    tracks = [
        generate_spectral(class_gd_n0("C"), LENGTH + 80.0, _FINE, rng, band=(0.011, 2.0)).elevation
        for _ in range(2)
    ]
    return np.arange(tracks[0].size) * _FINE - 40.0, np.vstack(tracks)


def _pass(lane, shift, stretch, noise, rng, name, lo=0.0, hi=LENGTH):
    """A pass over ``lo..hi`` of its own chainage, its error ``shift + stretch c``, and noise of
    rms ``noise`` [m] in the 1-50 m band."""
    x, z = lane
    first, last = int(np.ceil(lo / DX)), int(np.floor(hi / DX))
    s = np.arange(first, last + 1) * DX
    c = (s - shift) / (1.0 + stretch)
    tracks = np.vstack([np.interp(c, x, row) for row in z])
    if noise > 0:
        e = _band(
            np.vstack([generate_spectral(1.0, s[-1] - s[0], DX, rng).elevation for _ in "lr"])
        )
        tracks = tracks + noise * e[:, : s.size] / np.std(e)
    return PassProfile("r7", 1, first, DX, tracks, s / 15.0, drive=name)


def _truth_on(lane, fused, shift=0.0):
    """The true tracks where the fused profile places them: its chainage less the passes'
    mean shift (the fused profile sits where the passes' chainage puts it on average)."""
    x, z = lane
    return np.vstack([np.interp(fused.chainage - shift, x, row) for row in z])


def _rows(lane):
    """``(x, row)`` of each true track, as :func:`numpy.interp` takes them."""
    x, z = lane
    return [(x, row) for row in z]


def _band_rms(a, b):
    """rms of a - b in the 1-50 m band over the points both have [m]."""
    ok = np.all(np.isfinite(a) & np.isfinite(b), axis=0)
    return float(np.sqrt(np.mean(_band(a[:, ok] - b[:, ok]) ** 2)))


def _difference(fused, other):
    """``fused``'s tracks less ``other``'s over the chainage both cover [m], shape (2, n)."""
    lo = max(fused.first, other.first)
    hi = min(fused.first + fused.tracks.shape[1], other.first + other.tracks.shape[1])
    return (
        fused.tracks[:, lo - fused.first : hi - fused.first]
        - other.tracks[:, lo - other.first : hi - other.first]
    )


def _signal_rms(lane):
    return float(np.std(_band(lane[1], _FINE)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_alignment_recovers_known_shifts_to_a_fraction_of_a_sample(seed):
    lane = _lane(seed)
    rng = np.random.default_rng(100 + seed)
    shifts = rng.uniform(-20.0, 20.0, 5)  # within max_shift = 25 m
    noise = 0.2 * _signal_rms(lane)
    passes = [_pass(lane, e, 0.0, noise, rng, f"p{k}") for k, e in enumerate(shifts)]
    found = align_passes(passes, spacing=None)
    assert found["aligned"].all()
    # the gauge: shifts have mean 0 (the GPS unbiased over passes), so compare deviations
    error = (found["shift"] - found["shift"].mean()) - (shifts - shifts.mean())
    # a fraction of a sample: a quarter of dx
    assert np.max(np.abs(error)) < 0.25 * DX, error.to_numpy()


@pytest.mark.parametrize("seed", [3, 4])
def test_alignment_follows_a_stretch(seed):
    lane = _lane(seed)
    rng = np.random.default_rng(200 + seed)
    shifts, stretches = rng.uniform(-5.0, 5.0, 5), rng.uniform(-0.005, 0.005, 5)
    noise = 0.2 * _signal_rms(lane)
    passes = [
        _pass(lane, e, s, noise, rng, f"p{k}") for k, (e, s) in enumerate(zip(shifts, stretches))
    ]
    found = align_passes(passes)
    c = np.linspace(10.0, LENGTH - 10.0, 15)
    got = np.vstack([np.interp(c, k, e) for k, e in zip(found["knots"], found["shifts"])])
    # pass k reads chainage c where its own says (1 + stretch) c + shift: its error there
    true = shifts[:, None] + stretches[:, None] * c
    error = (got - got.mean(axis=0)) - (true - true.mean(axis=0))
    # the stretch over 300 m moves the ends by up to 1.5 m: followed to within a sample
    assert np.max(np.abs(error)) < DX, error
    # one shift per pass: a pass is either left unaligned (its correlation with the others
    # falls below the threshold) or its ends stay off by more than five samples
    fixed = align_passes(passes, spacing=None)
    off = fixed["shift"].to_numpy()[:, None]
    worst = np.nanmax(np.abs((off - np.nanmean(off)) - (true - true.mean(axis=0))))
    assert not fixed["aligned"].all() or worst > 5 * DX


@pytest.mark.parametrize("seed", [5, 6])
def test_fusing_n_passes_reduces_the_error_as_one_over_sqrt_n(seed):
    lane = _lane(seed)
    rng = np.random.default_rng(300 + seed)
    noise = 0.2 * _signal_rms(lane)
    shifts = rng.uniform(-4, 4, 16)
    passes = [_pass(lane, e, 0.0, noise, rng, f"p{k}") for k, e in enumerate(shifts)]
    # each pass's own error: its tracks against the truth where it read it
    own = [
        _band_rms(p.tracks, np.vstack([np.interp(p.chainage - e, *_row) for _row in _rows(lane)]))
        for p, e in zip(passes, shifts)
    ]
    for n in (1, 4, 16):
        fused = fuse_passes(passes[:n])
        error = _band_rms(fused.tracks, _truth_on(lane, fused, shifts[:n].mean()))
        # the mean of n independent errors of rms sigma_k has rms sqrt(sum sigma_k^2) / n;
        # allowed 25 % above it for the weights' and the alignment's own errors, and 10 % below
        # for the finite record (about 1200 independent values in the band over both tracks:
        # a few per cent of scatter in an rms)
        expected = np.sqrt(np.sum(np.square(own[:n]))) / n
        assert 0.9 * expected < error < 1.25 * expected, (n, error / expected)
        assert np.all(fused.n_passes[200:-200] == n)  # 10 m in from the ends: all passes


@pytest.mark.parametrize("seed", [7, 8])
def test_one_bad_pass_does_not_spoil_the_fused_profile(seed):
    lane = _lane(seed)
    other = _lane(seed + 50)  # a pass of another road, told to be of this one
    rng = np.random.default_rng(400 + seed)
    noise = 0.2 * _signal_rms(lane)
    shifts = rng.uniform(-4, 4, 6)
    good = [_pass(lane, e, 0.0, noise, rng, f"p{k}") for k, e in enumerate(shifts)]
    wrong_road = _pass(other, 0.0, 0.0, noise, rng, "wrong road")
    loud = _pass(lane, 1.0, 0.0, 8 * noise, rng, "loud")  # a car described wrongly
    alone = fuse_passes(good)
    reference = _band_rms(alone.tracks, _truth_on(lane, alone, shifts.mean()))
    for bad in (wrong_road, loud):
        fused = fuse_passes(good[:3] + [bad] + good[3:])
        row = fused.alignment.set_index("drive").loc[bad.drive]
        assert not row["used"] and row["reason"] in ("unaligned", "outlier")
        # without the bad pass the result is that of the good ones (equal to rounding)
        error = _band_rms(fused.tracks, _truth_on(lane, fused, shifts.mean()))
        assert error < 1.05 * reference, (bad.drive, error / reference)


def test_a_pass_covering_part_of_the_lane_leaves_no_step():
    lane = _lane(9)
    rng = np.random.default_rng(9)
    noise = 0.2 * _signal_rms(lane)
    whole = [_pass(lane, e, 0.0, noise, rng, f"p{k}") for k, e in enumerate((1.0, -2.0, 0.5))]
    part = _pass(lane, 0.0, 0.0, noise, rng, "part", lo=100.0, hi=200.0)
    level = 0.05  # [m]: the estimate's level over its own drive is not the others'
    part = PassProfile(part.road_id, 1, part.first, DX, part.tracks + level, part.time, "part")
    fused = fuse_passes(whole + [part])
    assert set(np.unique(fused.n_passes[200:-200])) == {3, 4}
    change = _difference(fused, fuse_passes(whole))
    # as placed, the pass would lift the mean by level / 4 where it starts and ends; levelled,
    # what is left is its noise's share, a fifth of that step or less
    assert np.abs(np.diff(change, axis=1)).max() < 0.2 * level / 4


def test_the_erd_written_reads_back(tmp_path):
    lane = _lane(10)
    rng = np.random.default_rng(10)
    passes = [_pass(lane, e, 0.0, 0.001, rng, f"p{k}") for k, e in enumerate((1.0, -1.0, 2.0))]
    passes = [
        PassProfile(p.road_id, -1, p.first, DX, p.tracks, p.time, p.drive, period="2026-01")
        for p in passes
    ]
    fused = fuse_lanes(passes)[0]
    erd, info = write_fused(fused, tmp_path)
    assert erd == tmp_path / "2026-01" / "r7_rev.erd"
    profile = read_profile(erd)
    assert profile.names == ("left", "right")
    np.testing.assert_allclose(profile.distance, (np.arange(fused.tracks.shape[1])) * DX)
    # 10 significant digits written: equal to 1e-9 of the values' scale
    scale = np.abs(fused.tracks).max()
    for name, row in zip(profile.names, fused.tracks):
        np.testing.assert_allclose(profile.track(name), row, rtol=0, atol=1e-9 * scale)
    summary = json.loads(info.read_text())
    assert summary["first_chainage"] == pytest.approx(fused.chainage[0])
    assert summary["passes_used"] == 3 and len(summary["passes"]) == 3
    row = summary["passes"][0]
    assert {"drive", "shift", "knots", "shifts", "weight", "used", "reason"} <= set(row)
    assert len(row["knots"]) == len(row["shifts"]) >= 2
    assert summary["weight_bands"] == [1.0, 2.0, 4.0, 8.0, 16.0]
    assert len(row["band_weights"]) == 6
    # a lane against the digitisation: its IRI driven from its last sample to its first
    driven = [iri(track[::-1], DX).iri for track in fused.tracks]
    np.testing.assert_allclose(
        [summary["iri"]["profile_m_per_km"][n] for n in ("left", "right")], driven, rtol=1e-12
    )
    # one weight per pass: one band, written as one
    _, info = write_fused(fuse_lanes(passes, weight_bands=())[0], tmp_path / "one")
    summary = json.loads(info.read_text())
    assert summary["weight_bands"] == []
    assert [len(r["band_weights"]) for r in summary["passes"]] == [1, 1, 1]
    np.testing.assert_allclose(sum(r["band_weights"][0] for r in summary["passes"]), 1.0)


def test_pass_profiles_cut_a_drive_into_lanes_on_the_chainage_grid():
    # a drive along road 0 (chainage 0 -> 120 m), then against road 1 (90 -> 10 m)
    t = np.arange(0.0, 20.0, 0.01)
    speed = np.full(t.size, 10.0)
    along = speed * t
    road = np.where(along < 120.0, 0, 1)
    direction = np.where(road == 0, 1, -1)
    chainage = np.where(road == 0, along, 90.0 - (along - 120.0))
    road[chainage < 10.0] = -1  # off the network
    tracks = np.vstack([np.sin(chainage / 7.0), np.cos(chainage / 5.0)])
    out = pass_profiles(
        road, direction, chainage, t, tracks, speed, ["a", "b"], record_margin=0.0, drive="d"
    )
    assert [(p.road_id, p.direction) for p in out] == [("a", 1), ("b", -1)]
    for p in out:
        c = p.chainage
        np.testing.assert_allclose(c, np.round(c / DX) * DX, atol=1e-9)  # on the grid k dx
        # linear interpolation of a sine sampled every 10 cm: within (0.1 m)^2 / 8 / 5^2
        np.testing.assert_allclose(p.tracks[0], np.sin(c / 7.0), atol=2e-3)
        np.testing.assert_allclose(p.tracks[1], np.cos(c / 5.0), atol=2e-3)
        assert p.drive == "d"
    assert out[1].chainage[0] >= 10.0 and out[1].chainage[-1] <= 90.0


def test_pass_profiles_leave_out_the_records_first_and_last_seconds():
    """The smoother's start-up: 40 m at 10 m/s from each end of a 20 s record on one road."""
    t = np.arange(0.0, 20.0, 0.01)
    speed = np.full(t.size, 10.0)
    chainage = speed * t
    tracks = np.vstack([np.sin(chainage / 7.0), np.cos(chainage / 5.0)])
    road, direction = np.zeros(t.size, dtype=int), np.ones(t.size, dtype=int)
    (p,) = pass_profiles(road, direction, chainage, t, tracks, speed, ["a"])
    assert p.chainage[0] == pytest.approx(40.0) and p.chainage[-1] == pytest.approx(159.9)
    assert p.time[0] >= 4.0 and p.time[-1] <= t[-1] - 4.0
    (whole,) = pass_profiles(road, direction, chainage, t, tracks, speed, ["a"], record_margin=0)
    assert whole.chainage[0] == 0.0
    with pytest.raises(ValueError, match="record_margin"):
        pass_profiles(road, direction, chainage, t, tracks, speed, ["a"], record_margin=-1.0)


def test_bad_input_names_the_argument():
    lane = _lane(11)
    rng = np.random.default_rng(11)
    p = _pass(lane, 0.0, 0.0, 0.001, rng, "p")
    other_lane = PassProfile("r8", 1, p.first, DX, p.tracks, p.time)
    with pytest.raises(ValueError, match="passes: expected at least one"):
        fuse_passes([])
    with pytest.raises(ValueError, match="passes: expected passes of one road and direction"):
        fuse_passes([p, other_lane])
    with pytest.raises(TypeError, match="passes: expected PassProfile"):
        align_passes([p, p.tracks])
    with pytest.raises(ValueError, match="max_shift"):
        align_passes([p, p], max_shift=-1.0)
    with pytest.raises(ValueError, match="band_m"):
        align_passes([p, p], band_m=(50.0, 1.0))
    with pytest.raises(ValueError, match="iterations"):
        align_passes([p, p], iterations=0)
    with pytest.raises(ValueError, match="min_passes"):
        fuse_lanes([p], min_passes=0)
    bad = PassProfile("r7", 1, 0, DX, np.full((2, 10), np.nan), np.zeros(10))
    with pytest.raises(ValueError, match="non-finite"):
        fuse_passes([bad])
    with pytest.raises(ValueError, match="tracks: expected shape"):
        pass_profiles([0], [1], [0.0], [0.0], np.zeros((3, 1)), [10.0], ["a"])
    with pytest.raises(TypeError, match="fused"):
        write_fused(p, "/tmp")


def test_map_fuse_writes_an_erd_per_lane(tmp_path):
    fleet = tmp_path / "fleet"
    simulate_fleet(
        fleet, km=1.0, n_vehicles=1, n_drives=2, n_periods=1, random_state=4, route_km=(0.6, 0.8)
    )
    out = tmp_path / "fused"
    res = run(
        "map",
        "fuse",
        str(fleet / "manifest.csv"),
        "--network",
        str(fleet / "network.gpkg"),
        "--out",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    assert "lanes fused from" in res.stdout
    erds = sorted(out.glob("2026-01/*.erd"))
    assert erds and len(erds) == len(list(out.glob("2026-01/*.json")))
    for erd in erds:
        profile = read_profile(erd)
        assert profile.names == ("left", "right") and np.all(np.isfinite(profile.track("left")))
        summary = json.loads(erd.with_suffix(".json").read_text())
        assert summary["passes_used"] >= 1 and summary["dx"] == DX
        lane = summary["iri"]  # the survey's passes carry their estimates' noise and gain
        for track in ("left", "right"):
            own, noise = lane["profile_m_per_km"][track], lane["noise_iri2"][track]
            expected = np.sqrt(max(own**2 - noise, 0.0) / lane["gain"][track])
            assert lane["corrected_m_per_km"][track] == pytest.approx(expected, rel=1e-12)
            assert 0.5 < lane["gain"][track] <= 1.0 and noise > 0
        assert summary["weight_bands"] == [1.0, 2.0, 4.0, 8.0, 16.0]
    network = ("--network", str(fleet / "network.gpkg"))
    manifest = str(fleet / "manifest.csv")
    res = run("map", "fuse", manifest, *network, "--weight-bands", "none", "--out", str(out / "1"))
    assert res.returncode == 0, res.stderr
    for info in (out / "1").glob("2026-01/*.json"):
        summary = json.loads(info.read_text())
        assert summary["weight_bands"] == [] and len(summary["passes"][0]["band_weights"]) == 1
    for bad in ("4,2", "two"):
        res = run("map", "fuse", manifest, *network, "--weight-bands", bad, "--out", str(out))
        assert res.returncode == 2 and "weight" in res.stderr and "Traceback" not in res.stderr
    res = run(
        "map",
        "fuse",
        str(tmp_path / "none.csv"),
        "--network",
        str(fleet / "network.gpkg"),
        "--out",
        str(out),
    )
    assert res.returncode == 2 and "manifest" in res.stderr and "Traceback" not in res.stderr


def test_a_pass_drifting_at_long_waves_leaves_no_step_in_the_band():
    # a pass's estimate drifts at waves longer than the band (its car barely feels them): its
    # long waves are set to the others', so where it starts and ends the fused profile's band
    # changes by its noise's share, as a pass without the drift changes it
    lane = _lane(11)
    rng = np.random.default_rng(11)
    noise = 0.2 * _signal_rms(lane)
    whole = [_pass(lane, e, 0.0, noise, rng, f"p{k}") for k, e in enumerate((1.0, -2.0, 0.5))]
    part = _pass(lane, 0.0, 0.0, noise, rng, "part", lo=100.0, hi=200.0)
    drift = 15 * noise * np.sin(2 * np.pi * part.chainage / 150.0)  # 150 m: beyond the band
    drifting = PassProfile(part.road_id, 1, part.first, DX, part.tracks + drift, part.time, "d")
    without = fuse_passes(whole)

    def change(fused):
        """Band rms of the fused profile less the one without the part [m]."""
        return float(np.sqrt(np.mean(_band(_difference(fused, without)) ** 2)))

    steady, drifted = change(fuse_passes(whole + [part])), change(fuse_passes(whole + [drifting]))
    # levelled by its mean only, the drift's ends (13 noise rms each) are steps of 1/4 of it in
    # the average: 2.9 times the noise's share then, 1.02 now
    assert drifted < 1.3 * steady, (drifted, steady)


def test_the_fused_iri_is_corrected_for_the_passes_gain_and_noise():
    """Ten passes, each the road through a gain of 0.95 plus its own noise: the fused
    profile's noise adds sum w^2 IRI_noise^2 and its gain stays (closed forms), and the
    corrected IRI is the road's within 1.5 % (the squares of independent Gaussian parts add;
    the rest is a 300 m sample's scatter), where the fused tracks' own reads it 4-5 % low."""
    lane = _lane(3)
    rng = np.random.default_rng(5)
    gain = 0.95**2
    truth = _pass(lane, 0.0, 0.0, 0.0, rng, "truth")
    passes = []
    for k in range(10):
        noisy = _pass(lane, 0.0, 0.0, 0.3 * _signal_rms(lane), rng, f"d{k}")
        noise = noisy.tracks - truth.tracks
        iri_noise = np.array([iri(row, DX).iri ** 2 for row in noise])
        tracks = np.sqrt(gain) * truth.tracks + noise
        passes.append(
            dataclasses.replace(
                noisy,
                tracks=tracks,
                sigma=1e-3,
                iri_noise=iri_noise,
                iri_gain=np.full(2, gain),
            )
        )
    fused = fuse_passes(passes, align=False)
    np.testing.assert_allclose(
        fused.iri_noise, np.mean([p.iri_noise for p in passes], axis=0) / 10, rtol=1e-12
    )
    np.testing.assert_allclose(fused.iri_gain, gain, rtol=1e-12)
    own = np.array([iri(row, DX).iri for row in fused.tracks])
    road = np.array([iri(row, DX).iri for row in truth.tracks])
    assert np.all(own / road - 1 < -0.03), own / road
    np.testing.assert_allclose(fused.corrected_iri(own), road, rtol=0.015)
    with pytest.raises(ValueError, match="no IRI correction"):
        fuse_passes([dataclasses.replace(p, iri_gain=None) for p in passes]).corrected_iri(own)


def _noise_in(band, rms, n, rng):
    """Both tracks' noise of rms ``rms`` [m] in the wavelength ``band`` [m]: white noise through
    a zero-phase Butterworth band-pass, shape (2, n)."""
    sos = signal.butter(3, [1 / band[1], 1 / band[0]], btype="bandpass", fs=1 / DX, output="sos")
    e = signal.sosfiltfilt(sos, rng.standard_normal((2, n + 4000)), axis=-1)[:, 2000:-2000]
    return rms * e / np.std(e)


def _two_kinds(lane, rng, n_each, loud=0.5, quiet=0.05):
    """Passes of two kinds, alternating: loud at 1-3 m and quiet at 12-50 m (a fast car), or
    the other way round (a slow one), ``loud`` and ``quiet`` times the road's rms in the band;
    the truth's grid pass and the passes' noises."""
    truth = _pass(lane, 0.0, 0.0, 0.0, rng, "truth")
    loud, quiet = loud * _signal_rms(lane), quiet * _signal_rms(lane)
    passes, noises = [], []
    for k in range(2 * n_each):
        short, long_ = (loud, quiet) if k % 2 == 0 else (quiet, loud)
        n = truth.tracks.shape[1]
        noise = _noise_in((1.0, 3.0), short, n, rng) + _noise_in((12.0, 50.0), long_, n, rng)
        noises.append(noise)
        passes.append(dataclasses.replace(truth, tracks=truth.tracks + noise, drive=f"p{k}"))
    return truth, passes, noises


@pytest.mark.parametrize("seed", [12, 13])
def test_band_weights_take_each_band_from_the_passes_quiet_in_it(seed):
    lane = _lane(seed)
    rng = np.random.default_rng(500 + seed)
    truth, passes, noises = _two_kinds(lane, rng, 4, loud=0.4, quiet=0.1)
    by_band = fuse_passes(passes, align=False)
    by_pass = fuse_passes(passes, align=False, weight_bands=())

    def rms(x, band):
        return float(np.sqrt(np.mean(_noise_filter(x[:, 400:-400], band) ** 2)))  # 20 m in

    for band in ((1.0, 3.0), (12.0, 50.0)):
        # closed form of the rule: pass k's weight is 1 / d_k, d_k = s_k^2 + (S - s_k^2) /
        # (N - 1)^2 its difference from the mean of the N - 1 others (S = sum s_j^2), and the
        # fused noise variance sum w_k^2 s_k^2 / (sum w_k)^2
        s2 = np.array([rms(n, band) ** 2 for n in noises])
        d = s2 + (s2.sum() - s2) / (len(s2) - 1) ** 2
        expected = np.sqrt(np.sum(s2 / d**2) / np.sum(1 / d) ** 2)
        # within the scatter of the weights' estimates and of a 260 m record's rms (about 400
        # independent values per track in the 1-3 m band, 15 in the 12-50 m one)
        error = rms(_difference(by_band, truth), band)
        assert 0.85 * expected < error < 1.2 * expected, (band, error / expected)
        # one weight per pass: every pass alike in its whole noise, the mean of all, twice
        # the rms (closed form: sqrt(mean s^2 / N) / expected = 2.05 here)
        alike = np.sqrt(np.mean(s2) / len(s2))
        assert rms(_difference(by_pass, truth), band) > 0.85 * alike > 1.5 * expected
    weights = np.stack(by_band.alignment["band_weights"])
    assert weights.shape == (8, 6)
    np.testing.assert_allclose(weights.sum(axis=0), 1.0, rtol=1e-12)
    # the 1-2 m band: the slow kind (odd passes) carries most of it (closed form: 1 / d_k,
    # 0.88), the fast kind the waves above 16 m
    assert weights[1::2, 1].sum() > 0.8 and weights[0::2, 5].sum() > 0.8
    np.testing.assert_allclose(by_band.alignment["weight"].sum(), 1.0, rtol=1e-12)


def _noise_filter(x, band):
    """``x`` through the band-pass of :func:`_noise_in`'s band, zero phase."""
    sos = signal.butter(3, [1 / band[1], 1 / band[0]], btype="bandpass", fs=1 / DX, output="sos")
    return signal.sosfiltfilt(sos, x, axis=-1)


def test_band_sigmas_given_weigh_each_band_by_their_inverse_squares():
    # Each pass's own sigma per band: band b's weight on pass k is s_kb^-2 / sum_j s_jb^-2
    # (the inverse-variance mean, closed form); one number weighs every band alike; a count
    # that is neither one nor the bands' is refused, naming the argument.
    lane = _lane(15)
    rng = np.random.default_rng(15)
    _, passes, _ = _two_kinds(lane, rng, 2)
    n_bands = len(WEIGHT_BANDS) + 1
    sigmas = rng.uniform(1e-4, 1e-3, size=(len(passes), n_bands))
    given = [dataclasses.replace(p, sigma=s) for p, s in zip(passes, sigmas)]
    fused = fuse_passes(given, align=False)
    assert fused.alignment["used"].all()
    expected = sigmas**-2.0 / np.sum(sigmas**-2.0, axis=0)
    np.testing.assert_allclose(np.stack(fused.alignment["band_weights"]), expected, rtol=1e-12)
    one = fuse_passes([dataclasses.replace(p, sigma=s[0]) for p, s in zip(passes, sigmas)])
    alike = [dataclasses.replace(p, sigma=np.full(n_bands, s[0])) for p, s in zip(passes, sigmas)]
    np.testing.assert_array_equal(one.tracks, fuse_passes(alike).tracks)
    for bad in (np.ones(3), np.inf, -1e-3, True, "1e-3"):
        with pytest.raises(ValueError, match=r"sigma of pass 0 \(p0\): expected a positive fin"):
            fuse_passes([dataclasses.replace(p, sigma=bad) for p in passes])


def test_the_fused_iri_noise_follows_the_band_weights():
    """Passes loud in different bands, each giving its noise's IRI^2: the fused profile's noise
    IRI^2 (sum_k c_k IRI_noise,k^2, c_k from its band weights) against the IRI^2 of the fused
    profile's actual noise, within the scatter of a 300 m sample's IRI^2 (20 %), and the
    corrected IRI the road's within 1.5 %."""
    lane = _lane(14)
    rng = np.random.default_rng(14)
    truth, passes, noises = _two_kinds(lane, rng, 4)
    gain = 0.97**2
    passes = [
        dataclasses.replace(
            p,
            tracks=np.sqrt(gain) * truth.tracks + n,
            iri_noise=np.array([iri(row, DX).iri ** 2 for row in n]),
            iri_gain=np.full(2, gain),
        )
        for p, n in zip(passes, noises)
    ]
    fused = fuse_passes(passes, align=False)
    actual = np.array(
        [iri(row, DX).iri ** 2 for row in fused.tracks - np.sqrt(gain) * truth.tracks]
    )
    np.testing.assert_allclose(fused.iri_noise, actual, rtol=0.2)
    np.testing.assert_allclose(fused.iri_gain, gain, rtol=1e-12)
    own = np.array([iri(row, DX).iri for row in fused.tracks])
    road = np.array([iri(row, DX).iri for row in truth.tracks])
    np.testing.assert_allclose(fused.corrected_iri(own), road, rtol=0.015)
    # a second formulation: each pass's own sigma per band at the weights found gives the same
    # fusion, its IRI noise included (the noise's shares per band as the others see it)
    found = np.stack(fused.alignment["band_weights"])
    given = fuse_passes(
        [dataclasses.replace(p, sigma=w**-0.5) for p, w in zip(passes, found)], align=False
    )
    scale = np.nanmax(np.abs(fused.tracks))  # to the profile's size, not per element
    np.testing.assert_allclose(given.tracks, fused.tracks, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(given.iri_noise, fused.iri_noise, rtol=1e-10)


def test_weight_bands_must_increase():
    lane = _lane(15)
    rng = np.random.default_rng(15)
    p = _pass(lane, 0.0, 0.0, 0.001, rng, "p")
    for bad in ((4.0, 2.0), (0.01, 1.0), (-1.0,)):
        with pytest.raises(ValueError, match=r"weight_bands: expected increasing .* \(0.1 m\)"):
            fuse_passes([p, p, p], weight_bands=bad)
    for bad in (4.0, "12", None):
        with pytest.raises(TypeError, match="weight_bands: expected a sequence"):
            fuse_passes([p, p, p], weight_bands=bad)


def test_the_fused_profile_keeps_the_fastest_pass_s_speed(tmp_path):
    lane = _lane(16)
    rng = np.random.default_rng(16)
    slow = [_pass(lane, e, 0.0, 0.001, rng, f"s{k}") for k, e in enumerate((1.0, -1.0, 0.5))]
    slow = [dataclasses.replace(p, time=p.chainage / 10.0) for p in slow]  # 10 m/s
    fast = _pass(lane, 0.0, 0.0, 0.001, rng, "fast", lo=100.0, hi=200.0)
    fast = dataclasses.replace(fast, time=fast.chainage / 20.0)  # 20 m/s over 100-200 m
    fused = fuse_passes(slow + [fast])
    c = fused.chainage
    inside = (c > 110.0) & (c < 190.0)
    outside = (c < 90.0) & np.all(np.isfinite(fused.tracks), axis=0)
    np.testing.assert_allclose(fused.top_speed[inside], 20.0, rtol=1e-9)
    np.testing.assert_allclose(fused.top_speed[outside], 10.0, rtol=1e-9)
    _, info = write_fused(fused, tmp_path)
    spread = json.loads(info.read_text())["top_speed_m_per_s"]
    assert spread["min"] == pytest.approx(10.0) and spread["max"] == pytest.approx(20.0)
