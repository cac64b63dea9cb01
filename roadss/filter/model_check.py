"""Whether the model explains the data: the filter's innovations against their model.

Under the model the steady-state filter's innovations are white with covariance ``S``: each
channel's innovation, divided by its standard deviation, has a flat spectrum of unit power. A
car that the model describes wrongly (wrong masses or springs, friction, an accelerometer off
the centre of gravity, a lag) leaves structure in them: power above that level in the bands
where the model's errors lie. The check compares each channel's Welch spectrum of normalised
innovations, averaged over octave bands, with 1; a band whose power exceeds the model's by more
than both the channel's tolerance and the estimate's own scatter is reported by channel and
band.

The tolerances leave room for what the model approximates on purpose: the road prior treats the
four wheel roads as independent while the rear wheels follow the front ones, which leaves the
body channels' innovations far from white on cars the model describes exactly; the deflections
stay close to white. Thresholds and what they catch are measured in :doc:`/own_vehicle`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = [
    "BODY_TOLERANCE",
    "SEGMENT",
    "SIGMAS",
    "TOLERANCE",
    "ModelCheck",
    "check_innovations",
    "octave_bands",
]

#: Relative excess of innovation power over the model's that a band of a suspension deflection
#: may show before it is reported.
TOLERANCE = 1.5

#: The same for the body channels (accelerations, rates): the independent-wheel road prior
#: leaves their innovations far from white on correct cars.
BODY_TOLERANCE = 3.0

#: Standard deviations of the band power's estimate above the limit: a short record's scatter
#: alone never reports a band.
SIGMAS = 5.0

#: Welch segment [s]: 0.25 Hz resolution, enough for the body modes' octave (0.5-1 Hz).
SEGMENT = 4.0


def _excess(ratio: float, band: str) -> str:
    """A band's power ratio in words: a percentage when small, a factor when large."""
    if ratio >= 3.0:
        return f"{ratio:.0f} times the power the model allows at {band} Hz"
    return f"{100 * (ratio - 1):.0f} % more power at {band} Hz than the model allows"


def octave_bands(fs: float, low: float = 0.5) -> tuple:
    """Octave bands [Hz] from ``low`` up to 80 % of the Nyquist frequency.

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    low : float
        Lower edge of the first band [Hz] (below it, offsets and drifts dominate).

    Returns
    -------
    tuple of (float, float)
        The bands' edges.
    """
    top, bands, lo = 0.4 * fs, [], low
    while 2 * lo <= top:
        bands.append((lo, 2 * lo))
        lo *= 2
    return tuple(bands)


@dataclass(frozen=True)
class ModelCheck:
    """What :func:`check_innovations` found.

    Attributes
    ----------
    names : tuple of str
        The channels.
    bands : tuple of (float, float)
        Octave bands [Hz].
    power_ratio : ndarray, shape (n_channels, n_bands)
        Innovation power over the model's, per channel and band (1 where the model holds).
    limit : ndarray, shape (n_channels, n_bands)
        The ratio above which a band is reported.
    """

    names: tuple
    bands: tuple
    power_ratio: np.ndarray
    limit: np.ndarray

    @property
    def findings(self) -> tuple:
        """One line per channel whose innovations exceed the limit, naming its bands."""
        lines = []
        for name, ratios, limit in zip(self.names, self.power_ratio, self.limit):
            over = ratios > limit
            if not over.any():
                continue
            k = np.flatnonzero(over)
            # contiguous bands as one range, the largest excess in it
            runs = np.split(k, np.flatnonzero(np.diff(k) > 1) + 1)
            parts = [
                _excess(ratios[r].max(), f"{self.bands[r[0]][0]:g}-{self.bands[r[-1]][1]:g}")
                for r in runs
            ]
            lines.append(f"{name}: {', '.join(parts)}")
        return tuple(lines)

    @property
    def deviance(self) -> float:
        """How far the innovations are from their model, as one number (0 where it holds).

        The mean over channels and bands of r - ln r - 1 for each power ratio r:
        r - ln r - 1 is the Whittle deviance of a band's variance measured at r times the
        model's: it weighs power the model lacks (r > 1) and power it expects but does not
        find (r < 1) as a likelihood does. Every band and channel weighs alike, so that the
        few low bands where a car's body modes lie count as much as the many bins above.
        """
        r = np.maximum(self.power_ratio, 1e-12)
        return float(np.mean(r - np.log(r) - 1.0))

    @property
    def passed(self) -> bool:
        """Whether no channel exceeds the limit in any band."""
        return not bool(np.any(self.power_ratio > self.limit))

    def to_dict(self) -> dict:
        """The check as JSON-ready data.

        Returns
        -------
        dict
            ``passed``, ``findings``, ``bands_hz`` and, per channel, its power ratio per band.
        """
        return {
            "passed": self.passed,
            "findings": list(self.findings),
            "bands_hz": [list(b) for b in self.bands],
            "power_ratio": {
                n: [round(float(v), 3) for v in r] for n, r in zip(self.names, self.power_ratio)
            },
            "limit": {n: [round(float(v), 3) for v in r] for n, r in zip(self.names, self.limit)},
        }


def check_innovations(
    innovations, S, fs: float, names, tolerance=None, segment: float = SEGMENT
) -> ModelCheck:
    """Test a filter's innovations against their model: white, of covariance ``S``.

    Parameters
    ----------
    innovations : array_like, shape (n_channels, n_time)
        The innovations, after the filter's start has settled.
    S : array_like, shape (n_channels, n_channels)
        Their covariance under the model.
    fs : float
        Sample rate [Hz].
    names : sequence of str
        The channels' names.
    tolerance : float, optional
        Relative excess of power allowed in a band, every channel (default :data:`TOLERANCE`
        for the deflections, :data:`BODY_TOLERANCE` for the others).
    segment : float
        Welch segment [s].

    Returns
    -------
    ModelCheck
        Power ratios per channel and octave band, and the bands over the limit.
    """
    e = np.asarray(innovations, dtype=float)
    u = e / np.sqrt(np.diag(np.asarray(S, dtype=float)))[:, None]
    nperseg = min(int(round(segment * fs)), e.shape[1])
    f, P = signal.welch(u, fs, nperseg=nperseg, axis=1, detrend="constant")
    ratio_bins = P * fs / 2  # a one-sided density of unit-variance white noise is 2 / fs
    bands = octave_bands(fs, low=max(0.5, 2 * f[1]))
    ratio = np.empty((e.shape[0], len(bands)))
    if tolerance is None:
        tolerance = [TOLERANCE if n.startswith("defl") else BODY_TOLERANCE for n in names]
    tolerance = np.broadcast_to(np.asarray(tolerance, dtype=float), (len(names),))
    limit = np.empty((e.shape[0], len(bands)))
    independent = e.shape[1] / nperseg  # segments without overlap: a conservative count
    for j, (lo, hi) in enumerate(bands):
        inside = (f >= lo) & (f < hi)
        ratio[:, j] = ratio_bins[:, inside].mean(axis=1)
        # the band mean of chi-squared bins with 2 degrees of freedom per segment and bin
        sd = np.sqrt(1.0 / (independent * inside.sum()))
        limit[:, j] = 1.0 + np.maximum(tolerance, SIGMAS * sd)
    return ModelCheck(tuple(names), bands, ratio, limit)
