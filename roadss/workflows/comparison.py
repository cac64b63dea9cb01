"""ICA vs Kalman filter vs RTS smoother on the same full-car drives (``roadss compare``).

Every scenario is one full-car drive (ISO class, seed, sensor SNR, sprung-mass factor of the real
car); every estimator sees the same sensors. Metrics are MAC, Er, Ef per estimated road and for
the mean of the estimated roads, unbanded and inside road wavelengths 1-50 m, and run time.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from roadss.core.files import save_figure, write_table
from roadss.core.registry import ESTIMATORS
from roadss.estimate.factory import make_estimator
from roadss.simulation.drives import check_drive_vehicle, vehicle_drive
from roadss.simulation.scenario import DriveSettings, drive, evaluate, scenario_seed

__all__ = [
    "ComparisonConfig",
    "run_comparison",
    "headline_table",
    "comparison_figure",
    "write_comparison",
]


@dataclass(frozen=True)
class ComparisonConfig:
    """Grid of the comparison; every estimator of :data:`~roadss.core.registry.ESTIMATORS` runs.

    Attributes
    ----------
    models : tuple of str
        Vehicle models whose observation sets are estimated.
    classes : tuple of str
        ISO road classes.
    snr_db : tuple of float or None
        Sensor SNR values [dB]; None is noise-free.
    mass_factors : tuple of float
        Sprung-mass factors of the real car (the estimators keep the nominal car).
    n_seeds : int
        Realisations per grid point.
    drive : DriveSettings
        Recording of every drive (:class:`~roadss.simulation.scenario.DriveSettings`).
    seed : int
        Base seed (:func:`~roadss.simulation.scenario.scenario_seed`).
    vehicle : Vehicle, optional
        A full car of a vehicle file: the drives are that car's
        (:func:`roadss.simulation.drives.vehicle_drive`) and the estimators use it.
    """

    models: tuple = ("quarter", "pitch", "roll", "full")
    classes: tuple = tuple("ABCDE")
    snr_db: tuple = (None, 20.0, 10.0, 5.0, 0.9)
    mass_factors: tuple = (1.0, 1.2, 1.4)
    n_seeds: int = 2
    drive: DriveSettings = field(default_factory=DriveSettings)
    seed: int = 7000
    vehicle: object = None

    def __post_init__(self):
        if self.vehicle is not None:
            check_drive_vehicle(self.vehicle, self.models, "a comparison", "models = ('full',)")

    @classmethod
    def quick(cls) -> "ComparisonConfig":
        """A reduced grid: classes A, C, E; SNR none and 5 dB; mass 1.0 and 1.4; 1 seed, 30 s.

        Returns
        -------
        ComparisonConfig
            The reduced grid.
        """
        return cls(
            classes=("A", "C", "E"),
            snr_db=(None, 5.0),
            mass_factors=(1.0, 1.4),
            n_seeds=1,
            drive=DriveSettings(duration=30.0),
        )


def run_comparison(cfg: ComparisonConfig, progress: bool = True) -> list:
    """Run the grid; one row per (scenario, model, estimator, road) plus one for the mean road.

    Parameters
    ----------
    cfg : ComparisonConfig
        The grid.
    progress : bool
        Show a progress bar.

    Returns
    -------
    list of dict
        Keys ``road_class``, ``seed``, ``snr_db`` (``"none"`` when noise-free), ``mass_factor``,
        ``model``, ``method`` (a key of :data:`~roadss.core.registry.ESTIMATORS`), ``road``,
        ``mac``, ``er``, ``ef``, ``mac_band``, ``er_band``, ``ef_band``, ``elapsed_s``,
        ``mass_found``.
    """
    total = (
        len(cfg.classes) * cfg.n_seeds * len(cfg.snr_db) * len(cfg.mass_factors) * len(cfg.models)
    )
    rows = []
    with tqdm(total=total, desc="compare", unit="scenario", disable=not progress) as bar:
        for road_class in cfg.classes:
            for k in range(cfg.n_seeds):
                seed = scenario_seed(cfg.seed, road_class, k)
                for mass in cfg.mass_factors:
                    for snr in cfg.snr_db:
                        if cfg.vehicle is None:
                            sensors, inputs = drive(road_class, seed, cfg.drive, mass, snr)
                        else:
                            sensors, inputs = vehicle_drive(
                                cfg.vehicle, road_class, seed, cfg.drive, mass, snr
                            )
                        for model in cfg.models:
                            for label, (method, identify) in ESTIMATORS.items():
                                est = make_estimator(
                                    method,
                                    model,
                                    identify=identify,
                                    random_state=seed,
                                    vehicle=cfg.vehicle,
                                )
                                result = evaluate(est, sensors, inputs, cfg.drive)
                                for r in result.rows:
                                    rows.append(
                                        {
                                            "road_class": road_class,
                                            "seed": seed,
                                            "snr_db": "none" if snr is None else snr,
                                            "mass_factor": mass,
                                            "model": model,
                                            "method": label,
                                            "road": r["road"],
                                            **{
                                                key: r[key]
                                                for key in (
                                                    "mac",
                                                    "er",
                                                    "ef",
                                                    "mac_band",
                                                    "er_band",
                                                    "ef_band",
                                                )
                                            },
                                            "elapsed_s": result.fit_s,
                                            "mass_found": getattr(
                                                result.estimator, "mass_factor_", None
                                            ),
                                        }
                                    )
                            bar.update(1)
    return rows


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

    Returns
    -------
    list of dict
        One row per model and method: ``{situation}_mac_band_road`` (mean over roads),
        ``{situation}_mac_band_mean`` (mean road) and ``elapsed_s``.
    """
    situations = {"clean": ("none", 1.0), "snr5": (5.0, 1.0), "payload40_snr5": (5.0, 1.4)}
    table = []
    models = list(dict.fromkeys(r["model"] for r in rows))
    for model in models:
        for method in ESTIMATORS:
            row = {"model": model, "method": method}
            for label, (snr, mass) in situations.items():
                sel = [
                    r
                    for r in rows
                    if r["model"] == model
                    and r["method"] == method
                    and r["snr_db"] == snr
                    and r["mass_factor"] == mass
                ]
                per_road = [r for r in sel if r["road"] != "mean"]
                mean_road = [r for r in sel if r["road"] == "mean"] or per_road
                row[f"{label}_mac_band_road"] = _mean(per_road, "mac_band")
                row[f"{label}_mac_band_mean"] = _mean(mean_road, "mac_band")
            sel = [r for r in rows if r["model"] == model and r["method"] == method]
            row["elapsed_s"] = _mean(sel, "elapsed_s")
            table.append(row)
    return table


