"""The web map of a simulated fleet, photographed in headless Chromium for the docs and README.

A fleet is simulated (:func:`roadss.network.fleet.simulate_fleet`: a 4 km synthetic network,
three cars, 20 drives over two months with 1 Hz GPS at 3 m, 20 dB, roads of ISO classes A
and B, which the federal bands rate good to poor), surveyed as ``roadss map
build`` does, stored, and its map written as ``roadss map report`` writes it. Three screenshots
go to ``out``: the whole network in the latest period (``map.png``), the popup of its roughest
segment (``map_popup.png``) and the change layer (``map_change.png``).

    python examples/studies/network_map.py [out]
"""

import sys
import tempfile
import time
from pathlib import Path

from selenium.webdriver.support.ui import WebDriverWait

from roadss.cli.map import SYSTEMATIC
from roadss.network.fleet import simulate_fleet
from roadss.network.referencing import segments
from roadss.network.store import add_passes, create_store, read_store
from roadss.workflows.browser import chromium
from roadss.workflows.survey import read_manifest, survey
from roadss.workflows.web_map import write_web_map


def ready(browser):
    """Wait until the page has inflated its data and drawn."""
    WebDriverWait(browser, 60).until(lambda b: b.execute_script("return !!window.roadssMap"))


def main(out="docs/network_map"):
    """Simulate and survey a fleet, write its map, save the screenshots into ``out``."""
    folder = Path(tempfile.mkdtemp())
    fleet = simulate_fleet(
        folder / "fleet",
        km=4.0,
        n_vehicles=3,
        n_drives=20,
        n_periods=2,
        random_state=29,
        classes="AB",
    )
    table = segments(fleet.network, 100.0)
    drives, passes = survey(
        read_manifest(fleet.folder / "manifest.csv"), fleet.network, table, "month", workers=2
    )
    store = folder / "network.gpkg"
    create_store(store, fleet.network, 100.0, "month", systematic=SYSTEMATIC)
    add_passes(store, drives, passes)
    page = write_web_map(store, folder / "map", title="roadss network map: a simulated fleet")
    fleet_store = read_store(store, ("segments",))
    latest = fleet_store.segments[
        fleet_store.segments["period"] == fleet_store.segments["period"].max()
    ]
    roughest = latest.loc[latest["mri"].idxmax()]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with chromium(1100, 760) as browser:
        browser.get(page.resolve().as_uri())
        ready(browser)
        browser.save_screenshot(str(out / "map.png"))
        index = browser.execute_script(
            "var m = window.roadssMap, i = m.indexOf(arguments[0], arguments[1], arguments[2]);"
            "m.show(i, 16); var p = m.pixelOf(i);"
            "m.map.fire('click', {containerPoint: L.point(p.x, p.y),"
            " latlng: m.map.containerPointToLatLng([p.x, p.y])}); return i",
            roughest["road_id"],
            int(roughest["segment"]),
            int(roughest["direction"]),
        )
        assert index >= 0
        time.sleep(1.0)  # the map pans to show the whole popup
        browser.save_screenshot(str(out / "map_popup.png"))
        layers = browser.execute_script("return window.roadssMap.layers")
        change = [k for k, layer in enumerate(layers) if layer["kind"] == "change"][-1]
        browser.get(page.resolve().as_uri())
        ready(browser)
        browser.execute_script(f"window.roadssMap.setLayer({change})")
        browser.save_screenshot(str(out / "map_change.png"))
    print(
        f"screenshots -> {out}; the roughest segment: {roughest['road_id']} "
        f"{int(roughest['segment'])} ({roughest['mri']:.2f} m/km)"
    )


if __name__ == "__main__":
    main(*sys.argv[1:])
