"""IRI bands (roadss.road.iri_bands): the federal rating's edges, the units, bad edges refused.

References: the federal rating of ride quality (23 CFR 490.313 and the HPMS field manual):
good below 95 in/mi, fair from 95 to 170 in/mi, poor above 170 in/mi (1.50 and 2.68 m/km); the
inch is 0.0254 m and the mile 1609.344 m (exact, by definition), so 1 m/km is
63360 / 1000 = 63.36 in/mi.
"""

import numpy as np
import pytest

from roadss.road.iri_bands import FHWA_EDGES, IRI_UNITS, Bands, parse_bands

IN_PER_MI = 63360 / 1000  # inches in a mile over metres in a km


def test_the_federal_edges():
    bands = Bands()
    assert bands.edges == FHWA_EDGES
    np.testing.assert_allclose(FHWA_EDGES, np.array([95, 170]) / IN_PER_MI, rtol=1e-14)
    assert bands.names == ("good", "fair", "poor")
    good, poor = FHWA_EDGES
    below, above = np.nextafter(good, 0), np.nextafter(good, 3)
    iri = [0.0, below, good, above, np.nextafter(poor, 0), poor, np.nextafter(poor, 3), 12.0]
    iri.append(np.nan)
    # good < 95 in/mi <= fair <= 170 in/mi < poor; no value: -1
    np.testing.assert_array_equal(bands.band_of(iri), [0, 0, 1, 1, 1, 1, 2, 2, -1])
    np.testing.assert_array_equal(bands.band_of([]), [])


def test_edges_in_in_per_mi():
    bands = parse_bands("95,170", units="in/mi")
    # 95 and 170 in/mi in m/km: 95 / 63.36 = 1.49937, 170 / 63.36 = 2.68308
    np.testing.assert_allclose(bands.edges, (1.4994, 2.6831), rtol=0, atol=5e-5)
    np.testing.assert_allclose(bands.edges, np.array([95, 170]) / IN_PER_MI, rtol=1e-12)
    assert bands.names == ("good", "fair", "poor") and bands.units == "in/mi"
    # on the edges as the federal rating: 95 in/mi is fair, 170 in/mi still fair
    edge_95, edge_170 = bands.edges
    np.testing.assert_array_equal(
        bands.band_of([np.nextafter(edge_95, 0), edge_95, edge_170, np.nextafter(edge_170, 9)]),
        [0, 1, 1, 2],
    )
    assert bands.labels() == ["good < 95 in/mi", "fair 95 - 170 in/mi", "poor > 170 in/mi"]


def test_units_convert():
    assert 1.0 / IRI_UNITS["in/mi"] == pytest.approx(IN_PER_MI, rel=1e-14)
    iri = np.array([0.5, 1.0, 2.7])
    np.testing.assert_allclose(Bands(units="in/mi").shown(iri), iri * IN_PER_MI, rtol=1e-14)
    np.testing.assert_array_equal(Bands().shown(iri), iri)
    # edges given in m/km are kept as given
    assert parse_bands("1.5,2.7").edges == (1.5, 2.7)
    assert Bands().labels() == ["good < 1.50 m/km", "fair 1.50 - 2.68 m/km", "poor > 2.68 m/km"]
    assert Bands().labels("in/mi") == ["good < 95 in/mi", "fair 95 - 170 in/mi", "poor > 170 in/mi"]


def test_other_numbers_of_bands():
    one = parse_bands("2")
    assert one.names == ("band 1", "band 2") and len(one.colours) == 2
    # one edge: a value on it is in the rougher band
    np.testing.assert_array_equal(one.band_of([1.99, 2.0, 2.01]), [0, 1, 1])
    five = parse_bands("1,2,3,4,5")
    assert len(five.names) == len(five.colours) == 6 and len(set(five.colours)) == 6
    np.testing.assert_array_equal(five.band_of([0.5, 1.0, 2.0, 4.5, 5.0, 5.5]), [0, 1, 2, 4, 4, 5])


@pytest.mark.parametrize(
    "text, units, message",
    [
        ("1.5,abc", "m/km", "bands must be comma-separated numbers in m/km"),
        ("", "in/mi", "bands must be comma-separated numbers in in/mi"),
        ("2.7,1.5", "m/km", "bands must be positive and increasing"),
        ("1.5,1.5", "m/km", "bands must be positive and increasing"),
        ("-1,2", "m/km", "bands must be positive and increasing"),
        ("0,2", "m/km", "bands must be positive and increasing"),
        ("nan,2", "m/km", "bands must be positive and increasing"),
        ("1,inf", "m/km", "bands must be positive and increasing"),
        ("1,2,3,4,5,6", "m/km", "bands take at most 5 edges"),
        ("1.5,2.7", "mm/m", "units must be one of m/km, in/mi"),
        (None, "m/s", "units must be one of m/km, in/mi"),
    ],
)
def test_bad_edges_are_refused(text, units, message):
    with pytest.raises(ValueError, match=message):
        parse_bands(text, units)


@pytest.mark.parametrize(
    "text, units, other",
    [("1.5,2.7", "in/mi", "m/km"), ("95,170", "m/km", "in/mi")],
)
def test_edges_in_the_other_units_are_refused(text, units, other):
    """No road's IRI is below 0.5 m/km (a new motorway) or above 25 m/km (an unpaved track;
    the World Bank's IRI scale, Sayers et al. 1986): edges all outside are in the other units."""
    with pytest.raises(ValueError, match=f"are they in {other}"):
        parse_bands(text, units)
