"""IRI bands: the rating a road agency gives a segment by its IRI, and the units it reads them in.

The default bands are the US federal rating of pavement ride quality (FHWA, the HPMS field
manual and 23 CFR 490.313, whose "good" and "poor" thresholds are 95 and 170 in/mi): good below
1.50 m/km, fair from 1.50 to 2.68 m/km, poor above 2.68 m/km (95 in/mi = 1.4994 m/km and
170 in/mi = 2.6831 m/km: the edges are the federal ones in in/mi, exactly). An agency with its own
thresholds gives them as ``--bands`` edges, in the units it reads IRI in (``--units``): m/km
(mm/m) or in/mi (1 m/km = 63.36 in/mi).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IRI_UNITS", "FHWA_EDGES", "Bands", "parse_bands"]

#: Units IRI is read in, and the size of one of them in m/km (1 in/mi = 0.0254 m / 1.609344 km).
IRI_UNITS = {"m/km": 1.0, "in/mi": 0.0254 / 1.609344}

#: The US federal edges between good, fair and poor, m/km: 95 and 170 in/mi exactly.
FHWA_EDGES = (95 * IRI_UNITS["in/mi"], 170 * IRI_UNITS["in/mi"])

_NAMES = {2: ("good", "fair", "poor")}
#: IRI of roads, from a new motorway to an unpaved track (0.5-25 m/km; Sayers 1986): edges all
#: below or all above are in the other units.
_PLAUSIBLE = {"m/km": (0.5, 25.0), "in/mi": (0.5 * 63.36, 25.0 * 63.36)}
#: Colours from the smoothest band to the roughest, for 2 to 6 bands (each readable on a light
#: background): green, amber, red for the federal three.
_PALETTES = {
    2: ("#1a9641", "#d7191c"),
    3: ("#1a9641", "#fdae61", "#d7191c"),
    4: ("#1a9641", "#a6d96a", "#fdae61", "#d7191c"),
    5: ("#1a9641", "#a6d96a", "#e0c32c", "#fdae61", "#d7191c"),
    6: ("#1a9641", "#a6d96a", "#e0c32c", "#fdae61", "#d7191c", "#7f0000"),
}


@dataclass(frozen=True)
class Bands:
    """Bands of IRI, from the smoothest: their edges, names and colours.

    Attributes
    ----------
    edges : tuple of float
        The increasing edges between bands, m/km; ``len(edges) + 1`` bands.
    names : tuple of str
        Each band's name, smoothest first.
    colours : tuple of str
        Each band's colour as ``#rrggbb``, smoothest first.
    units : str
        The units the bands are shown in (a key of :data:`IRI_UNITS`); the edges stay in m/km.
    """

    edges: tuple = FHWA_EDGES
    names: tuple = _NAMES[2]
    colours: tuple = _PALETTES[3]
    units: str = "m/km"

    def band_of(self, iri) -> np.ndarray:
        """The index of each IRI's band (0 the smoothest); -1 where the IRI is NaN.

        Parameters
        ----------
        iri : array_like of float, shape (n,)
            IRI, m/km.

        Returns
        -------
        numpy.ndarray of int, shape (n,)
            As the federal rating: a value on the first edge is in the second band (good is
            below 95 in/mi), and one on the last edge of two or more is not yet in the roughest
            (poor is above 170 in/mi); on any other edge, in the rougher band.
        """
        iri = np.asarray(iri, dtype=float)
        edges = np.asarray(self.edges)
        band = np.searchsorted(edges, iri, side="right")
        if len(edges) > 1:
            band = band - (iri == edges[-1])
        return np.where(np.isnan(iri), -1, band)

    def shown(self, iri):
        """IRI in m/km converted to the bands' display units.

        Parameters
        ----------
        iri : array_like of float
            IRI, m/km.

        Returns
        -------
        numpy.ndarray
            The same IRI in the display units (``units``).
        """
        return np.asarray(iri, dtype=float) / IRI_UNITS[self.units]

    def labels(self, units: str | None = None) -> list:
        """Each band's legend text, as ``"good < 1.50 m/km"``.

        Parameters
        ----------
        units : {"m/km", "in/mi"} or None
            The units of the text; None for the bands' own.

        Returns
        -------
        list of str
            One text per band, smoothest first; edges to 0.01 m/km or 1 in/mi.
        """
        units = units or self.units
        if units not in IRI_UNITS:
            raise ValueError(f"units must be one of {', '.join(IRI_UNITS)}; got {units!r}")
        edges = [e / IRI_UNITS[units] for e in self.edges]
        digits = 0 if units == "in/mi" else 2
        out = []
        for i, name in enumerate(self.names):
            if i == 0:
                rule = f"< {edges[0]:.{digits}f}"
            elif i == len(self.names) - 1:
                rule = f"> {edges[-1]:.{digits}f}"
            else:
                rule = f"{edges[i - 1]:.{digits}f} - {edges[i]:.{digits}f}"
            out.append(f"{name} {rule} {units}")
        return out


def parse_bands(text: str | None = None, units: str = "m/km") -> Bands:
    """Bands from ``--bands`` edges given in ``units``, or the federal bands.

    Parameters
    ----------
    text : str or None
        Comma-separated increasing edges (``"95,170"`` in in/mi, ``"1.5,2.7"`` in m/km); None
        for :data:`FHWA_EDGES`. Two edges name the bands good, fair and poor; another number
        names them ``band 1`` ... ``band k``.
    units : {"m/km", "in/mi"}
        The units of ``text`` and of the bands' legend.

    Returns
    -------
    Bands
        Edges in m/km.

    Raises
    ------
    ValueError
        On an unknown unit, edges that are not positive, increasing numbers, edges that lie
        all below or all above the IRI of roads in the units given (in the other units, then),
        or more than five edges.
    """
    if units not in IRI_UNITS:
        raise ValueError(f"units must be one of {', '.join(IRI_UNITS)}; got {units!r}")
    if text is None:
        return Bands(units=units)
    example = "95,170" if units == "in/mi" else "1.5,2.7"
    try:
        given = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ValueError(
            f"bands must be comma-separated numbers in {units} (as {example}); got {text!r}"
        ) from None
    edges = np.asarray(given) * IRI_UNITS[units]
    if not (np.all(np.isfinite(edges)) and np.all(edges > 0) and np.all(np.diff(edges) > 0)):
        raise ValueError(f"bands must be positive and increasing; got {text!r}")
    low, high = _PLAUSIBLE[units]
    if max(given) < low or min(given) > high:
        other = "m/km" if units == "in/mi" else "in/mi"
        raise ValueError(
            f"bands {text!r} in {units} lie outside the IRI of roads ({low:g}-{high:g} {units}): "
            f"are they in {other}? (give the units they are in)"
        )
    if len(edges) > 5:
        raise ValueError(f"bands take at most 5 edges (6 bands, each its own colour); got {text!r}")
    k = len(edges) + 1
    names = _NAMES.get(len(edges), tuple(f"band {i + 1}" for i in range(k)))
    return Bands(tuple(float(e) for e in edges), names, _PALETTES[k], units)
