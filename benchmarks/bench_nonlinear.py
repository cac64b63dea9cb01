"""Nonlinear full car: simulation and estimation speed, 100 s at 1 kHz, and filterpy's time.

The car: the paper's full car with bilinear dampers 3:1 (500 / 1500 N s/m) on every corner, a
class C road at 20 m/s, SNR 20 dB. Prints one JSON line: simulate_s and
simulate_real_time_factor (:func:`roadss.simulation.nonlinear.simulate_nonlinear`),
estimate_s and estimate_real_time_factor (``KalmanRoadEstimator(vehicle=car)``, the RTS
smoother with the residual-force correction), filterpy_s (the same estimator with
``backend="filterpy"``) and its ratio to the fast path, each the best of REPEAT runs, and the
band MAC per wheel of both. The two backends run the same passes and start every smoother
pass alike, from a stationary first state (filterpy from x = 0 with the stationary covariance);
they differ in the sensors' offsets and drifts: the fast smoother fits them with the states,
filterpy's runs on each channel less its linear trend (it has no trend terms). One BLAS
thread, as the roadss command runs. The first calls compile the numba loops (about 10 s on a
fresh install; cached after).
"""

import dataclasses
import json

from timing import best_of

from roadss.core.metrics import band_limit, mac
from roadss.core.threads import one_blas_thread
from roadss.estimate import KalmanRoadEstimator
from roadss.io.sensors import SensorData, observation_set
from roadss.road import paper_excitation
from roadss.simulation.nonlinear import simulate_nonlinear
from roadss.vehicle.characteristics import Bilinear
from roadss.vehicle.files import vehicle_template

REPEAT = 3  #: runs of each timed step, the best of them reported (filterpy: ~2 min a run)


def _band_mac(truth, road, fs, speed):
    truth = truth - truth.mean(axis=1, keepdims=True)
    road = road - road.mean(axis=1, keepdims=True)
    return [
        round(float(m), 4) for m in mac(band_limit(truth, fs, speed), band_limit(road, fs, speed))
    ]


def main():
    one_blas_thread()
    fs, speed, duration = 1000.0, 20.0, 100.0
    car = vehicle_template("full")
    damper = Bilinear(500.0, 1500.0)
    car = dataclasses.replace(car, values={**car.values, "cs_front": damper, "cs_rear": damper})
    exc = paper_excitation("C", speed=speed, duration=duration, fs=fs, random_state=3)
    simulate_nonlinear(car, exc.time[:100], exc.inputs[:, :100])  # compile
    simulate_s, res = best_of(lambda: simulate_nonlinear(car, exc.time, exc.inputs), repeat=REPEAT)
    sensors = SensorData.from_simulation(res).with_noise(20.0, random_state=4)
    obs = observation_set(sensors, "full")
    fast = KalmanRoadEstimator("full", vehicle=car)
    estimate_s, est = best_of(lambda: fast.fit(obs, speed), repeat=REPEAT)
    ref = KalmanRoadEstimator("full", vehicle=car, backend="filterpy")
    filterpy_s, ref_est = best_of(lambda: ref.fit(obs, speed), repeat=REPEAT)
    print(
        json.dumps(
            {
                "n_samples": int(exc.time.size),
                "simulate_s": round(simulate_s, 3),
                "simulate_real_time_factor": round(duration / simulate_s, 1),
                "estimate_s": round(estimate_s, 3),
                "estimate_real_time_factor": round(duration / estimate_s, 1),
                "filterpy_s": round(filterpy_s, 2),
                "ratio": round(filterpy_s / estimate_s, 1),
                "band_mac_fast": _band_mac(exc.inputs, est.road_, fs, speed),
                "band_mac_filterpy": _band_mac(exc.inputs, ref_est.road_, fs, speed),
            }
        )
    )


if __name__ == "__main__":
    main()
