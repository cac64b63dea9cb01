"""The tyre: its footprint and its lift-off, simulated and estimated.

Footprint. The paper's full car with contact length L in every tyre (the vehicle file's
``tyre_contact_front``, ``tyre_contact_rear``: each wheel feels the road averaged over L,
:mod:`roadss.road.footprint`), linear tyres, simulated by
:func:`roadss.simulation.drives.simulate_drive` (2 kHz inside, 500 Hz, 60 s, SNR 20 dB, 20 m/s)
on classes C and E, L = 0.1, 0.2, 0.3 m; estimated by
:func:`roadss.workflows.pipeline.estimate_road` (RTS smoother, nothing identified) with the car

- ``declared``: its contact lengths in the vehicle file (the footprint undone);
- ``not declared``: the paper's car, a point contact;
- ``baseline``: the point-contact car on its own drive (same road and noise).

Per row: band MAC per wheel over 1-50 m wavelengths, the IRI error [%] of each front track as
the estimate reports it against the true road's, and what the footprint does to the true road's
own IRI (``iri_felt_pct``: the IRI of the road the front left tyre felt against the road's).

Lift-off. The same car with L = 0.2 m and unilateral tyres (``lift_off=True``), on classes A-D
at 10 and 25 m/s and class E at 30 m/s, the paper's car and randomised cars (every mass, spring,
damper and tyre rate times a factor in 0.8-1.25, a seed per car); estimated as above with the
car declared. Per drive and wheel: the share of the samples the wheel was off the road (the
simulation's tyre force zero), the share the estimate flags, the flagged share of the lifted
samples (recall) and of the samples on the road (false alarms), the same per second (a second
with a lift: any lifted sample in it), and the IRI error of the front tracks' 100 m segments
with and without a lift. And per class of the longest lift in a second (``LIFT_CLASSES``: below
10 ms, 10-25, 25-50 and 50 ms or more; the detector's 20 Hz band spans 25 ms a half period),
how many seconds of the drive's wheels hold one and how many of those the estimate flags.

Lift-off detectors. The detector's band and margin (:func:`roadss.filter.lift_off.detect_lift_off`)
against others (``DETECTORS``), on drives of their own (``DETECTOR_DRIVES``: classes A-D, seeds
1-4, the paper's car and a randomised one, at 20 dB and 10 dB), each estimated once: per SNR and
detector, pooled, the share of the seconds with a lift that it flags and of those without one,
the seconds it flags on drives whose wheels never leave the road, and how near zero the true
tyre force came in the seconds it flags without a lift (median and largest of their least force,
in static loads).

    python examples/studies/tyre.py [seeds] [footprint.csv] [lift_off.csv] [lift_detectors.csv]
"""

import csv
import dataclasses
import sys
import warnings

import numpy as np

from roadss.core.files import atomic_path
from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.core.validation import DataWarning
from roadss.estimate import KalmanRoadEstimator
from roadss.filter.lift_off import detect_lift_off
from roadss.io.sensors import observation_set
from roadss.road.footprint import footprint_average
from roadss.road.roughness import iri
from roadss.simulation.drives import simulate_drive
from roadss.vehicle.files import vehicle_template
from roadss.vehicle.models import build_model
from roadss.vehicle.tyre_contact import static_loads
from roadss.workflows.pipeline import estimate_road

FS, DURATION, SNR = 500.0, 60.0, 20.0
WHEELS = ("fl", "fr", "rl", "rr")
SCALED = ("ms", "ix", "iy", "mu_front", "mu_rear", "kt_front", "kt_rear")


def with_contact(car, length):
    """The car with contact length ``length`` [m] in every tyre."""
    values = {**car.values, "tyre_contact_front": length, "tyre_contact_rear": length}
    return dataclasses.replace(car, values=values)