def _curves(rows, model, key, values, fixed):
    """Mean band MAC per road of each estimator at each of ``values`` of ``key``."""
    curves = {}
    for method in ESTIMATORS:
        pts = []
        for v in values:
            sel = [
                r
                for r in rows
                if r["model"] == model
                and r["method"] == method
                and r[key] == v
                and all(r[k] == fv for k, fv in fixed.items())
                and r["road"] != "mean"
            ]
            pts.append(_mean(sel, "mac_band"))
        curves[method] = pts
    return curves


def comparison_figure(rows, cfg: ComparisonConfig):
    """Band MAC per road against SNR and against the payload, one column per model.

    Top row: against SNR at the nominal mass, noise-free sensors a point of their own
    ("clean", right of the SNR scale, joined to nothing); bottom row: against the payload at
    5 dB (or the noisiest SNR of the grid). Each estimator keeps one colour, marker and line
    style in every panel, and one legend below the panels names them
    (:func:`roadss.workflows.plotting.mac_series`: lines join four or more x values, fewer are
    points side by side).

    Parameters
    ----------
    rows : list of dict
        Output of :func:`run_comparison`, or the rows of ``compare_runs.csv`` with numbers read
        as numbers (``snr_db`` ``"none"`` when noise-free).
    cfg : ComparisonConfig
        The grid.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows of panels, one column per model.
    """
    # heavy: matplotlib loads only when a figure is drawn
    from matplotlib.figure import Figure  # heavy: only when the figure is drawn

    from roadss.workflows.plotting import mac_series  # heavy: loads matplotlib

    snrs = [s for s in cfg.snr_db if s is not None]
    noisy = 5.0 if 5.0 in cfg.snr_db else (snrs[-1] if snrs else None)
    snr_label = "none" if noisy is None else noisy
    fig = Figure(figsize=(4.2 * len(cfg.models), 7.8), layout="constrained")
    axes = fig.subplots(2, len(cfg.models), squeeze=False, sharey=True)
    labels = ["none" if s is None else s for s in cfg.snr_db]
    masses = list(cfg.mass_factors)
    for j, model in enumerate(cfg.models):
        top = _curves(rows, model, "snr_db", labels, {"mass_factor": 1.0})
        handles = mac_series(
            axes[0, j],
            {method: (list(cfg.snr_db), pts, None) for method, pts in top.items()},
            snr_axis=True,
        )
        axes[0, j].set_title(f"{model} model, nominal mass")
        axes[0, j].set_xlabel("sensor SNR [dB]; clean: noise-free")
        bottom = _curves(rows, model, "mass_factor", masses, {"snr_db": snr_label})
        mac_series(axes[1, j], {method: (masses, pts, None) for method, pts in bottom.items()})
        noise = "noise-free" if noisy is None else f"SNR {noisy:g} dB"
        axes[1, j].set_title(f"{model} model, {noise}")
        axes[1, j].set_xlabel("sprung-mass factor of the real car")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
            ax.set_ylim(0, 1.05)
    for ax in axes[:, 0]:
        ax.set_ylabel("band MAC (1-50 m), mean per road")
    fig.legend(
        handles,
        list(ESTIMATORS),
        loc="outside lower center",
        ncol=len(ESTIMATORS),
        fontsize=9,
        title="estimator (every panel)",
        title_fontsize=9,
    )
    return fig


def write_comparison(out, quick: bool = False, progress: bool = True, vehicle=None) -> list:
    """Run the comparison and write its tables and figure into ``out``.

    Files: ``compare_runs.csv`` (every run), ``compare_headline.csv`` (+ ``.md``) and
    ``compare.png``.

    Parameters
    ----------
    out : str or Path
        Output folder.
    quick : bool
        Reduced grid (:meth:`ComparisonConfig.quick`).
    progress : bool
        Show a progress bar.
    vehicle : Vehicle, optional
        Compare on drives of this full car (the full model only).

    Returns
    -------
    list of Path
        The files written.
    """
    cfg = ComparisonConfig.quick() if quick else ComparisonConfig()
    if vehicle is not None:
        cfg = dataclasses.replace(cfg, models=("full",), vehicle=vehicle)
    rows = run_comparison(cfg, progress=progress)
    out = Path(out)
    written = list(write_table(rows, out / "compare_runs.csv", markdown=False))
    written += write_table(headline_table(rows), out / "compare_headline.csv", digits=3)
    written.append(save_figure(comparison_figure(rows, cfg), out / "compare.png"))
    return written
