"""ISO 8608 road classes, PSDs, random profile generators and class identification.

Displacement PSD in spatial frequency n [cycles/m]: Gd(n) = Gd(n0) (n/n0)^-w with n0 = 0.1
cycles/m and waviness w = 2. ``Gd`` values are in m^3 (m^2 per cycle/m), one-sided.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy import signal

from roadss.core.files import write_text
from roadss.core.metrics import psd
from roadss.core.registry import CLASS_CONVENTIONS, GENERATORS, ROAD_AMPLITUDES, ROAD_CLASSES
from roadss.core.validation import check_choice, check_positive, check_signal
from roadss.road.distance import to_uniform_distance
from roadss.road.files import read_profile

__all__ = [
    "N0",
    "ISO_BAND",
    "ESTIMATE_BAND",
    "ROAD_CLASSES",
    "class_gd_n0",
    "class_bounds",
    "iso_psd",
    "RoadProfile",
    "shaping_filter",
    "generate_shaping",
    "generate_spectral",
    "generate_road",
    "road_psd",
    "ClassFit",
    "classify_road",
    "classify_roads",
    "class_from_gd",
    "fit_band_edges",
]

N0 = 0.1  #: reference spatial frequency [cycles/m]
ISO_BAND = (0.011, 2.83)  #: spatial-frequency band of the ISO class fit [cycles/m]
#: Band of the class fit on estimated roads [cycles/m]: wavelengths 1-50 m, where a car's
#: responses carry the road.
ESTIMATE_BAND = (0.02, 1.0)

_ISO_GD_N0 = {c: 16e-6 * 4.0**i for i, c in enumerate(ROAD_CLASSES)}  # A 16e-6 ... H 262144e-6 m^3
_PAPER_GD_N0 = {c: 4e-6 * 4.0**i for i, c in enumerate("ABCDE")}  # the paper's Table 1
_CONVENTIONS = dict(zip(CLASS_CONVENTIONS, (_ISO_GD_N0, _PAPER_GD_N0)))


def _table(convention: str) -> dict:
    return _CONVENTIONS[check_choice("convention", convention, _CONVENTIONS)]


def class_gd_n0(road_class: str, convention: str = "iso") -> float:
    """Geometric-mean Gd(n0) [m^3] of a road class.

    Parameters
    ----------
    road_class : str
        ``"A"`` ... ``"H"`` (``"A"`` ... ``"E"`` for the paper's convention).
    convention : {"iso", "paper"}
        ``"iso"``: ISO 8608 (A = 16e-6 m^3). ``"paper"``: the paper's Table 1 (A = 4e-6 m^3), a
        quarter of the ISO values.

    Returns
    -------
    float
        Gd(n0) [m^3].
    """
    table = _table(convention)
    return table[check_choice("road_class", road_class, table)]


def class_bounds(road_class: str, convention: str = "iso") -> tuple:
    """Lower and upper Gd(n0) bounds [m^3] of a class: geometric means with its neighbours.

    Parameters
    ----------
    road_class : str
        Class letter.
    convention : {"iso", "paper"}
        Value table (see :func:`class_gd_n0`).

    Returns
    -------
    (float, float)
        Lower and upper bound [m^3]; 0 and inf at the ends of the table.
    """
    gd = class_gd_n0(road_class, convention)
    classes = list(_table(convention))
    lower = 0.0 if road_class == classes[0] else gd / 2.0
    upper = np.inf if road_class == classes[-1] else gd * 2.0
    return lower, upper


def class_from_gd(gd_n0: float, convention: str = "iso") -> str:
    """The class whose bounds contain ``gd_n0`` [m^3].

    Parameters
    ----------
    gd_n0 : float
        Displacement PSD at n0 [m^3], > 0.
    convention : {"iso", "paper"}
        Value table.

    Returns
    -------
    str
        The class letter.
    """
    check_positive("gd_n0", gd_n0)
    for c in _table(convention):
        lo, hi = class_bounds(c, convention)
        if lo <= gd_n0 < hi:
            return c
    raise AssertionError("class bounds cover (0, inf)")


def iso_psd(n, gd_n0: float, waviness: float = 2.0) -> np.ndarray:
    """ISO 8608 displacement PSD Gd(n) = gd_n0 (n/n0)^-waviness [m^3].

    Parameters
    ----------
    n : array_like
        Spatial frequencies [cycles/m], > 0.
    gd_n0 : float
        PSD at n0 = 0.1 cycles/m [m^3].
    waviness : float
        Slope w (2 in ISO 8608).

    Returns
    -------
    ndarray, same shape as ``n``
        Gd(n) [m^3].
    """
    n = np.asarray(n, dtype=float)
    return gd_n0 * (n / N0) ** (-waviness)


@dataclass(frozen=True)
class RoadProfile:
    """A longitudinal road profile on a uniform distance grid.

    Attributes
    ----------
    distance : ndarray, shape (n,)
        Distance [m] from 0 with step ``dx``.
    elevation : ndarray, shape (n,)
        Elevation [m].
    """

    distance: np.ndarray
    elevation: np.ndarray

    @property
    def dx(self) -> float:
        """Sample spacing [m]."""
        return float(self.distance[1] - self.distance[0])

    @classmethod
    def from_csv(cls, path, column: str = None, resample: bool = False) -> "RoadProfile":
        """Read one track of a profile file as a uniform profile, distance from 0.

        The file is read by :func:`roadss.road.files.read_profile` (CSV, text columns, ERD).

        Parameters
        ----------
        path : str or Path
            Profile file (CSV, text columns or ERD), elevations in m.
        column : str, optional
            Elevation column, e.g. ``road_fl`` of an estimate's ``profile.csv``; default the
            first.
        resample : bool
            Accept a strictly increasing but non-uniform distance (an estimate at varying
            speed) and interpolate linearly onto a uniform grid of the mean step.

        Returns
        -------
        RoadProfile
            The track on a uniform grid.
        """
        data = read_profile(path)
        x, z = data.distance, data.track(column)
        if not data.uniform:
            if not resample:
                raise ValueError(
                    f"distance in {str(path)!r} must increase with a uniform step "
                    "(resample=True / --resample interpolates a non-uniform one)"
                )
            x, z = to_uniform_distance(x, z)
        return cls(x - x[0], z)

    def to_csv(self, path) -> None:
        """Write columns ``distance,elevation`` (m) to ``path`` atomically.

        Parameters
        ----------
        path : str or Path
            Output CSV.
        """
        lines = ["distance,elevation"] + [
            f"{x:.6f},{z:.9e}" for x, z in zip(self.distance, self.elevation)
        ]
        write_text(path, "\n".join(lines) + "\n")


def _grid(length: float, dx: float) -> np.ndarray:
    check_positive("length", length)
    check_positive("dx", dx)
    n = int(round(length / dx)) + 1
    if n < 16:
        raise ValueError(
            f"length/dx must give at least 16 samples, got {n} (length={length}, dx={dx})"
        )
    return np.arange(n) * dx


def shaping_filter(
    gd_n0: float, speed: float, n_low: float = 0.011, form: str = "iso"
) -> control.StateSpace:
    """First-order road shaping filter (the paper's Eq. 10) as a python-control system.

    ``form="iso"``: y' = -2 pi n_low v y + 2 pi n0 sqrt(gd_n0 v) w, whose PSD is
    gd_n0 n0^2 / (n^2 + n_low^2) in spatial frequency: ISO 8608 with w = 2 above n_low.
    ``form="paper"``: the paper's literal y' = -0.2 pi v y + sqrt(gd_n0 v) w, whose PSD is
    gd_n0 / (4 pi^2 (n^2 + 0.1^2)): 1/(2 pi n0)^2 = 2.53 times the ISO level for the same gd_n0,
    and flat below 0.1 cycles/m.
    In both, w (input ``noise``) is white with a one-sided PSD of 1 (E[w(t) w(s)] = delta(t-s)/2):
    sampled at dt, w_k ~ N(0, 1/(2 dt)).

    Parameters
    ----------
    gd_n0 : float
        Road level [m^3] (the paper's Sg).
    speed : float
        Vehicle speed v [m/s]; ``speed=1`` makes time equal to distance (spatial filter).
    n_low : float
        Low cut-off [cycles/m] of the ISO form (ignored by the paper's form).
    form : {"iso", "paper"}
        Which filter.

    Returns
    -------
    control.StateSpace
        One state, input ``noise``, output ``road`` [m].
    """
    check_positive("gd_n0", gd_n0)
    check_positive("speed", speed)
    check_positive("n_low", n_low)
    if check_choice("form", form, ("iso", "paper")) == "iso":
        a, b = -2 * np.pi * n_low * speed, 2 * np.pi * N0 * np.sqrt(gd_n0 * speed)
    else:
        a, b = -0.2 * np.pi * speed, np.sqrt(gd_n0 * speed)
    return control.ss(
        [[a]],
        [[b]],
        [[1.0]],
        [[0.0]],
        inputs=["noise"],
        outputs=["road"],
        states=["road"],
        name=f"road_filter_{form}",
    )


def generate_shaping(
    gd_n0: float,
    length: float,
    dx: float,
    random_state=None,
    n_low: float = 0.011,
    form: str = "iso",
) -> RoadProfile:
    """Random profile from the shaping filter, sampled exactly (stationary start, no transient).

    The samples are those of the continuous process, so their PSD aliases near the Nyquist
    frequency 1/(2 dx) (about 1.4x the continuous PSD at n = 0.2/dx): sample at dx <= 1/(4 n)
    for content that must be right up to n. Spectral synthesis has no such limit.

    The filter is evaluated in the spatial domain (speed 1 m/s, so time = distance); its
    Ornstein-Uhlenbeck process is sampled exactly: y_{k+1} = a y_k + e_k, a = exp(A dx),
    ``var(e_k) = B^2 (1 - a^2) / (4 abs(A))`` for the one-sided unit-PSD noise of
    :func:`shaping_filter`.

    Parameters
    ----------
    gd_n0 : float
        Road level [m^3].
    length : float
        Profile length [m].
    dx : float
        Sample spacing [m].
    random_state : int, numpy.random.Generator or None
        Randomness.
    n_low : float
        Low cut-off [cycles/m] (ISO form).
    form : {"iso", "paper"}
        Filter form, see :func:`shaping_filter`.

    Returns
    -------
    RoadProfile
        The profile.
    """
    x = _grid(length, dx)
    sys = shaping_filter(gd_n0, 1.0, n_low=n_low, form=form)
    A, B = float(sys.A[0, 0]), float(sys.B[0, 0])
    a = np.exp(A * dx)
    stationary_var = B**2 / (4 * abs(A))  # (B^2/2) / (2|A|): one-sided unit PSD = intensity 1/2
    rng = np.random.default_rng(random_state)
    e = rng.standard_normal(x.size) * np.sqrt(stationary_var * (1 - a * a))
    e[0] = rng.standard_normal() * np.sqrt(stationary_var)
    y = signal.lfilter([1.0], [1.0, -a], e)
    return RoadProfile(x, y)


def generate_spectral(
    gd_n0: float,
    length: float,
    dx: float,
    random_state=None,
    band=(0.011, None),
    waviness: float = 2.0,
    amplitudes: str = "fixed",
) -> RoadProfile:
    """Random profile by spectral synthesis: harmonics of ISO level with random phases.

    Each FFT bin n_k = k / (N dx) inside ``band`` gets a uniform random phase (inverse real
    FFT) and an amplitude of mean square 2 Gd(n_k) dn, so the profile's PSD is Gd inside the
    band. ``amplitudes="fixed"`` gives every bin exactly that amplitude: each realisation's PSD
    is Gd and every realisation of a class has the same rms. ``"random"`` draws each amplitude
    by a Rayleigh law of that mean square: a realisation of the Gaussian process whose PSD is
    Gd, whose rms varies from one realisation to the next (what a Monte Carlo study needs).

    Parameters
    ----------
    gd_n0 : float
        Road level [m^3].
    length : float
        Profile length [m].
    dx : float
        Sample spacing [m].
    random_state : int, numpy.random.Generator or None
        Randomness.
    band : (float, float or None)
        Spatial-frequency band [cycles/m]; ``None`` as upper bound means the Nyquist 1/(2 dx).
    waviness : float
        PSD slope w.
    amplitudes : {"fixed", "random"}
        Deterministic amplitudes, or Rayleigh-distributed ones (a Gaussian process). The phases
        are the same for one ``random_state`` either way.

    Returns
    -------
    RoadProfile
        The profile.
    """
    check_positive("gd_n0", gd_n0)
    check_choice("amplitudes", amplitudes, ROAD_AMPLITUDES)
    x = _grid(length, dx)
    n_lo, n_hi = band
    n_hi = 0.5 / dx if n_hi is None else n_hi
    check_positive("band[0]", n_lo)
    if not n_hi > n_lo:
        raise ValueError(f"band must be (low, high) with high > low, got {band!r}")
    N = x.size
    n = np.fft.rfftfreq(N, dx)
    dn = 1.0 / (N * dx)
    inside = (n >= n_lo) & (n <= n_hi) & (n > 0) & (n < 0.5 / dx)
    amp = np.zeros(n.size)
    amp[inside] = np.sqrt(2.0 * iso_psd(n[inside], gd_n0, waviness) * dn)
    rng = np.random.default_rng(random_state)
    phase = rng.uniform(0.0, 2 * np.pi, n.size)
    if amplitudes == "random":  # Rayleigh: R^2 is exponential with mean amp^2
        amp = amp * np.sqrt(rng.exponential(1.0, n.size))
    spectrum = 0.5 * N * amp * np.exp(1j * phase)
    return RoadProfile(x, np.fft.irfft(spectrum, n=N))


def generate_road(
    road_class: str,
    length: float,
    dx: float,
    random_state=None,
    method: str = "spectral",
    convention: str = "iso",
    amplitudes: str = "fixed",
) -> RoadProfile:
    """Random profile of an ISO 8608 class.

    Parameters
    ----------
    road_class : str
        Class letter.
    length : float
        Profile length [m].
    dx : float
        Sample spacing [m].
    random_state : int, numpy.random.Generator or None
        Randomness.
    method : {"spectral", "shaping", "shaping-paper"}
        Spectral synthesis, the ISO-consistent shaping filter, or the paper's literal Eq. 10.
    convention : {"iso", "paper"}
        Class value table (see :func:`class_gd_n0`).
    amplitudes : {"fixed", "random"}
        Spectral synthesis: fixed or Rayleigh amplitudes (see :func:`generate_spectral`). The
        shaping filters always give a Gaussian process realisation.

    Returns
    -------
    RoadProfile
        The profile.
    """
    gd = class_gd_n0(road_class, convention)
    check_choice("amplitudes", amplitudes, ROAD_AMPLITUDES)
    if check_choice("method", method, GENERATORS) == "spectral":
        return generate_spectral(gd, length, dx, random_state, amplitudes=amplitudes)
    return generate_shaping(
        gd, length, dx, random_state, form="paper" if method == "shaping-paper" else "iso"
    )


def road_psd(elevation, dx: float, segment_length: float = 100.0):
    """Welch PSD of a profile in spatial frequency, leakage-free for steep (n^-2) spectra.

    The Welch estimate is taken of the slope (first difference, nearly white for an ISO road)
    and divided by the difference operator's gain (2 sin(pi n dx) / dx)^2: a direct Welch
    estimate of the elevation would leak the long wavelengths' power through the window's
    side lobes into the short ones.

    Parameters
    ----------
    elevation : array_like, shape (n,) or (n_profiles, n)
        Profile(s) [m].
    dx : float
        Sample spacing [m].
    segment_length : float
        Welch segment length [m] (resolution 1/segment_length cycles/m); shortened to the
        profile's length if needed.

    Returns
    -------
    n : ndarray
        Spatial frequencies [cycles/m], from the first non-zero bin.
    gd : ndarray, shape (n_freq,) or (n_profiles, n_freq)
        One-sided displacement PSD [m^3].
    """
    z = check_signal("elevation", elevation, min_length=16)
    if z.ndim > 2:
        raise ValueError(f"elevation must be 1-D or 2-D, got shape {z.shape}")
    check_positive("dx", dx)
    check_positive("segment_length", segment_length)
    slope = np.diff(z, axis=-1) / dx
    nperseg = int(min(slope.shape[-1], max(16, round(segment_length / dx))))
    n, g_slope = psd(slope, 1.0 / dx, nperseg=nperseg)
    gain = (2.0 * np.sin(np.pi * n[1:] * dx) / dx) ** 2
    return n[1:], g_slope[..., 1:] / gain


@dataclass(frozen=True)
class ClassFit:
    """Result of :func:`classify_road`.

    Attributes
    ----------
    road_class : str
        ISO 8608 class letter.
    gd_n0 : float
        Fitted Gd(n0) [m^3], waviness fixed at 2.
    waviness : float
        Slope of a free fit, for information.
    band : (float, float)
        Spatial-frequency band actually used [cycles/m].
    """

    road_class: str
    gd_n0: float
    waviness: float
    band: tuple

    def to_dict(self) -> dict:
        """JSON-ready dict with keys ``road_class``, ``gd_n0``, ``waviness``.

        Returns
        -------
        dict
            Keys ``road_class``, ``gd_n0``, ``waviness``.
        """
        return {"road_class": self.road_class, "gd_n0": self.gd_n0, "waviness": self.waviness}


def classify_roads(roads, dx: float, band=ESTIMATE_BAND, convention: str = "iso") -> ClassFit:
    """One class for several estimated roads: geometric mean of their fitted Gd(n0).

    The default band (wavelengths 1-50 m) is where a car's responses carry the road; the ISO
    band's ends would read an estimator's prior or its drift control.

    Parameters
    ----------
    roads : array_like, shape (n_roads, n) or (n,)
        Profiles [m], uniformly sampled.
    dx : float
        Sample spacing [m] (speed / sample rate for a time record).
    band : (float, float)
        Fit band [cycles/m].
    convention : {"iso", "paper"}
        Class value table.

    Returns
    -------
    ClassFit
        The class of the geometric-mean level; ``waviness`` the mean of the roads'.
    """
    rows = check_signal("roads", roads, ndim=2, min_length=64)
    rows = rows - rows.mean(axis=1, keepdims=True)
    n, g = road_psd(rows, dx, segment_length=_class_segment(rows.shape[1], dx, band))
    fits = _fit_class(n, g, dx, band, convention)
    gd = float(np.exp(np.mean([np.log(f.gd_n0) for f in fits])))
    return ClassFit(
        class_from_gd(gd, convention), gd, float(np.mean([f.waviness for f in fits])), fits[0].band
    )


def classify_road(elevation, dx: float, band=ISO_BAND, convention: str = "iso") -> ClassFit:
    """ISO 8608 class of a profile: least-squares fit of log Gd in third-octave bands.

    The Welch PSD is averaged in third-octave bands inside ``band``, then log Gd(n0) is fitted
    with w = 2 (the class) and, separately, log Gd(n0) and w together (the reported waviness).

    Parameters
    ----------
    elevation : array_like, shape (n,)
        Profile [m], uniformly sampled.
    dx : float
        Sample spacing [m].
    band : (float, float)
        Fit band [cycles/m], default ISO 0.011-2.83; clipped to what the record resolves.
    convention : {"iso", "paper"}
        Class value table.

    Returns
    -------
    ClassFit
        Class, Gd(n0), waviness and the band used.

    Examples
    --------
    >>> profile = generate_road("D", 2000.0, 0.05, random_state=1)
    >>> classify_road(profile.elevation, profile.dx).road_class
    'D'
    """
    z = check_signal("elevation", elevation, ndim=1, min_length=64)
    check_positive("dx", dx)
    n, g = road_psd(z, dx, segment_length=_class_segment(z.size, dx, band))
    return _fit_class(n, g, dx, band, convention)[0]


def _classify_each(rows, dx: float, band=ISO_BAND, convention: str = "iso") -> list:
    """:func:`classify_road` of every row of ``rows`` (n_rows, n), with one transform for all.

    Each row's fit has the bits of :func:`classify_road` on that row alone: the rows share the
    transform (:func:`road_psd` on all rows at once gives each row's PSD bit for bit) and the
    band masks, and each row's levels are reduced as a lone row's. Raises ``ValueError`` as
    soon as one row would: the caller then classifies the rows one by one, to learn which.
    """
    z = check_signal("elevation", rows, ndim=2, min_length=64)
    check_positive("dx", dx)
    n, g = road_psd(z, dx, segment_length=_class_segment(z.shape[1], dx, band))
    return _fit_class(n, g, dx, band, convention, each=True)


def _class_segment(n_samples: int, dx: float, band) -> float:
    """Welch segment length [m] of a class fit: resolves the lowest band with a few bins."""
    return min(n_samples * dx, 2.0 / band[0])


def _fit_class(n, g, dx: float, band, convention: str, each: bool = False) -> list:
    """The class fits of :func:`classify_road` on PSDs g(n), shape (n_freq,) or (n_rows,
    n_freq): one ClassFit per row.

    With ``each``, every row is fitted as a lone row is (:func:`_classify_each`): the band
    levels of all rows at once, each row reduced as a lone row's, then each row's fit; the
    rows' levels taken together would be reduced in another order and differ from
    :func:`classify_road`'s in the last bits.
    """
    g = np.atleast_2d(g)
    lo, hi = max(band[0], 2 * n[0]), min(band[1], 0.4 / dx)
    if not hi > lo:
        raise ValueError(
            f"elevation is too short or too coarse for the band {band}: resolves "
            f"{lo:.3g}-{hi:.3g} cycles/m"
        )
    edges = fit_band_edges(lo, hi)
    centres, bands = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (n >= a) & (n < b)
        if sel.any():
            centres.append(np.sqrt(a * b))
            bands.append(sel)
    if each:
        # n increases, so each band is a run of bins: a view of the rows, which numpy sums row
        # by row as it sums a lone row (indexed by a mask, the rows come out column-major and
        # are summed column by column, in another order)
        runs = [np.flatnonzero(sel)[[0, -1]] for sel in bands]
        levels = np.array([g[:, i : j + 1].mean(axis=1) for i, j in runs])  # (n_bands, n_rows)
        return [
            fit
            for r in range(g.shape[0])
            for fit in _fit_levels(centres, levels[:, r : r + 1], lo, hi, convention)
        ]
    return _fit_levels(centres, [g[:, sel].mean(axis=1) for sel in bands], lo, hi, convention)


def fit_band_edges(lo: float, hi: float) -> np.ndarray:
    """Edges [cycles/m] of the third-octave bands in which the class fit averages the PSD.

    From ``lo`` up to at most ``hi``; the fit's band centres are their geometric means.

    Parameters
    ----------
    lo, hi : float
        The fit's band [cycles/m] (``ClassFit.band``), 0 < lo < hi.

    Returns
    -------
    ndarray, shape (n_bands + 1,)
        lo 2^(k / 3), k = 0, 1, ...
    """
    return lo * 2.0 ** (np.arange(0, np.log2(hi / lo) * 3 + 1) / 3.0)


def _fit_levels(centres, levels, lo, hi, convention: str) -> list:
    """The fits of :func:`_fit_class` from the band levels, (n_bands, n_rows) or a list of
    n_bands arrays of shape (n_rows,)."""
    if len(centres) < 2 or np.any(np.array(levels) <= 0):
        raise ValueError("elevation has no usable spectrum in the fit band (constant profile?)")
    u, v = np.log10(np.array(centres) / N0), np.log10(np.array(levels).T)  # v: (n_rows, n_bands)
    log_gd = np.mean(v + 2.0 * u, axis=1)
    # the least-squares line of v on u, per row
    du = u - u.mean()
    slope = (v - v.mean(axis=1, keepdims=True)) @ du / (du @ du)
    gds = 10.0**log_gd
    return [
        ClassFit(class_from_gd(gd, convention), float(gd), float(-w), (float(lo), float(hi)))
        for gd, w in zip(gds, slope)
    ]
