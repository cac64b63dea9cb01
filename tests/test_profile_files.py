"""Profile files (ERD, CSV, text columns), exact IRI on any sampling, MRI and HRI."""

import json

import numpy as np
import pytest
from cli_runner import run

from roadss.road import generate_road, iri, read_profile, track_pair_iri, write_erd

# An ERD file written by hand after the layout of the ERD specification (UMTRI; as in LTPP's
# published profiles): magic line, NCHAN, NSCAN, ..., DX on line 2, keyword lines in 8-column
# fields, END, then one scan per line. Elevations in mm, distance in ft.
HAND_ERD = (
    """ERDFILEV2.00
      2,    120,     -1,      1,      5,       0.5000,     -1,
TITLE   Test section 1: Run 1
SHORTNAMLeft    Right
UNITSNAMmm      mm
XUNITS  ft
DATE    11/Apr/1997

END
"""
    + "\n".join(f"{0.5 * i:8.3f} {-0.25 * i:8.3f}" for i in range(120))
    + "\n"
)


def test_hand_written_erd(tmp_path):
    (tmp_path / "hand.erd").write_text(HAND_ERD)
    p = read_profile(tmp_path / "hand.erd")
    assert p.names == ("Left", "Right") and p.uniform
    np.testing.assert_allclose(p.distance[:3], [0.0, 0.1524, 0.3048])  # 0.5 ft steps, in m
    np.testing.assert_allclose(p.track("Left")[:3], [0.0, 0.0005, 0.001])  # mm, in m
    np.testing.assert_allclose(p.track("Right")[-1], -0.25 * 119 / 1000)
    with pytest.raises(ValueError, match="gives its units"):
        read_profile(tmp_path / "hand.erd", units="in")


