"""Studies over many scenarios: a TOML grid, a resumable runner (local processes or Dask), reports.

A scenario is one full-car drive (class, seed, speed, record, SNR, payload), its sensors, every
requested estimator (model x method) and their metrics. Each finished scenario is one line of
``results.jsonl`` in the study folder, keyed by a hash of its parameters and appended with a
single write by the coordinating process; a rerun skips every hash already there, and a line
torn by a crash is ignored. A scenario that raises is recorded with its error.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from roadss.core.files import read_toml, write_text
from roadss.core.metrics import DEFAULT_BAND_M
from roadss.core.parallel import run_tasks
from roadss.core.registry import ESTIMATORS, MODEL_NAMES, ROAD_AMPLITUDES, ROAD_CLASSES
from roadss.core.validation import check_choice
from roadss.estimate.factory import make_estimator
from roadss.simulation.drives import check_drive_vehicle, vehicle_drive
from roadss.simulation.scenario import DriveSettings, drive, evaluate, scenario_seed
from roadss.vehicle import read_vehicle, vehicle_from_toml

__all__ = [
    "StudyConfig",
    "load_study",
    "scenarios",
    "scenario_key",
    "run_scenario",
    "run_study",
    "read_results",
    "SCHEDULERS",
]

SCHEDULERS = ("processes", "dask")


@dataclass(frozen=True)
class StudyConfig:
    """A study grid (see :func:`load_study` for the TOML form).

    Attributes
    ----------
    road_classes : tuple of str
        ISO road classes.
    seeds : int
        Realisations per grid point.
    speeds : tuple of float
        Speeds [m/s].
    duration : float
        Record length [s], after ``settle``.
    fs : float
        Sample rate [Hz].
    snr_db : tuple of float or None
        Sensor SNR values [dB]; None is noise-free.
    mass_factors : tuple of float
        Sprung-mass factors of the real car.
    models : tuple of str
        Models estimated (:data:`roadss.core.registry.MODEL_NAMES`).
    methods : tuple of str
        Estimators run (keys of :data:`roadss.core.registry.ESTIMATORS`).
    settle : float
        Simulated and discarded time before the record [s].
    band_m : (float, float)
        Wavelength band [m] of the banded metrics.
    base_seed : int
        Base seed (:func:`roadss.simulation.scenario.scenario_seed`).
    road_amplitudes : {"random", "fixed"}
        Harmonic amplitudes of the tracks: Rayleigh-distributed by default, so the roads of a
        class vary in rms as a Gaussian process's do; ``"fixed"`` for the paper's roads.
    vehicle : str, optional
        A full-car vehicle file (relative paths from the study file's folder): the drives are
        that car's (:func:`roadss.simulation.drives.simulate_drive`, nonlinear parts included)
        and the estimators use it; only the ``full`` model then.
    """

    road_classes: tuple = ("C",)
    seeds: int = 1
    speeds: tuple = (15.0,)
    duration: float = 30.0
    fs: float = 200.0
    snr_db: tuple = (None,)
    mass_factors: tuple = (1.0,)
    models: tuple = ("full",)
    methods: tuple = ("rts",)
    settle: float = 5.0
    band_m: tuple = DEFAULT_BAND_M
    base_seed: int = 0
    road_amplitudes: str = "random"
    vehicle: str = None

    def __post_init__(self):
        for key in (
            "road_classes",
            "speeds",
            "snr_db",
            "mass_factors",
            "models",
            "methods",
            "band_m",
        ):
            if not isinstance(getattr(self, key), (tuple, list)):
                raise ValueError(f"{key} must be a list, got {getattr(self, key)!r}")
        for c in self.road_classes:
            check_choice("road_classes", c, ROAD_CLASSES)
        if isinstance(self.seeds, bool) or not (isinstance(self.seeds, int) and self.seeds >= 1):
            raise ValueError(
                "seeds must be a positive integer (realisations per grid point), got "
                f"{self.seeds!r}"
            )
        for key in ("duration", "fs"):
            _check_number(key, getattr(self, key), "a number > 0", lambda v: v > 0)
        _check_number("settle", self.settle, "a number >= 0 [s]", lambda v: v >= 0)
        for key in ("speeds", "mass_factors", "band_m"):
            for v in getattr(self, key):
                _check_number(key, v, "numbers > 0", lambda v: v > 0)
        for m in self.models:
            check_choice("models", m, MODEL_NAMES)
        for m in self.methods:
            check_choice("methods", m, ESTIMATORS)
        check_choice("road_amplitudes", self.road_amplitudes, ROAD_AMPLITUDES)
        for v in self.snr_db:
            if v is not None:
                _check_number("snr_db", v, "numbers [dB] or 'none'", lambda v: True)
        if self.vehicle is not None:
            check_drive_vehicle(self.car(), self.models, "a study", 'models = ["full"]')

    def car(self):
        """The vehicle file's car (None without one).

        Returns
        -------
        Vehicle or None
            The car.
        """
        if self.vehicle is None:
            return None

        if not isinstance(self.vehicle, str):
            raise ValueError(f"vehicle must be a file name, got {self.vehicle!r}")
        return read_vehicle(self.vehicle)


def _check_number(key, value, expected, ok):
    """Raise ``ValueError`` naming ``key`` unless ``value`` is a finite number and ``ok(value)``."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not (number and np.isfinite(value) and ok(value)):
        raise ValueError(f"{key} must be {expected}, got {value!r}")


def load_study(path) -> StudyConfig:
    """Read a study TOML file: a ``[study]`` table with the :class:`StudyConfig` keys.

    ``snr_db`` accepts ``"none"`` for noise-free sensors. Unknown keys raise ``ValueError``.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    StudyConfig
        The validated grid.
    """
    path = Path(path)
    data = read_toml(path, "study file")
    table = data.get("study")
    if not isinstance(table, dict):
        raise ValueError(f"study file {str(path)!r} needs a [study] table")
    known = set(StudyConfig.__dataclass_fields__)
    unknown = sorted(set(table) - known)
    if unknown:
        raise ValueError(
            f"unknown key(s) {', '.join(unknown)} in [study]; known: {', '.join(sorted(known))}"
        )
    values = {}
    for key, value in table.items():
        if key == "vehicle" and isinstance(value, str):
            value = str(path.parent / value)
        elif key == "snr_db":
            value = tuple(
                None if (isinstance(v, str) and v.lower() == "none") else v for v in value
            )
        elif isinstance(value, list):
            value = tuple(value)
        values[key] = value
    return StudyConfig(**values)


def scenarios(cfg: StudyConfig) -> list:
    """The grid as a list of scenario dicts (JSON-serialisable), in a fixed order.

    Parameters
    ----------
    cfg : StudyConfig
        The study.

    Returns
    -------
    list of dict
        One dict per scenario: class, seed, speed, record, SNR, mass, models, methods, band,
        road amplitudes.
    """
    car = cfg.car()
    vehicle = {} if car is None else {"vehicle": car.to_toml()}
    out = []
    for road_class in cfg.road_classes:
        for k in range(cfg.seeds):
            for speed in cfg.speeds:
                for mass in cfg.mass_factors:
                    for snr in cfg.snr_db:
                        out.append(
                            {
                                "road_class": road_class,
                                "seed": scenario_seed(cfg.base_seed, road_class, k),
                                "speed": float(speed),
                                "duration": float(cfg.duration),
                                "fs": float(cfg.fs),
                                "settle": float(cfg.settle),
                                "snr_db": None if snr is None else float(snr),
                                "mass_factor": float(mass),
                                "models": list(cfg.models),
                                "methods": list(cfg.methods),
                                "band_m": list(cfg.band_m),
                                "road_amplitudes": cfg.road_amplitudes,
                                **vehicle,
                            }
                        )
    return out


def scenario_key(scenario: dict) -> str:
    """Hash of a scenario's parameters (16 hex digits of SHA-256 over canonical JSON).

    Parameters
    ----------
    scenario : dict
        One entry of :func:`scenarios`.

    Returns
    -------
    str
        16 hex digits.
    """
    return hashlib.sha256(json.dumps(scenario, sort_keys=True).encode()).hexdigest()[:16]


def run_scenario(scenario: dict) -> dict:
    """Run one scenario; returns its result row (never raises: errors go into ``error``).

    Parameters
    ----------
    scenario : dict
        One entry of :func:`scenarios`.

    Returns
    -------
    dict
        The scenario's parameters, ``key``, ``error`` (empty when it ran), per estimator
        ``{model}.{method}.{metric}``, and ``scenario_s``.
    """
    row = {
        "key": scenario_key(scenario),
        **{k: v for k, v in scenario.items() if k not in ("models", "methods", "vehicle")},
        "error": "",
    }
    if "vehicle" in scenario:  # the car's file text: in the row, its hash
        row["vehicle"] = hashlib.sha256(scenario["vehicle"].encode()).hexdigest()[:16]
    row["band_m"] = "-".join(f"{b:g}" for b in scenario["band_m"])
    t_start = time.perf_counter()
    try:
        settings = DriveSettings(
            duration=scenario["duration"],
            settle=scenario["settle"],
            fs=scenario["fs"],
            speed=scenario["speed"],
            band_m=tuple(scenario["band_m"]),
            road_amplitudes=scenario.get("road_amplitudes", "fixed"),
        )
        car = None
        if "vehicle" in scenario:
            car = vehicle_from_toml(scenario["vehicle"])
            sensors, inputs = vehicle_drive(
                car,
                scenario["road_class"],
                scenario["seed"],
                settings,
                scenario["mass_factor"],
                scenario["snr_db"],
            )
        else:
            sensors, inputs = drive(
                scenario["road_class"],
                scenario["seed"],
                settings,
                scenario["mass_factor"],
                scenario["snr_db"],
            )
        for model in scenario["models"]:
            for label in scenario["methods"]:
                method, identify = ESTIMATORS[label]
                est = make_estimator(
                    method,
                    model,
                    identify=identify,
                    random_state=scenario["seed"],
                    vehicle=car,
                )
                result = evaluate(est, sensors, inputs, settings)
                roads = result.per_road()
                mean_road = result.rows[-1]  # the mean road, or the only road
                prefix = f"{model}.{label}"
                row.update(
                    {
                        f"{prefix}.{key}": float(np.mean([r[key] for r in roads]))
                        for key in ("mac", "er", "ef", "mac_band", "ef_band")
                    }
                )
                row.update(
                    {
                        f"{prefix}.mac_band_mean_road": mean_road["mac_band"],
                        f"{prefix}.elapsed_s": result.fit_s,
                    }
                )
    except Exception as exc:  # recorded, the study goes on
        row["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        row["traceback"] = traceback.format_exc(limit=5)
    row["scenario_s"] = time.perf_counter() - t_start
    return row


def read_results(folder) -> list:
    """Rows of ``folder/results.jsonl``, first occurrence of each key, torn lines skipped.

    Parameters
    ----------
    folder : str or Path
        Study folder.

    Returns
    -------
    list of dict
        The saved result rows.
    """
    path = Path(folder) / "results.jsonl"
    if not path.is_file():
        return []
    rows, seen = [], set()
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut short by a crash
        if row.get("key") not in seen:
            seen.add(row.get("key"))
            rows.append(row)
    return rows


def _append(fd, row):
    data = (json.dumps(row, sort_keys=True) + "\n").encode()
    os.write(fd, data)  # one write on an O_APPEND descriptor
    os.fsync(fd)


def run_study(
    cfg: StudyConfig,
    out,
    workers: int = 1,
    scheduler: str = "processes",
    address=None,
    progress: bool = True,
    limit: int = None,
) -> dict:
    """Run the scenarios of ``cfg`` not yet in ``out/results.jsonl``; returns counts.

    Parameters
    ----------
    cfg : StudyConfig
        The study.
    out : str or Path
        Study folder (created if missing); ``study.json`` records the grid.
    workers : int
        Local processes that run scenarios (``scheduler="processes"``): this one and
        ``workers - 1`` spawned ones.
    scheduler : {"processes", "dask"}
        Local process pool, or a Dask distributed cluster.
    address : str or dask.distributed.Client, optional
        Dask scheduler address (``tcp://host:8786``) or a Client (``scheduler="dask"``).
    progress : bool
        Show a progress bar (scenarios done / total and rate).
    limit : int, optional
        Stop after this many new scenarios (for tests and trial runs).

    Returns
    -------
    dict
        ``total``, ``already_done``, ``run`` and ``errors``: scenario counts.
    """
    if scheduler not in SCHEDULERS:
        raise ValueError(f"scheduler must be one of {', '.join(SCHEDULERS)}; got {scheduler!r}")
    if scheduler == "dask" and address is None:
        raise ValueError(
            "scheduler='dask' needs address (tcp://host:port or a dask.distributed.Client)"
        )
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    grid = scenarios(cfg)
    write_text(
        out / "study.json",
        json.dumps({"config": cfg.__dict__, "n_scenarios": len(grid)}, indent=2, default=list),
    )
    done = {r["key"] for r in read_results(out)}
    todo = [s for s in grid if scenario_key(s) not in done]
    if limit is not None:
        todo = todo[:limit]
    counts = {
        "total": len(grid),
        "already_done": len(grid) - len([s for s in grid if scenario_key(s) not in done]),
        "run": 0,
        "errors": 0,
    }
    fd = os.open(out / "results.jsonl", os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        size = os.fstat(fd).st_size
        if size and os.pread(fd, 1, size - 1) != b"\n":
            os.write(fd, b"\n")  # seal a line torn by a crash, so the next row starts clean
        rows = run_tasks(run_scenario, todo, scheduler, workers, address)
        with tqdm(
            total=len(grid),
            initial=counts["already_done"],
            desc="study",
            unit="scenario",
            disable=not progress,
        ) as bar:
            for row in rows:
                _append(fd, row)
                counts["run"] += 1
                counts["errors"] += bool(row["error"])
                bar.update(1)
    finally:
        os.close(fd)
    return counts
