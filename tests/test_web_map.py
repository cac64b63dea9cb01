"""The web map (roadss.workflows.web_map) in a real browser: headless Chromium from the system's
packages, driven by Selenium (roadss.workflows.browser).

References: every count and value is compared with the store read back by
:func:`~roadss.network.store.read_store` (the page's data is an independent encoding of it:
typed arrays in one gzip-compressed blob, inflated and viewed by the page's script); the legend with
:class:`~roadss.road.iri_bands.Bands`. The tests that need the browser are skipped, with the
reason, where no Chromium and ChromeDriver can be had (``.ci/run`` installs them).
"""

import base64
import gzip
import json
import re

import matplotlib.image
import numpy as np
import pytest
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.support.ui import WebDriverWait

from roadss.network.fleet import synthetic_network
from roadss.network.store import add_passes, create_store, read_store
from roadss.network.synthetic import synthetic_passes
from roadss.road.iri_bands import Bands, parse_bands
from roadss.workflows.browser import BrowserMissing, chromium
from roadss.workflows.web_map import write_web_map

CHANGE_WORSE = "#d7191c"  # the change layer's "got worse" colour (map.js)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A 6 km grid, three passes per segment and direction in each of two periods."""
    path = tmp_path_factory.mktemp("store") / "network.gpkg"
    network = synthetic_network(6.0, random_state=3)
    drives, passes = synthetic_passes(network, random_state=4, worsened=0.2)
    create_store(path, network, 100.0, period="month")
    add_passes(path, drives, passes.drop(columns="true_mri"))
    return path


@pytest.fixture(scope="module")
def page(store, tmp_path_factory):
    return write_web_map(store, tmp_path_factory.mktemp("map"))


@pytest.fixture(scope="module")
def browser():
    try:
        with chromium() as driver:
            yield driver
    except BrowserMissing as missing:
        pytest.skip(f"no browser for the web map's tests: {missing}")


def opened(browser, page):
    browser.get(page.resolve().as_uri())
    browser.get_log("browser")  # what an earlier page (or the browser's start page) logged
    browser.get_log("performance")
    browser.get(page.resolve().as_uri())
    # the page inflates its data after the document is read, then draws
    WebDriverWait(browser, 30).until(
        lambda b: b.execute_script("return !!window.roadssMap && !!window.roadssMap.firstDraw()")
    )
    return browser


def page_data(page):
    """The page's data with each array decoded from its blob."""
    text = page.read_text(encoding="utf-8")
    found = re.search(r'<script id="roadss-data" type="application/json">(.*?)</script>', text)
    blob = re.search(
        r'<script id="roadss-blob" type="application/octet-stream">(.*?)</script>', text
    )
    raw = gzip.decompress(base64.b64decode(blob.group(1)))

    def arrays(value):
        if isinstance(value, dict) and set(value) == {"type", "offset", "length"}:
            return np.frombuffer(raw, "<" + value["type"], value["length"], value["offset"])
        if isinstance(value, dict):
            return {k: arrays(v) for k, v in value.items()}
        if isinstance(value, list):
            return [arrays(v) for v in value]
        return value

    return arrays(json.loads(found.group(1).replace("<\\/", "</")))


# ---------------------------------------------------------------------------------------------
# the page as written


def test_the_page_holds_the_stores_values_to_their_precision(store, page):
    """The data's segments are the store's, each value to a float32's precision (2^-24)."""
    fleet = read_store(store)
    data = page_data(page)
    n = data["segments"]["count"]
    periods = sorted(fleet.segments["period"].unique())
    layers = [layer for layer in data["layers"] if layer["kind"] == "period"]
    assert [layer["label"] for layer in layers] == periods
    keys = fleet.segments.drop_duplicates(["road_id", "segment", "direction"])
    assert n == len(keys)
    lines = data["lines"]
    roads = np.asarray(data["roads"])[lines["road"]]
    number = lines["segment"]
    line = data["segments"]["line"]
    direction = data["segments"]["direction"]
    page_keys = list(zip(roads[line], number[line].tolist(), direction.tolist()))
    for layer, period in zip(layers, periods):
        rows = fleet.segments[fleet.segments["period"] == period]
        stored = dict(zip(zip(rows["road_id"], rows["segment"], rows["direction"]), rows["mri"]))
        mri = layer["mri"].astype(float)
        at = [i for i, key in enumerate(page_keys) if key in stored]
        assert len(at) == len(rows) == layer["count"]
        want = np.array([stored[page_keys[i]] for i in at])
        np.testing.assert_allclose(mri[at], want, rtol=2.0**-24, atol=0)
        assert np.isnan(np.delete(mri, at)).all()
        band = layer["band"]
        assert np.array_equal(band[at], Bands().band_of(want))
        assert np.all(band[np.setdiff1d(np.arange(n), at)] == -2)  # no row: not drawn


def test_the_page_asks_for_nothing_outside_itself(page):
    text = page.read_text(encoding="utf-8")
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", text)
    assert not re.search(r"url\(\s*['\"]?https?:", text)
    assert '"tiles":null' in text


def test_bad_output_and_tiles_are_refused_and_leave_no_file(store, tmp_path):
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    with pytest.raises(ValueError, match="out must be a folder"):
        write_web_map(store, a_file)
    with pytest.raises(ValueError, match=r"tiles must be a URL template"):
        write_web_map(store, tmp_path / "map", tiles="https://tiles.example/{z}.png")
    with pytest.raises(ValueError, match=r"give tiles too"):
        write_web_map(store, tmp_path / "map", tiles_attribution="(c) someone")
    assert not (tmp_path / "map" / "index.html").exists()
    with pytest.raises(ValueError, match="layers must be of"):
        read_store(store, layers=("segments", "roads"))


