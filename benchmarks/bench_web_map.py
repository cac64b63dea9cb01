"""The web map at network scale: load-to-first-draw in Chromium at 10,000 and 100,000 segments.

For each size a grid network is built (roads of 1 km between junctions, two-way, a vertex every
20 m on a gentle curve, cut into 100 m segments: 1,000 km is 10,000 segments, 20,000 with both
directions), with two periods of two passes per segment and direction
(:func:`roadss.network.synthetic.synthetic_passes`), stored, and its page written
(:func:`roadss.workflows.web_map.write_web_map`). The page is then opened from disk three times,
each in a new browser (no cache), and timed from the navigation's start: the first draw of every
segment (``roadssMap.firstDraw()``), and the page's load event. A redraw (a pan of the map) is
timed in the page. Prints one JSON line per size, and the 100,000-segment first draw against its
target (3 s) as ``ratio_to_target`` (below 1 meets it).
"""

import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyproj
import shapely
from selenium.webdriver.support.ui import WebDriverWait

from roadss.network.roads import RoadNetwork
from roadss.network.store import add_passes, create_store
from roadss.network.synthetic import synthetic_passes
from roadss.workflows.browser import chromium
from roadss.workflows.web_map import write_web_map

TARGET_S = 3.0
BLOCK = 1000.0  # m between junctions
STEP = 20.0  # m between vertices


def grid_network(km: float) -> RoadNetwork:
    """Two-way roads of one block each on a square grid, about ``km`` km in all."""
    per_line = max(1, int(np.sqrt(km / 2)))  # blocks per grid line; 2 n (n + 1) ~ km
    lines, ids = [], []
    s = np.arange(0.0, BLOCK + STEP / 2, STEP)
    wiggle = 8.0 * np.sin(np.pi * s / BLOCK)  # a curve of 8 m over the block
    x0, y0 = 500000.0, 5000000.0
    for i in range(per_line + 1):
        for j in range(per_line):
            east = np.column_stack([x0 + j * BLOCK + s, y0 + i * BLOCK + wiggle])
            north = np.column_stack([x0 + i * BLOCK + wiggle, y0 + j * BLOCK + s])
            for kind, xy in (("e", east), ("n", north)):
                lines.append(shapely.LineString(xy))
                ids.append(f"{kind}{i:04d}_{j:04d}")
    n = len(ids)
    return RoadNetwork(
        tuple(ids), tuple(lines), np.zeros(n, bool), (None,) * n, pyproj.CRS.from_epsg(32633)
    )


def timed_loads(page: Path, repeat: int = 3) -> dict:
    """First draw, load event [s] of ``repeat`` loads, each in a new browser; a redraw [ms]."""
    first, loaded, redraw = [], [], []
    for _ in range(repeat):
        with chromium() as browser:
            browser.get(page.resolve().as_uri())
            WebDriverWait(browser, 60).until(  # the page inflates its data, then draws
                lambda b: b.execute_script("return !!window.roadssMap")
            )
            timings = browser.execute_script(
                "var t = performance.timing, m = window.roadssMap;"
                "var s = performance.now(); m.map.panBy([40, 0], {animate: false});"
                "return [m.firstDraw(), t.loadEventEnd - t.navigationStart,"
                " performance.now() - s, m.drawn()]"
            )
            first.append(timings[0] / 1000.0)
            loaded.append(timings[1] / 1000.0)
            redraw.append(timings[2])
    return {
        "first_draw_s": round(statistics.median(first), 3),
        "first_draw_s_all": [round(v, 3) for v in first],
        "load_event_s": round(statistics.median(loaded), 3),
        "redraw_ms": round(statistics.median(redraw), 1),
    }


def main(sizes=(1000.0, 10000.0)):
    folder = Path(tempfile.mkdtemp())
    results = {}
    for km in sizes:
        network = grid_network(km)
        drives, passes = synthetic_passes(network, passes=2, random_state=1)
        store = folder / f"grid_{km:g}.gpkg"
        create_store(store, network, 100.0, period="month")
        add_passes(store, drives, passes.drop(columns="true_mri"))
        start = time.perf_counter()
        page = write_web_map(store, folder / f"map_{km:g}")
        written = time.perf_counter() - start
        row = {
            "km": round(sum(line.length for line in network.lines) / 1000.0, 1),
            "segments": int(passes.drop_duplicates(["road_id", "segment"]).shape[0]),
            "segments_and_directions": int(
                passes.drop_duplicates(["road_id", "segment", "direction"]).shape[0]
            ),
            "write_s": round(written, 2),
            "page_mb": round(page.stat().st_size / 1e6, 1),
            **timed_loads(page),
        }
        results[km] = row
        print(json.dumps(row), flush=True)
    largest = results[max(sizes)]
    summary = {
        "segments": largest["segments"],
        "first_draw_s": largest["first_draw_s"],
        "target_s": TARGET_S,
        "ratio_to_target": round(largest["first_draw_s"] / TARGET_S, 3),
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main(tuple(float(v) for v in sys.argv[1:]) or (1000.0, 10000.0))