def random_car(seed):
    """The paper's car with every mass, spring, damper and tyre rate times a factor in
    0.8-1.25 (log-uniform), drawn from ``seed``."""
    car = vehicle_template("full")
    rng = np.random.default_rng(seed)
    keys = SCALED + ("ks_front", "ks_rear", "cs_front", "cs_rear")
    values = dict(car.values)
    for key in keys:
        factor = float(np.exp(rng.uniform(np.log(0.8), np.log(1.25))))
        value = values[key]
        values[key] = value * factor if key in SCALED else type(value)(value.rate * factor)
    return dataclasses.replace(car, values=values)


def estimate(drive, car, speed):
    """The pipeline's estimate of ``drive`` with ``car`` declared (its warnings kept quiet)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        return estimate_road(drive.sensors, speed=speed, vehicle=car, identify="none")


def scores(drive, result, speed):
    """Band MAC per wheel and the front tracks' IRI errors [%]."""
    truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
    roads = result.roads
    macs = mac(band_limit(truth, FS, speed), band_limit(roads, FS, speed))
    dx = speed / FS
    errors = [
        100.0 * (result.iri[f"road_{w}"] / iri(truth[i], dx).iri - 1.0)
        for i, w in enumerate(("fl", "fr"))
    ]
    return macs, errors


def footprint_rows(seed):
    """The footprint study's rows of one seed."""
    out, speed = [], 20.0
    plain = vehicle_template("full")
    for road_class in ("C", "E"):
        base = simulate_drive(
            plain, road_class, seed, speed=speed, duration=DURATION, fs=FS, snr_db=SNR
        )
        for length in (0.1, 0.2, 0.3):
            car = with_contact(plain, length)
            drive = simulate_drive(
                car, road_class, seed, speed=speed, duration=DURATION, fs=FS, snr_db=SNR
            )
            dx = speed / FS
            felt = footprint_average(drive.roads[0], dx, length)
            felt_pct = 100.0 * (iri(felt, dx).iri / iri(drive.roads[0], dx).iri - 1.0)
            for how, (d, told) in {
                "declared": (drive, car),
                "not declared": (drive, plain),
                "baseline": (base, plain),
            }.items():
                macs, errors = scores(d, estimate(d, told, speed), speed)
                row = {
                    "road_class": road_class,
                    "contact_m": length,
                    "seed": seed,
                    "footprint": how,
                    **{f"band_mac_{w}": round(float(m), 5) for w, m in zip(WHEELS, macs)},
                    "band_mac_worst": round(float(np.min(macs)), 5),
                    "iri_error_fl_pct": round(errors[0], 2),
                    "iri_error_fr_pct": round(errors[1], 2),
                    "iri_felt_pct": round(felt_pct, 2),
                }
                out.append(row)
                print(row, flush=True)
    return out


#: Classes of a second's longest lift [ms]: (name, from, below).
LIFT_CLASSES = (
    ("under_10ms", 0, 10),
    ("10_25ms", 10, 25),
    ("25_50ms", 25, 50),
    ("over_50ms", 50, None),
)