# ---------------------------------------------------------------------------------------------
# the page in the browser


def test_the_page_loads_from_disk_without_an_error_or_a_request(browser, page):
    opened(browser, page)
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []
    urls = []
    for entry in browser.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    assert urls and all(u.startswith(("file:", "data:")) for u in urls), urls
    assert browser.execute_script("return window.roadssMap.firstDraw()") is not None


def test_every_layer_draws_the_stores_segments(browser, page, store):
    fleet = read_store(store)
    opened(browser, page)
    layers = browser.execute_script("return window.roadssMap.layers")
    periods = sorted(fleet.segments["period"].unique())
    pairs = fleet.changes[["period_from", "period_to"]].drop_duplicates()
    assert len(layers) == len(periods) + len(pairs)
    for k, layer in enumerate(layers):
        browser.execute_script(f"window.roadssMap.setLayer({k})")
        drawn = browser.execute_script("return window.roadssMap.drawn()")
        if layer["kind"] == "period":
            want = int((fleet.segments["period"] == layer["label"]).sum())
        else:
            start, end = layer["label"].split(" to ")
            rows = fleet.changes[fleet.changes["period_to"] == end]
            want = len(rows)
            worse = browser.execute_script("return window.roadssMap.colours()")
            assert worse.get(CHANGE_WORSE, 0) == int(rows["mri_worse"].sum()) > 0
        assert drawn == want > 0, layer


def test_a_click_on_a_segment_shows_its_values(browser, page, store):
    """The roughest segment of the latest period, clicked where it is drawn."""
    fleet = read_store(store)
    latest = fleet.segments[fleet.segments["period"] == fleet.segments["period"].max()]
    row = latest.loc[latest["mri"].idxmax()]
    opened(browser, page)
    index = browser.execute_script(
        "return window.roadssMap.indexOf(arguments[0], arguments[1], arguments[2])",
        row["road_id"],
        int(row["segment"]),
        int(row["direction"]),
    )
    assert index >= 0
    browser.execute_script(f"window.roadssMap.show({index}, 17)")
    point = browser.execute_script(f"return window.roadssMap.pixelOf({index})")
    canvas = browser.find_element("id", "map")
    size = canvas.size
    ActionChains(browser).move_to_element_with_offset(
        canvas, point["x"] - size["width"] / 2, point["y"] - size["height"] / 2
    ).click().perform()
    popup = browser.find_element("css selector", ".roadss-popup")
    assert int(popup.get_attribute("data-segment")) == index
    shown = popup.find_element("css selector", ".roadss-iri").text
    assert shown == f"{row['mri']:.2f}"
    assert row["road_id"] in popup.text
    assert f"{row['mri_low']:.2f} - {row['mri_high']:.2f}" in popup.text
    assert f"{int(row['mri_passes'])}, vehicles {int(row['vehicles'])}" in popup.text
    assert browser.find_elements("css selector", ".roadss-trend")  # two periods: a trend


@pytest.mark.parametrize(
    "bands", [Bands(), parse_bands("80,150,220", "in/mi")], ids=["federal", "in-mi"]
)
def test_the_legend_is_the_bands(browser, store, tmp_path, bands):
    page = write_web_map(store, tmp_path, bands)
    opened(browser, page)
    entries = browser.find_elements("css selector", ".roadss-legend .roadss-band")
    texts = [e.text for e in entries]
    colours = [e.get_attribute("data-colour") for e in entries]
    assert texts == bands.labels() + ["no value", "no pass"]
    assert colours[:-2] == list(bands.colours)
    drawn = browser.execute_script("return window.roadssMap.colours()")
    assert set(drawn) <= set(bands.colours) | {colours[-2]}


def test_the_search_finds_a_road_and_says_when_there_is_none(browser, page, store):
    fleet = read_store(store)
    road = sorted(fleet.segments["road_id"].unique())[2]
    keys = fleet.segments.drop_duplicates(["road_id", "segment", "direction"])
    opened(browser, page)
    box = browser.find_element("id", "roadss-road")
    box.send_keys(road)
    browser.find_element("css selector", "#roadss-search button").click()
    status = browser.find_element("id", "roadss-status").text
    assert status.startswith(f"road {road}: {int((keys['road_id'] == road).sum())} segments")
    box.clear()
    box.send_keys("no-such-road")
    browser.find_element("css selector", "#roadss-search button").click()
    assert "no road no-such-road" in browser.find_element("id", "roadss-status").text
    box.clear()
    box.send_keys(road.upper())  # a road id in another case: the one road it can be
    browser.find_element("css selector", "#roadss-search button").click()
    assert browser.find_element("id", "roadss-status").text.startswith(f"road {road}:")


def test_the_screenshot_shows_the_band_colours(browser, page, tmp_path):
    opened(browser, page)
    png = tmp_path / "map.png"
    assert browser.save_screenshot(str(png))
    pixels = (matplotlib.image.imread(png)[..., :3] * 255).round().astype(int)
    seen = {"#%02x%02x%02x" % tuple(p) for p in pixels.reshape(-1, 3)}
    assert set(Bands().colours) <= seen
