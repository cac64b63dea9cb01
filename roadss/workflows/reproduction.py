"""The paper's tables and figures, and the reproduction behind ``roadss reproduce``.

Table 2 (natural frequencies), Tables 3-4 and Figs. 9-12 (ICA estimation), the variant study.

Every scenario follows the paper's Section 5: the full car (the "real" vehicle) drives at 15 m/s
over two independent tracks of one ISO class (rears delayed by the wheelbase); its sensors give
the observation sets of the reduced models; the estimate is compared with the mean wheel inputs
the reduced model stands for. Roads are compared after removing their means (elevation is known
up to a constant only).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from roadss.core.files import save_figure, write_table, write_text
from roadss.core.metrics import compare
from roadss.core.registry import MODEL_NAMES
from roadss.estimate import RoadICA, integrate_twice, whiten
from roadss.io.sensors import observation_set
from roadss.road import reduced_inputs
from roadss.simulation.scenario import DriveSettings, drive, evaluate, scenario_seed
from roadss.vehicle import build_model, modal_analysis
from roadss.workflows.plotting import bode_figure, metric_curves_figure, psd_figure, traces_figure

__all__ = [
    "PAPER_TABLE2_HZ",
    "PAPER_TABLE3_S",
    "PAPER_TABLE4",
    "ReproductionConfig",
    "table2",
    "estimate_scenario",
    "table3",
    "table4",
    "variants_table",
    "rotation_table",
    "noise_study",
    "mass_study",
    "reproduce",
]

#: The paper's Table 2 (natural frequencies in Hz, ascending) per model.
PAPER_TABLE2_HZ = {
    "full": (0.7, 0.95, 1.2, 8.25, 8.3, 9.86, 9.92),
    "quarter": (0.96, 9.8),
    "pitch": (1.01, 1.4, 8.16, 9.83),
    "roll": (0.82, 1.01, 9.84, 9.88),
}

#: The paper's Table 3: estimation time [s] per model for roads A and E.
PAPER_TABLE3_S = {
    ("A", "quarter"): 0.52,
    ("A", "pitch"): 0.7014,
    ("A", "roll"): 0.8019,
    ("E", "quarter"): 0.52,
    ("E", "pitch"): 0.55,
    ("E", "roll"): 0.67,
}

#: The paper's Table 4: (road, model, excitation) -> (MAC, Er, Ef %). Excitation 1 is the front
#: (pitch) or right (roll) road, excitation 2 the rear or left road.
PAPER_TABLE4 = {
    ("A", "quarter", "mean"): (0.65, 0.01, 20.1),
    ("A", "pitch", "front"): (0.62, 0.0116, 23.0),
    ("A", "pitch", "rear"): (0.64, 0.0109, 15.11),
    ("A", "roll", "right"): (0.64, 0.2, 4.5),
    ("A", "roll", "left"): (0.51, 0.15, 34.19),
    ("E", "quarter", "mean"): (0.61, 0.016, 7.1),
    ("E", "pitch", "front"): (0.67, 0.010, 7.8),
    ("E", "pitch", "rear"): (0.62, 0.017, 2.71),
    ("E", "roll", "right"): (0.48, 0.010, 23.5),
    ("E", "roll", "left"): (0.49, 0.132, 29.9),
}

ESTIMATED_MODELS = ("quarter", "pitch", "roll")
_EXCITATION = {
    "road": "mean",
    "road_front": "front",
    "road_rear": "rear",
    "road_left": "left",
    "road_right": "right",
}
_TABLE4_ORDER = [
    ("quarter", "road"),
    ("pitch", "road_front"),
    ("pitch", "road_rear"),
    ("roll", "road_right"),
    ("roll", "road_left"),
]


@dataclass(frozen=True)
class ReproductionConfig:
    """Settings of the reproduction.

    Attributes
    ----------
    n_seeds : int
        Realisations per scenario.
    drive : DriveSettings
        Recording of every drive (:class:`~roadss.simulation.scenario.DriveSettings`; default
        60 s at 200 Hz and 15 m/s after 5 s of settling).
    snr_db : tuple of float
        SNR values of the noise study (Fig. 11) [dB].
    mass_factors : tuple of float
        Sprung-mass factors of the payload study (Fig. 12).
    seed : int
        Base seed (:func:`~roadss.simulation.scenario.scenario_seed`).
    """

    n_seeds: int = 5
    drive: DriveSettings = field(default_factory=DriveSettings)
    snr_db: tuple = (0.9, 2.0, 3.5, 5.0, 7.0, 9.5, 20.0)
    mass_factors: tuple = (1.0, 1.2, 1.4)
    seed: int = 2024

    @classmethod
    def quick(cls) -> "ReproductionConfig":
        """A reduced run: 2 seeds, 30 s records, fewer SNR values.

        Returns
        -------
        ReproductionConfig
            The reduced settings.
        """
        return cls(n_seeds=2, drive=DriveSettings(duration=30.0), snr_db=(0.9, 5.0, 9.5))


def table2() -> list:
    """The paper's Table 2 beside ours: one row per model and mode.

    The paper's frequencies are matched to ours in ascending order.

    Returns
    -------
    list of dict
        Keys ``model``, ``mode`` (F1...), ``label``, ``damped_hz``, ``undamped_hz``,
        ``damping_ratio``, ``paper_hz``, ``rel_diff`` ((damped - paper) / paper).
    """
    rows = []
    for name in MODEL_NAMES:
        modes = modal_analysis(build_model(name))
        paper = PAPER_TABLE2_HZ[name]
        for k in range(len(modes.damped_hz)):
            fd = float(modes.damped_hz[k])
            rows.append(
                {
                    "model": name,
                    "mode": f"F{k + 1}",
                    "label": modes.mode_labels[k],
                    "damped_hz": fd,
                    "undamped_hz": float(modes.undamped_hz[k]),
                    "damping_ratio": float(modes.damping_ratio[k]),
                    "paper_hz": paper[k],
                    "rel_diff": (fd - paper[k]) / paper[k],
                }
            )
    return rows


def estimate_scenario(
    road_class, seed, model, cfg, snr_db=None, mass_factor=1.0, **estimator
) -> list:
    """Estimate the road(s) of one drive with one reduced model by ICA; one row per estimated road.

    Parameters
    ----------
    road_class : str
        ISO class.
    seed : int
        Scenario seed (also the ICA seed).
    model : {"quarter", "pitch", "roll"}
        Reduced model.
    cfg : ReproductionConfig
        Settings.
    snr_db : float, optional
        Sensor noise (every channel), none when omitted.
    mass_factor : float
        Payload factor of the real car (the estimator keeps the nominal model).
    **estimator
        :class:`~roadss.estimate.road_ica.RoadICA` arguments (``variant``, ``resolution``,
        ``method``).

    Returns
    -------
    list of dict
        Keys ``road_class``, ``seed``, ``model``, ``excitation``, the metrics of
        :func:`~roadss.simulation.scenario.evaluate`, ``fit_s``, ``converged`` (False when the
        ICA warned), and ``estimate``, ``truth``, ``time`` (arrays).
    """
    sensors, inputs = drive(road_class, seed, cfg.drive, mass_factor, snr_db)
    result = evaluate(RoadICA(model, random_state=seed, **estimator), sensors, inputs, cfg.drive)
    rows = []
    for j, metrics in enumerate(result.per_road()):
        rows.append(
            {
                "road_class": road_class,
                "seed": seed,
                "model": model,
                "excitation": _EXCITATION[metrics.pop("road")],
                **metrics,
                "fit_s": result.fit_s,
                "converged": result.converged,
                "estimate": result.road[j],
                "truth": result.truth[j],
                "time": result.time,
            }
        )
    return rows


def _stats(rows, key):
    values = np.array([r[key] for r in rows])
    return float(values.mean()), float(values.std(ddof=1)) if values.size > 1 else 0.0


def _runs(cfg, classes, models=ESTIMATED_MODELS, progress=None, **kw):
    out = []
    for c in classes:
        for model in models:
            for k in range(cfg.n_seeds):
                out.extend(estimate_scenario(c, scenario_seed(cfg.seed, c, k), model, cfg, **kw))
                if progress is not None:
                    progress.update(1)
    return out


def table4(rows) -> list:
    """Table 4 (MAC, Er, Ef for roads A and E) from scenario rows, beside the paper's values.

    Parameters
    ----------
    rows : list of dict
        Output of :func:`estimate_scenario` for roads A and E and the three models.

    Returns
    -------
    list of dict
        Keys ``road``, ``model``, ``excitation``, mean and std of ``mac``, ``er``, ``ef``, the
        banded and alternative metrics, ``paper_mac``, ``paper_er``, ``paper_ef``, ``n_seeds``.
    """
    table = []
    for road in ("A", "E"):
        for model, name in _TABLE4_ORDER:
            exc = _EXCITATION[name]
            sel = [
                r
                for r in rows
                if r["road_class"] == road and r["model"] == model and r["excitation"] == exc
            ]
            paper = PAPER_TABLE4[(road, model, exc)]
            row = {"road": road, "model": model, "excitation": exc}
            for key in ("mac", "er", "ef"):
                row[key], row[f"{key}_std"] = _stats(sel, key)
            row["mac_band"], row["mac_band_std"] = _stats(sel, "mac_band")
            row["ef_band"], _ = _stats(sel, "ef_band")
            row["ef_pointwise"], _ = _stats(sel, "ef_pointwise")
            row["ef_level"], _ = _stats(sel, "ef_level")
            row.update(
                {
                    "paper_mac": paper[0],
                    "paper_er": paper[1],
                    "paper_ef": paper[2],
                    "n_seeds": len(sel),
                }
            )
            table.append(row)
    return table


def table3(rows) -> list:
    """Table 3 (estimation time per model, roads A and E) beside the paper's values.

    Parameters
    ----------
    rows : list of dict
        Output of :func:`estimate_scenario`.

    Returns
    -------
    list of dict
        Keys ``road``, ``model``, ``fit_s``, ``fit_s_std``, ``paper_s``, ``n_seeds``.
    """
    table = []
    for road in ("A", "E"):
        for model in ESTIMATED_MODELS:
            sel = {
                (r["seed"], r["model"]): r
                for r in rows
                if r["road_class"] == road and r["model"] == model
            }
            mean, std = _stats(list(sel.values()), "fit_s")
            table.append(
                {
                    "road": road,
                    "model": model,
                    "fit_s": mean,
                    "fit_s_std": std,
                    "paper_s": PAPER_TABLE3_S[(road, model)],
                    "n_seeds": len(sel),
                }
            )
    return table


_VARIANTS = [
    ("paper", "reference"),
    ("paper", "model"),
    ("displacement", "reference"),
    ("displacement", "model"),
    ("displacement", "model-span"),
    ("paper", "model-span"),
]


def variants_table(cfg, progress=None) -> list:
    """Every variant of the estimator (observation variant x resolution x ICA method) on roads A, E.

    Parameters
    ----------
    cfg : ReproductionConfig
        Settings.
    progress : tqdm, optional
        Progress bar to advance per scenario.

    Returns
    -------
    list of dict
        Keys ``variant``, ``resolution``, ``method``, ``model``, ``excitation``, ``mac``,
        ``mac_std``, ``mac_band``, ``mac_band_std``, ``ef``, ``n_runs``.
    """
    table = []
    for variant, resolution in _VARIANTS:
        for method in ("robustica", "fastica"):
            rows = _runs(
                cfg,
                ("A", "E"),
                progress=progress,
                variant=variant,
                resolution=resolution,
                method=method,
            )
            for model, name in _TABLE4_ORDER:
                sel = [
                    r for r in rows if r["model"] == model and r["excitation"] == _EXCITATION[name]
                ]
                row = {
                    "variant": variant,
                    "resolution": resolution,
                    "method": method,
                    "model": model,
                    "excitation": _EXCITATION[name],
                }
                row["mac"], row["mac_std"] = _stats(sel, "mac")
                row["mac_band"], row["mac_band_std"] = _stats(sel, "mac_band")
                row["ef"], _ = _stats(sel, "ef")
                row["n_runs"] = len(sel)
                table.append(row)
    return table


def rotation_table(cfg, n_random: int = 200) -> list:
    """Why ICA alone cannot find a Gaussian road: ICA's best source vs random rotations.

    For the quarter car ("displacement" observations: deflection and body displacement, 2
    channels), compares the MAC of the best of ICA's sources with the MAC of the best of two
    orthogonal directions drawn at random in the whitened space, and with the best direction
    in the span (the least-squares projection of the road on the observations).

    Parameters
    ----------
    cfg : ReproductionConfig
        Settings.
    n_random : int
        Random rotations per drive.

    Returns
    -------
    list of dict
        Per drive: ``ica_best_mac``, the mean and 10/90 % quantiles of the random rotations' best
        MAC, ``span_best_mac`` and the largest source ``source_kurtosis``.
    """
    rng = np.random.default_rng(cfg.seed)
    table = []
    for road in ("A", "E"):
        for k in range(cfg.n_seeds):
            sensors, inputs = drive(road, scenario_seed(cfg.seed, road, k), cfg.drive)
            obs = observation_set(sensors, "quarter")
            X = np.vstack([obs.signals[0], integrate_twice(obs.signals[1], cfg.drive.fs)])
            truth = reduced_inputs(inputs, "quarter")[0]
            truth = truth - truth.mean()
            Z, _ = whiten((X - X.mean(axis=1, keepdims=True)).T)
            ica = RoadICA("quarter", resolution="reference", random_state=k).fit(
                obs, reference=truth[None]
            )
            ica_mac = compare(truth, ica.road_[0])["mac"]
            best_random = []
            for _ in range(n_random):
                q, _ = np.linalg.qr(rng.standard_normal((2, 2)))
                S = (Z @ q).T
                best_random.append(max(compare(truth, s)["mac"] for s in S))
            coef, *_ = np.linalg.lstsq(Z, truth, rcond=None)
            table.append(
                {
                    "road": road,
                    "seed": k,
                    "ica_best_mac": ica_mac,
                    "random_best_mac_mean": float(np.mean(best_random)),
                    "random_best_mac_p10": float(np.percentile(best_random, 10)),
                    "random_best_mac_p90": float(np.percentile(best_random, 90)),
                    "span_best_mac": compare(truth, Z @ coef)["mac"],
                    "source_kurtosis": float(np.max(np.abs(ica.ica_.kurtosis_))),
                }
            )
    return table


def _curves(cfg, key_values, make_rows, progress):
    curves = {}
    for road in ("A", "E"):
        for value in key_values:
            rows = []
            for k in range(cfg.n_seeds):
                for model in ESTIMATED_MODELS:
                    rows.extend(make_rows(road, scenario_seed(cfg.seed, road, k), model, value))
                    if progress is not None:
                        progress.update(1)
            for model, name in _TABLE4_ORDER:
                sel = [
                    r for r in rows if r["model"] == model and r["excitation"] == _EXCITATION[name]
                ]
                curves.setdefault((road, model, _EXCITATION[name]), []).append(
                    _stats(sel, "mac_band") + _stats(sel, "mac")
                )
    return curves


def noise_study(cfg, progress=None) -> dict:
    """MAC against sensor SNR (Fig. 11).

    Parameters
    ----------
    cfg : ReproductionConfig
        Settings.
    progress : tqdm, optional
        Progress bar.

    Returns
    -------
    dict
        ``{(road, model, excitation): [(mean_band, std_band, mean, std) per SNR]}``.
    """
    return _curves(
        cfg, cfg.snr_db, lambda c, s, m, snr: estimate_scenario(c, s, m, cfg, snr_db=snr), progress
    )


def mass_study(cfg, progress=None) -> dict:
    """MAC against the real car's sprung-mass factor (Fig. 12), same layout as :func:`noise_study`.

    Parameters
    ----------
    cfg : ReproductionConfig
        Settings.
    progress : tqdm, optional
        Progress bar.

    Returns
    -------
    dict
        ``{(road, model, excitation): [(mean_band, std_band, mean, std) per mass factor]}``.
    """
    return _curves(
        cfg,
        cfg.mass_factors,
        lambda c, s, m, f: estimate_scenario(c, s, m, cfg, mass_factor=f),
        progress,
    )


def _strip(rows):
    return [{k: v for k, v in r.items() if not isinstance(v, np.ndarray)} for r in rows]


def reproduce(out, quick: bool = False, progress: bool = True) -> list:
    """Write the reproduction's tables (CSV + Markdown) and figures (PNG) into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created if missing).
    quick : bool
        Reduced version (:meth:`ReproductionConfig.quick`).
    progress : bool
        Show a progress bar.

    Returns
    -------
    list of Path
        The files written.
    """
    cfg = ReproductionConfig.quick() if quick else ReproductionConfig()
    out = Path(out)
    t_start = time.perf_counter()
    n_models = len(ESTIMATED_MODELS)
    per_seed = 2 + len(_VARIANTS) * 2 * 2 + 2 * len(cfg.snr_db) + 2 * len(cfg.mass_factors)
    total = n_models * (cfg.n_seeds * per_seed + 3)
    bar = tqdm(total=total, desc="reproduce", unit="fit", disable=not progress)
    written = list(write_table(table2(), out / "table2.csv"))
    written.append(
        save_figure(bode_figure([build_model(m) for m in MODEL_NAMES]), out / "fig08_bode.png")
    )

    rows_ae = _runs(cfg, ("A", "E"), progress=bar)
    written += write_table(table3(rows_ae), out / "table3.csv")
    written += write_table(table4(rows_ae), out / "table4.csv")
    written += write_table(_strip(rows_ae), out / "runs_table4.csv", markdown=False)
    written.append(
        save_figure(
            traces_figure(
                [r for r in rows_ae if r["seed"] == scenario_seed(cfg.seed, r["road_class"], 0)]
            ),
            out / "fig09_traces.png",
        )
    )

    rows_psd = [r for r in rows_ae if r["seed"] == scenario_seed(cfg.seed, r["road_class"], 0)]
    for c in "BCD":
        rows_psd += _runs(replace(cfg, n_seeds=1), (c,), progress=bar)
    written.append(save_figure(psd_figure(rows_psd, cfg.drive.fs), out / "fig10_psd.png"))

    written += write_table(variants_table(cfg, progress=bar), out / "variants.csv")
    written += write_table(rotation_table(cfg), out / "rotation.csv")

    noise = noise_study(cfg, progress=bar)
    written.append(
        save_figure(
            metric_curves_figure(noise, cfg.snr_db, "sensor SNR [dB]", "Fig. 11: sensor noise"),
            out / "fig11_noise.png",
        )
    )
    written += write_table(_curve_rows(noise, cfg.snr_db, "snr_db"), out / "noise.csv")
    mass = mass_study(cfg, progress=bar)
    written.append(
        save_figure(
            metric_curves_figure(
                mass, cfg.mass_factors, "sprung-mass factor of the real car", "Fig. 12: payload"
            ),
            out / "fig12_mass.png",
        )
    )
    written += write_table(_curve_rows(mass, cfg.mass_factors, "mass_factor"), out / "mass.csv")
    bar.close()
    elapsed = time.perf_counter() - t_start

    written.append(write_text(out / "README.md", _summary(cfg, quick, elapsed)))
    return written


def _curve_rows(curves, values, key):
    rows = []
    for (road, model, exc), points in curves.items():
        for v, (mb, sb, m, s) in zip(values, points):
            rows.append(
                {
                    "road": road,
                    "model": model,
                    "excitation": exc,
                    key: v,
                    "mac_band": mb,
                    "mac_band_std": sb,
                    "mac": m,
                    "mac_std": s,
                }
            )
    return rows


def _summary(cfg, quick, elapsed):
    d = cfg.drive
    return (
        f"# Reproduction ({'quick' if quick else 'full'} run)\n\n"
        f"{cfg.n_seeds} seeded realisations per scenario, {d.duration:g} s records at {d.fs:g} Hz "
        f"after {d.settle:g} s of settling, {d.speed:g} m/s, ISO 8608 classes (ISO Gd(n0) "
        "values).\n"
        "Estimator: RoadICA default (displacement observations, RobustICA, model-span "
        "resolution).\n"
        f"Banded metrics: road wavelengths {d.band_m[0]:g}-{d.band_m[1]:g} m.\n\n"
        f"Run time: {elapsed:.1f} s.\n\n"
        "Files: table2 (natural frequencies), table3 (estimation time), table4 (MAC, Er, "
        "Ef; mean and std over "
        "seeds, with the paper's values), variants (every estimator variant), rotation (ICA "
        "vs random rotations), "
        "noise and mass (Figs. 11-12 data), runs_table4 (every run), fig08-fig12.\n"
    )
