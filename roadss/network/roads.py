"""A road network: the roads' centre lines in a metric coordinate system, with ids and directions.

Every later stage (map matching, linear referencing, segments) works in metres: the lines are held
projected to a metric CRS (a UTM zone chosen from the data unless the user names one), and
positions given in WGS84 degrees are projected into it with :meth:`RoadNetwork.to_metric`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyproj
import shapely

__all__ = ["RoadNetwork"]


@dataclass(frozen=True, eq=False)
class RoadNetwork:
    """The roads of a network, projected to metres.

    Parameters
    ----------
    road_ids : tuple of str, length n_roads
        Each road's id (unique), as the user's network file gives it.
    lines : tuple of shapely.LineString, length n_roads
        Each road's centre line in ``crs`` [m], digitised from chainage 0 (its start) to its end.
    oneway : ndarray of bool, shape (n_roads,)
        True where traffic runs only in the digitised direction.
    names : tuple of (str or None), length n_roads
        Each road's name, or None.
    crs : pyproj.CRS
        The metric CRS of ``lines`` (axes easting, northing in m).
    """

    road_ids: tuple
    lines: tuple
    oneway: np.ndarray
    names: tuple
    crs: pyproj.CRS

    def __post_init__(self):
        n = len(self.road_ids)
        if n == 0:
            raise ValueError("road_ids: a network needs at least one road")
        if len(set(self.road_ids)) != n:
            raise ValueError("road_ids: every road id must be unique")
        for name, value in (("lines", self.lines), ("oneway", self.oneway), ("names", self.names)):
            if len(value) != n:
                raise ValueError(f"{name}: expected {n} entries (one per road), got {len(value)}")
        if not all(isinstance(line, shapely.LineString) for line in self.lines):
            raise TypeError("lines: expected a shapely LineString per road")
        if not self.crs.is_projected:
            raise ValueError(f"crs: expected a projected (metric) CRS, got {self.crs.name!r}")
        object.__setattr__(self, "oneway", np.asarray(self.oneway, dtype=bool))

    @property
    def lengths(self) -> np.ndarray:
        """Each road's length [m], shape (n_roads,)."""
        return shapely.length(np.asarray(self.lines, dtype=object))

    def to_metric(self, longitude, latitude) -> tuple[np.ndarray, np.ndarray]:
        """Project WGS84 positions to the network's CRS.

        Parameters
        ----------
        longitude, latitude : array_like [deg], shape (n,)
            WGS84 positions.

        Returns
        -------
        x, y : ndarray [m], shape (n,)
            Easting and northing in ``crs``.
        """
        to_crs = pyproj.Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        x, y = to_crs.transform(np.asarray(longitude, float), np.asarray(latitude, float))
        return np.asarray(x), np.asarray(y)
