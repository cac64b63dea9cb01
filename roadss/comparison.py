"""ICA vs Kalman filter vs RTS smoother on the same full-car drives (``roadss compare``).

Every scenario is one full-car drive (ISO class, seed, sensor SNR, sprung-mass factor of the real
car); every estimator sees the same sensors. Metrics are MAC, Er, Ef per estimated road and for
the mean of the estimated roads, unbanded and inside road wavelengths 1-50 m, and run time.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from tqdm.auto import tqdm

from .estimate import KalmanRoadEstimator, RoadICA
from .estimation import PAYLOAD_FACTORS
from .experiments import ReproductionConfig, drive
from .files import save_figure, write_table
from .metrics import compare
from .road import reduced_inputs
from .sensors import observation_set

__all__ = ["ComparisonConfig", "COMPARED_METHODS", "fit_estimator", "run_comparison", "headline_table",
           "comparison_figure", "write_comparison"]

#: Estimators compared: name -> description.
COMPARED_METHODS = {
    "ica": "RoadICA (displacement observations, model-span resolution)",
    "kalman": "Kalman filter, nominal mass",
    "rts": "RTS smoother, nominal mass",
    "rts-payload": "RTS smoother, payload identified by likelihood",
}


@dataclass(frozen=True)
class ComparisonConfig:
    """Grid of the comparison.

    Attributes: ``models``, ``classes``, ``snr_db`` (None = noise-free), ``mass_factors`` of
    the real car, ``n_seeds``, and the drive settings ``duration`` [s], ``fs`` [Hz],
    ``speed`` [m/s], ``seed``, ``band_m`` [m].
    """

    models: tuple = ("quarter", "pitch", "roll", "full")
    classes: tuple = tuple("ABCDE")
    snr_db: tuple = (None, 20.0, 10.0, 5.0, 0.9)
    mass_factors: tuple = (1.0, 1.2, 1.4)
    n_seeds: int = 2
    duration: float = 60.0
    fs: float = 200.0
    speed: float = 15.0
    seed: int = 7000
    band_m: tuple = (1.0, 50.0)

    @classmethod
    def quick(cls) -> "ComparisonConfig":
        """A reduced grid: classes A, C, E; SNR none and 5 dB; mass 1.0 and 1.4; 1 seed, 30 s."""
        return cls(classes=("A", "C", "E"), snr_db=(None, 5.0), mass_factors=(1.0, 1.4), n_seeds=1, duration=30.0)

    def drive_config(self) -> ReproductionConfig:
        """The drive settings as a :class:`~roadss.experiments.ReproductionConfig`."""
        return ReproductionConfig(n_seeds=self.n_seeds, duration=self.duration, fs=self.fs, speed=self.speed,
                                  seed=self.seed, band_m=self.band_m)


def fit_estimator(method: str, model: str, observations, speed: float, seed: int = 0):
    """Fit one of ``COMPARED_METHODS`` to an observation set; returns the fitted estimator.

    Parameters
    ----------
    method : {"ica", "kalman", "rts", "rts-payload"}
        Estimator.
    model : {"quarter", "pitch", "roll", "full"}
        Model.
    observations : Observations
        The model's observation set.
    speed : float
        Speed [m/s].
    seed : int
        ICA seed.
    """
    if method == "ica":
        return RoadICA(model, random_state=seed).fit(observations)
    if method == "kalman":
        return KalmanRoadEstimator(model, smoother=False).fit(observations, speed)
    if method == "rts":
        return KalmanRoadEstimator(model).fit(observations, speed)
    if method == "rts-payload":
        return KalmanRoadEstimator(model, mass_factors=PAYLOAD_FACTORS).fit(observations, speed)
    raise ValueError(f"method must be one of {', '.join(COMPARED_METHODS)}; got {method!r}")


def run_comparison(cfg: ComparisonConfig, progress: bool = True) -> list:
    """Run the grid; one row per (scenario, model, method, road) plus one for the mean road.

    Parameters
    ----------
    cfg : ComparisonConfig
        The grid.
    progress : bool
        Show a progress bar.
    """
    dcfg = cfg.drive_config()
    total = len(cfg.classes) * cfg.n_seeds * len(cfg.snr_db) * len(cfg.mass_factors) * len(cfg.models)
    rows = []
    with tqdm(total=total, desc="compare", unit="scenario", disable=not progress) as bar:
        for ci, road_class in enumerate(cfg.classes):
            for k in range(cfg.n_seeds):
                seed = cfg.seed + 100 * ci + k
                for mass in cfg.mass_factors:
                    clean, inputs = drive(road_class, seed, dcfg, mass)
                    for snr in cfg.snr_db:
                        sensors = clean if snr is None else clean.with_noise(snr, seed=seed + 1)
                        for model in cfg.models:
                            rows.extend(_scenario(cfg, model, sensors, inputs, road_class, seed, snr, mass))
                            bar.update(1)
    return rows


def _scenario(cfg, model, sensors, inputs, road_class, seed, snr, mass):
    obs = observation_set(sensors, model)
    truth = reduced_inputs(inputs, model)
    truth = truth - truth.mean(axis=1, keepdims=True)
    out = []
    for method in COMPARED_METHODS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            t0 = time.perf_counter()
            est = fit_estimator(method, model, obs, cfg.speed, seed)
            elapsed = time.perf_counter() - t0
        road = est.road_ - est.road_.mean(axis=1, keepdims=True)
        pairs = [(name, truth[j], road[j]) for j, name in enumerate(est.road_names_)]
        if len(pairs) > 1:
            pairs.append(("mean", truth.mean(axis=0), road.mean(axis=0)))
        for name, s, s_hat in pairs:
            raw = compare(s, s_hat)
            band = compare(s, s_hat, fs=cfg.fs, speed=cfg.speed, band_m=cfg.band_m)
            out.append({"road_class": road_class, "seed": seed, "snr_db": "none" if snr is None else snr,
                        "mass_factor": mass, "model": model, "method": method, "road": name,
                        "mac": raw["mac"], "er": raw["er"], "ef": raw["ef"], "mac_band": band["mac"],
                        "er_band": band["er"], "ef_band": band["ef"], "elapsed_s": elapsed,
                        "mass_found": getattr(est, "mass_factor_", None)})
    return out


def _mean(rows, key):
    return float(np.mean([r[key] for r in rows])) if rows else float("nan")


def headline_table(rows) -> list:
    """Mean band MAC per model and method in three situations, per road and for the mean road.

    Situations: ``clean`` (nominal mass, no noise), ``snr5`` (nominal mass, 5 dB),
    ``payload40_snr5`` (+40 % sprung mass, 5 dB), averaged over classes and seeds.

    Parameters
    ----------
    rows : list of dict
        Output of :func:`run_comparison`.
    """
    situations = {"clean": ("none", 1.0), "snr5": (5.0, 1.0), "payload40_snr5": (5.0, 1.4)}
    table = []
    models = list(dict.fromkeys(r["model"] for r in rows))
    for model in models:
        for method in COMPARED_METHODS:
            row = {"model": model, "method": method}
            for label, (snr, mass) in situations.items():
                sel = [r for r in rows if r["model"] == model and r["method"] == method and r["snr_db"] == snr
                       and r["mass_factor"] == mass]
                per_road = [r for r in sel if r["road"] != "mean"]
                mean_road = [r for r in sel if r["road"] == "mean"] or per_road
                row[f"{label}_mac_band_road"] = _mean(per_road, "mac_band")
                row[f"{label}_mac_band_mean"] = _mean(mean_road, "mac_band")
            sel = [r for r in rows if r["model"] == model and r["method"] == method]
            row["elapsed_s"] = _mean(sel, "elapsed_s")
            table.append(row)
    return table


def _curves(rows, model, key, values, fixed):
    curves = {}
    for method in COMPARED_METHODS:
        pts = []
        for v in values:
            sel = [r for r in rows if r["model"] == model and r["method"] == method and r[key] == v
                   and all(r[k] == fv for k, fv in fixed.items()) and r["road"] != "mean"]
            pts.append(_mean(sel, "mac_band"))
        curves[method] = pts
    return curves


def comparison_figure(rows, cfg: ComparisonConfig):
    """Band MAC per road against SNR (nominal mass) and against the payload (5 dB or the
    noisiest SNR), one column per model.

    Parameters
    ----------
    rows : list of dict
        Output of :func:`run_comparison`.
    cfg : ComparisonConfig
        The grid.
    """
    from matplotlib.figure import Figure

    snrs = [s for s in cfg.snr_db if s is not None]
    noisy = 5.0 if 5.0 in cfg.snr_db else (snrs[-1] if snrs else None)
    fig = Figure(figsize=(4.2 * len(cfg.models), 7.5), layout="constrained")
    axes = fig.subplots(2, len(cfg.models), squeeze=False, sharey=True)
    for j, model in enumerate(cfg.models):
        labels = ["none" if s is None else s for s in cfg.snr_db]
        x = [50.0 if s is None else s for s in cfg.snr_db]  # noise-free drawn at 50 dB
        for method, pts in _curves(rows, model, "snr_db", labels, {"mass_factor": 1.0}).items():
            axes[0, j].plot(x, pts, marker="o", label=method)
        axes[0, j].set_title(f"{model} model, nominal mass")
        axes[0, j].set_xlabel("sensor SNR [dB] (50 = noise-free)")
        snr_label = "none" if noisy is None else noisy
        for method, pts in _curves(rows, model, "mass_factor", list(cfg.mass_factors),
                                   {"snr_db": snr_label}).items():
            axes[1, j].plot(cfg.mass_factors, pts, marker="o", label=method)
        axes[1, j].set_title(f"{model} model, SNR {snr_label} dB")
        axes[1, j].set_xlabel("sprung-mass factor of the real car")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
            ax.set_ylim(0, 1.02)
    for ax in axes[:, 0]:
        ax.set_ylabel("band MAC (1-50 m), per road")
    axes[0, 0].legend(fontsize=8, loc="lower right")
    return fig


def write_comparison(out, quick: bool = False, progress: bool = True) -> list:
    """Run the comparison and write ``compare_runs.csv``, ``compare_headline.csv`` (+ ``.md``) and
    ``compare.png`` into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder.
    quick : bool
        Reduced grid (:meth:`ComparisonConfig.quick`).
    progress : bool
        Show a progress bar.
    """
    cfg = ComparisonConfig.quick() if quick else ComparisonConfig()
    rows = run_comparison(cfg, progress=progress)
    out = Path(out)
    written = list(write_table(rows, out / "compare_runs.csv", markdown=False))
    written += write_table(headline_table(rows), out / "compare_headline.csv", digits=3)
    written.append(save_figure(comparison_figure(rows, cfg), out / "compare.png"))
    return written