def longest_lift(lifted, n_per_second, fs):
    """The longest lift [ms] that each whole second holds a part of (0: none), per row."""
    n = lifted.shape[1] // n_per_second
    out = np.zeros((lifted.shape[0], n))
    for i, row in enumerate(lifted):
        edges = np.flatnonzero(np.diff(np.r_[0, row.astype(np.int8), 0]))
        for start, stop in zip(edges[::2], edges[1::2]):
            seconds = slice(start // n_per_second, min((stop - 1) // n_per_second + 1, n))
            out[i, seconds] = np.maximum(out[i, seconds], 1e3 * (stop - start) / fs)
    return out


def per_second(flags, n_per_second):
    """Whether each whole second holds a True sample, per row."""
    n = flags.shape[1] // n_per_second
    return flags[:, : n * n_per_second].reshape(flags.shape[0], n, n_per_second).any(axis=2)


def lifting_drive(car, road_class, seed, speed, snr=SNR):
    """A drive of ``car`` whose tyres never pull (they may leave the road)."""
    return simulate_drive(
        car,
        road_class,
        seed,
        speed=speed,
        duration=DURATION,
        fs=FS,
        snr_db=snr,
        lift_off=True,
    )


def lift_off_rows(seed):
    """The lift-off study's rows of one seed: the paper's car and a randomised one."""
    out = []
    cases = [(c, v) for c in "ABCD" for v in (10.0, 25.0)] + [("E", 30.0)]
    for car_name, car in (("paper", vehicle_template("full")), ("random", random_car(seed))):
        car = with_contact(car, 0.2)
        for road_class, speed in cases:
            drive = lifting_drive(car, road_class, seed, speed)
            result = estimate(drive, car, speed)
            lifted, flagged = drive.tyre_forces <= 0.0, result.lifted
            sec_lifted = per_second(lifted, int(FS))
            sec_flagged = per_second(flagged, int(FS))
            longest = longest_lift(lifted, int(FS), FS)
            by_class = {}
            for name, low, high in LIFT_CLASSES:
                inside = (longest > 0) & (longest >= low) & (longest < (high or np.inf))
                by_class[f"seconds_lift_{name}"] = int(inside.sum())
                by_class[f"flagged_lift_{name}"] = int(
                    sec_flagged[:, : longest.shape[1]][inside].sum()
                )
            dx = speed / FS
            truth = drive.roads - drive.roads.mean(axis=1, keepdims=True)
            seg_with, seg_without = [], []
            for i, w in enumerate(("fl", "fr")):
                true_segments = iri(truth[i], dx, 100.0).segments
                for est_seg, true_seg in zip(result.iri_segments[f"road_{w}"], true_segments):
                    error = 100.0 * (est_seg["iri"] / true_seg["iri"] - 1.0)
                    x = np.arange(truth.shape[1]) * dx
                    inside = (x >= true_seg["start"]) & (x <= true_seg["end"])
                    (seg_with if lifted[i, inside].any() else seg_without).append(error)

            def share(a, where):
                return round(float(a[where].mean()), 5) if where.any() else ""

            row = {
                "car": car_name,
                "road_class": road_class,
                "speed": speed,
                "seed": seed,
                "lifted": round(float(lifted.mean()), 5),
                "flagged": round(float(flagged.mean()), 5),
                "recall": share(flagged, lifted),
                "false_alarms": share(flagged, ~lifted),
                "seconds_lifted": round(float(sec_lifted.mean()), 4),
                "second_recall": share(sec_flagged, sec_lifted),
                "second_false_alarms": share(sec_flagged, ~sec_lifted),
                **by_class,
                "segments_with_lift": len(seg_with),
                "iri_error_with_lift_pct": round(float(np.mean(seg_with)), 2) if seg_with else "",
                "iri_error_without_lift_pct": (
                    round(float(np.mean(seg_without)), 2) if seg_without else ""
                ),
                "iri_abs_error_without_lift_pct": (
                    round(float(np.mean(np.abs(seg_without))), 2) if seg_without else ""
                ),
            }
            out.append(row)
            print(row, flush=True)
    return out


#: The lift-off detectors compared: low-pass band [Hz], the margin's unit ("sd": standard
#: deviations of the wheel's dynamic tyre force, the detector's; "load": static loads W) and size.
DETECTORS = (
    (20.0, "sd", 0.0),
    (30.0, "sd", 0.0),
    (20.0, "sd", 0.3),
    (30.0, "sd", 0.2),
    (30.0, "sd", 0.3),
    (30.0, "sd", 0.4),
    (40.0, "sd", 0.3),
    (30.0, "load", 0.1),
    (30.0, "load", 0.15),
)
#: The drives the detectors are compared on: (class, speed [m/s]), with and without lifts.
DETECTOR_DRIVES = (("A", 25.0), ("B", 10.0), ("B", 25.0), ("C", 10.0), ("C", 25.0), ("D", 10.0))


def detector_flags(model, states, band, unit, margin):
    """Where a detector of ``DETECTORS`` flags each wheel off the road."""
    if unit == "sd":
        return detect_lift_off(model, states, FS, band, margin=margin).lifted
    found = detect_lift_off(model, states, FS, band, margin=0.0)
    return found.tyre_forces < margin * found.static_loads[:, None]


def detector_rows(seeds=(1, 2, 3, 4), snrs=(20.0, 10.0)):
    """The detectors' rows: per SNR and detector, pooled over the drives."""
    out = []
    for snr in snrs:
        counts = {
            d: {
                "lift": 0,
                "found": 0,
                "none": 0,
                "false": 0,
                "free": 0,
                "free_flagged": 0,
                "nearest": [],
            }
            for d in DETECTORS
        }
        for seed in seeds:
            for car in (vehicle_template("full"), random_car(seed)):
                car = with_contact(car, 0.2)
                for road_class, speed in DETECTOR_DRIVES:
                    drive = lifting_drive(car, road_class, seed, speed, snr)
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", DataWarning)
                        fitted = KalmanRoadEstimator("full", vehicle=car).fit(
                            observation_set(drive.sensors, "full"), speed
                        )
                    model = build_model("full", fitted.vehicle_.params())
                    lifted = per_second(drive.tyre_forces <= 0.0, int(FS))
                    force = drive.tyre_forces / static_loads(model)[:, None]
                    least = force[:, : lifted.shape[1] * int(FS)]
                    least = least.reshape(4, lifted.shape[1], -1).min(axis=2)
                    for detector in DETECTORS:
                        flags = per_second(
                            detector_flags(model, fitted.states_, *detector), int(FS)
                        )
                        c = counts[detector]
                        c["lift"] += int(lifted.sum())
                        c["found"] += int((flags & lifted).sum())
                        c["none"] += int((~lifted).sum())
                        c["false"] += int((flags & ~lifted).sum())
                        c["nearest"] += list(least[flags & ~lifted])
                        if not lifted.any():
                            c["free"] += flags.size
                            c["free_flagged"] += int(flags.sum())
                    print(snr, seed, road_class, speed, flush=True)
        for (band, unit, margin), c in counts.items():
            nearest = np.array(c["nearest"])
            out.append(
                {
                    "snr_db": snr,
                    "band_hz": band,
                    "margin": margin,
                    "margin_unit": unit,
                    "seconds_with_lift": c["lift"],
                    "second_recall": round(c["found"] / c["lift"], 4),
                    "seconds_without_lift": c["none"],
                    "second_false_alarms": round(c["false"] / c["none"], 4),
                    "seconds_of_drives_without_lift": c["free"],
                    "flagged_there": c["free_flagged"],
                    "false_alarm_least_force_median": (
                        round(float(np.median(nearest)), 3) if nearest.size else ""
                    ),
                    "false_alarm_least_force_max": (
                        round(float(nearest.max()), 3) if nearest.size else ""
                    ),
                }
            )
    return out


def write(path, table):
    """Write ``table`` (a list of dicts) to ``path`` as CSV, atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)


def main(
    seeds=3,
    footprint="docs/tyre/footprint.csv",
    lift_off="docs/tyre/lift_off.csv",
    detectors="docs/tyre/lift_detectors.csv",
):
    """Run ``seeds`` seeds of the footprint and lift-off studies, the detectors' comparison, and
    write their tables."""
    with one_blas_thread():
        write(footprint, [row for seed in range(1, seeds + 1) for row in footprint_rows(seed)])
        write(lift_off, [row for seed in range(1, seeds + 1) for row in lift_off_rows(seed)])
        write(detectors, detector_rows())


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3, *sys.argv[2:5])