def test_erd_round_trip_and_text_formats(tmp_path):
    road = generate_road("C", 200.0, 0.05, random_state=4)
    tracks = {"road_fl": road.elevation, "road_fr": -road.elevation}
    write_erd(tmp_path / "r.erd", 0.05, tracks)
    back = read_profile(tmp_path / "r.erd")
    assert back.names == ("road_fl", "road_fr")
    np.testing.assert_allclose(back.track("road_fr"), -road.elevation, rtol=1e-8, atol=1e-15)
    np.testing.assert_allclose(back.distance, road.distance, atol=1e-12)
    # the same profile as headerless whitespace text in mm with a comment line, as CSV, as
    # comma text in ft
    rows = [f"{x:.3f} {1000 * z:.6f}" for x, z in zip(road.distance, road.elevation)]
    (tmp_path / "p.txt").write_text("# a profiler export\n" + "\n".join(rows) + "\n")
    text = read_profile(tmp_path / "p.txt", units="mm")
    np.testing.assert_allclose(text.track(), road.elevation, atol=1e-9)
    road.to_csv(tmp_path / "p.csv")
    assert read_profile(tmp_path / "p.csv").names == ("elevation",)
    rows = [f"{x / 0.3048:.6f},{z / 0.3048:.9e}" for x, z in zip(road.distance, road.elevation)]
    (tmp_path / "ft.txt").write_text("\n".join(rows))
    feet = read_profile(tmp_path / "ft.txt", units="ft", distance_units="ft")
    np.testing.assert_allclose(feet.distance, road.distance, atol=1e-6)
    np.testing.assert_allclose(feet.track(), road.elevation, rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("dx", [0.05, 0.1, 0.3])
def test_exact_iri_equals_the_astm_rule_on_uniform_points(dx):
    p = generate_road("C", 400.0, dx, random_state=5)
    a = iri(p.elevation, dx, segment_length=50.0)
    b = iri(p.elevation, distance=p.distance + 1234.5, segment_length=50.0)  # any origin
    assert b.iri == pytest.approx(a.iri, rel=1e-9)
    for sa, sb in zip(a.segments, b.segments):
        assert sb["iri"] == pytest.approx(sa["iri"], rel=1e-9)


def _smooth(x):
    """Wavelengths 1.3-41 m and a 1 % grade."""
    waves = [
        (0.002, 1.3, 0.1),
        (0.003, 2.7, 1.0),
        (0.004, 6.1, 2.0),
        (0.008, 17.0, 0.5),
        (0.02, 41.0, 0.3),
    ]
    return sum(a * np.sin(2 * np.pi * x / wl + ph) for a, wl, ph in waves) + 0.01 * x


@pytest.mark.parametrize("lo,hi", [(0.05, 0.15), (0.02, 0.24)])
def test_exact_iri_on_irregular_points(lo, hi):
    """The IRI of a piecewise-linear profile given on irregular points, computed on those
    points, against the ASTM rule on a 5 mm resampling of the same piecewise-linear profile
    (its 250 mm average is then exact, its held slope 5 mm long): within 0.2 % per 100 m
    segment (0.03-0.05 % measured)."""
    rng = np.random.default_rng(0)
    x = np.cumsum(np.concatenate([[0.0], rng.uniform(lo, hi, 20000)]))
    x = x[x <= 600.0]
    got = iri(_smooth(x), distance=x)
    fine = np.arange(0.0, x[-1], 0.005)
    ref = iri(np.interp(fine, x, _smooth(x)), 0.005)
    assert len(got.segments) == len(ref.segments) == 6
    for a, b in zip(ref.segments, got.segments):
        assert b["iri"] == pytest.approx(a["iri"], rel=2e-3)


def test_segment_start_convention():
    """Started segment by segment, each segment's IRI depends only on its own points; run
    continuously, it carries the car's state in from the segment before."""
    p = generate_road("C", 300.0, 0.05, random_state=6)
    cont = iri(p.elevation, 0.05, segment_length=100.0)
    alone = iri(p.elevation, 0.05, segment_length=100.0, start="segment")
    second = iri(p.elevation[2000:4001], 0.05, segment_length=100.0)
    first = iri(p.elevation[:2001], 0.05, segment_length=100.0)
    assert alone.segments[1]["iri"] == pytest.approx(second.iri, rel=1e-9)
    assert alone.segments[0]["iri"] == pytest.approx(first.iri, rel=1e-9)
    assert cont.segments[1]["iri"] != pytest.approx(alone.segments[1]["iri"], rel=1e-6)


def test_mri_and_hri_on_constructed_tracks():
    left = generate_road("C", 300.0, 0.05, random_state=7).elevation
    right = generate_road("C", 300.0, 0.05, random_state=8).elevation
    same = track_pair_iri(left, left, dx=0.05)
    assert same.hri == pytest.approx(same.mri, rel=1e-12) == same.left.iri  # identical tracks
    opposite = track_pair_iri(left, -left, dx=0.05)
    assert opposite.hri == pytest.approx(0.0, abs=1e-12)  # the mean track is flat
    pair = track_pair_iri(left, right, dx=0.05)
    assert pair.mri == pytest.approx(0.5 * (iri(left, 0.05).iri + iri(right, 0.05).iri))
    # independent tracks: the mean track is smoother than either (HRI < MRI)
    assert pair.hri < pair.mri
    d = pair.to_dict()
    assert set(d["segments"][0]) == {"start", "end", "iri_left", "iri_right", "mri", "hri"}


def test_cli_two_tracks(tmp_path):
    left = generate_road("C", 300.0, 0.05, random_state=7).elevation
    right = generate_road("C", 300.0, 0.05, random_state=8).elevation
    write_erd(tmp_path / "two.erd", 0.05, {"left": left, "right": right})
    res = run("iri", str(tmp_path / "two.erd"), "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    pair = track_pair_iri(left, right, dx=0.05)
    assert (data["left"], data["right"]) == ("left", "right")
    assert data["mri"] == pytest.approx(pair.mri, rel=1e-6)
    assert data["hri"] == pytest.approx(pair.hri, rel=1e-6)


def test_estimate_writes_an_erd_whose_iri_is_the_summary_s(tmp_path):
    """ERD round trip: ``roadss iri DIR/profile.erd --column road_fl`` equals the IRI of
    ``profile_distance.csv`` and the profile's IRI in ``summary.json``, whose road IRI is that
    with the smoother's noise and gain undone; the summary holds MRI and HRI per axle and a
    class per segment; the report is drawn."""
    from roadss.simulation.scenario import DriveSettings, drive
    from roadss.workflows.pipeline import estimate_road

    sensors, _ = drive("C", 9, DriveSettings(duration=30.0), snr_db=20.0)
    est = estimate_road(sensors, 15.0)
    files = {p.name: p for p in est.write(tmp_path)}
    summary = json.loads(files["summary.json"].read_text())
    runs = {}
    for name in ("profile.erd", "profile_distance.csv"):
        res = run("iri", str(files[name]), "--column", "road_fl", "--json")
        assert res.returncode == 0, res.stderr
        runs[name] = json.loads(res.stdout)["iri"]
    assert runs["profile.erd"] == pytest.approx(runs["profile_distance.csv"], rel=1e-6)
    fix = summary["iri_correction"]["road_fl"]
    assert runs["profile.erd"] == pytest.approx(fix["profile_iri"], rel=1e-6)
    road = np.sqrt((fix["profile_iri"] ** 2 - fix["noise_iri"] ** 2) / fix["gain"])
    assert summary["iri_per_road"]["road_fl"] == pytest.approx(road, rel=1e-9)
    front = summary["track_pairs"]["front axle"]
    assert (front["left"], front["right"]) == ("road_fl", "road_fr")
    assert front["mri"] == pytest.approx(
        0.5 * (summary["iri_per_road"]["road_fl"] + summary["iri_per_road"]["road_fr"]), rel=1e-9
    )
    assert front["hri"] < front["mri"]  # independent left and right tracks
    assert [c["road_class"] for c in summary["class_segments"]["road_fl"]][:4] == ["C"] * 4
    assert files["report.png"].stat().st_size > 20_000


def _drive_files(folder, dx=0.25, n=800, speed=15.0, seed=3):
    """An estimate's profile.csv (time, distance, tracks, positions) and a truth.csv in time."""
    rng = np.random.default_rng(seed)
    x = dx * np.arange(n)
    tracks = {f"road_{c}": np.cumsum(rng.normal(0, 1e-3, n)) for c in ("fl", "fr", "rl", "rr")}
    time = x / speed
    header = ["time", "distance", *tracks, *(f"position_{name}" for name in tracks)]
    columns = [time, x, *tracks.values(), *([x] * 4)]
    rows = "\n".join(",".join(f"{v:.9g}" for v in row) for row in zip(*columns))
    (folder / "profile.csv").write_text(",".join(header) + "\n" + rows + "\n")
    rows = "\n".join(",".join(f"{v:.9g}" for v in row) for row in zip(time, *tracks.values()))
    (folder / "truth.csv").write_text("time," + ",".join(tracks) + "\n" + rows + "\n")
    return x, tracks


def test_own_files_with_a_time_axis_are_read_as_roads(tmp_path):
    # The estimate's profile.csv: time, speed and position columns are not elevations (reading
    # time as an elevation gave IRI 0, a linear ramp).
    x, tracks = _drive_files(tmp_path)
    p = read_profile(tmp_path / "profile.csv")
    assert p.names == tuple(tracks)
    np.testing.assert_array_equal(p.distance, x)
    # A record in time (truth.csv) is refused, naming what reads it, or read at a given speed.
    with pytest.raises(ValueError, match="record in time.*--speed"):
        read_profile(tmp_path / "truth.csv")
    p = read_profile(tmp_path / "truth.csv", speed=15.0)
    np.testing.assert_allclose(p.distance, x, rtol=1e-8, atol=1e-9 * x[-1])
    assert iri(p.track("road_fl"), distance=p.distance).iri == pytest.approx(
        iri(tracks["road_fl"], distance=x).iri,
        rel=1e-6,  # the time column's 9 digits
    )


def test_profile_lookalikes_are_refused_with_what_they_are(tmp_path):
    sensors = tmp_path / "sensors.csv"
    sensors.write_text("time,body_acc,defl_fl\n" + "".join(f"{i},0,0\n" for i in range(100)))
    with pytest.raises(ValueError, match="sensor channels.*roadss estimate reads it"):
        read_profile(sensors)
    bad_erd = tmp_path / "bad.erd"
    bad_erd.write_text(HAND_ERD.replace("ERDFILEV2.00", "ERD FILE 2"))
    with pytest.raises(ValueError, match="not read as ERD"):
        read_profile(bad_erd)
    semicolons = tmp_path / "semicolons.csv"
    semicolons.write_text("distance;z\n" + "".join(f"{i};0,{i}\n" for i in range(100)))
    with pytest.raises(ValueError, match="semicolons"):
        read_profile(semicolons)


def test_cli_names_the_column_it_chose(tmp_path):
    _drive_files(tmp_path)
    res = run("iri", str(tmp_path / "profile.csv"))
    assert res.returncode == 0, res.stderr
    assert "reading column road_fl, the first of road_fl, road_fr, road_rl, road_rr" in res.stderr
    assert not res.stdout.startswith("IRI 0.000")
    res = run(
        "iri",
        str(tmp_path / "truth.csv"),
        "--speed",
        "15",
        "--column",
        "road_fl",
        "--column",
        "road_fr",
    )
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert res.stdout.startswith("road_fl IRI") and "over 199.8 m" in res.stdout
