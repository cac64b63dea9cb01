/* roadss network map: a fleet store's segments on a Leaflet map, drawn on one canvas.
 *
 * The page's data (the element #roadss-data, written by roadss.workflows.web_map) holds the
 * network's lines once (Web Mercator pixels at zoom 0 in 2^-22 pixel, each line's first point
 * and its steps), the segments (a line and a direction of travel) and, per layer (a period, or a change
 * between two periods), one value per segment; the arrays come as base64 of little-endian typed
 * arrays (values in m/km as 32-bit floats, NaN where missing), in one gzip-compressed blob in base64
 * that the browser inflates (DecompressionStream) and the arrays view in place. Each redraw scales them to the view, leaves out the segments
 * whose box is off the screen, draws a segment smaller than two pixels as its chord, and strokes
 * one path per colour, so 100,000 segments redraw in tens of milliseconds. A segment is drawn
 * beside its line, to the right of its direction of travel, so both directions of a road show.
 * A click finds the nearest segment on the screen (within 8 pixels) by its distance to the line.
 */
document.addEventListener("DOMContentLoaded", function () {
  "use strict";
  var timings = {start: performance.now()};
  var text = document.getElementById("roadss-blob").textContent.trim(), bytes;
  if (Uint8Array.fromBase64) {
    bytes = Uint8Array.fromBase64(text);
  } else {
    var binary = atob(text);
    bytes = new Uint8Array(binary.length);
    for (var i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
  }
  var inflated = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  new Response(inflated).arrayBuffer().then(function (buffer) {
    timings.inflated = performance.now();
    start(buffer, timings);
  }).catch(function (error) {
    document.getElementById("map").textContent = "the map's data could not be read: " + error;
    throw error;
  });
});

function start(buffer, timings) {
  "use strict";

  var data = JSON.parse(document.getElementById("roadss-data").textContent);
  timings.parsed = performance.now();

  var TYPES = {f4: Float32Array, u1: Uint8Array, i1: Int8Array, u2: Uint16Array,
               i2: Int16Array, u4: Uint32Array, i4: Int32Array};
  function decode(ref) { // a typed array of the blob, viewed in place
    return new TYPES[ref.type](buffer, ref.offset, ref.length);
  }

  function values(ref) { // float32 m/km -> numbers, null where missing (NaN)
    var raw = decode(ref), out = new Array(raw.length);
    for (var i = 0; i < raw.length; i++) out[i] = isNaN(raw[i]) ? null : raw[i];
    return out;
  }

  var lines = data.lines, nLines = lines.count;
  lines.road = decode(lines.road);
  lines.segment = decode(lines.segment);
  lines.start = decode(lines.start);
  lines.end = decode(lines.end);
  lines.name = decode(lines.name);
  lines.functional_class = decode(lines.functional_class);
  var points = decode(lines.points);
  var offsets = new Int32Array(nLines + 1);
  for (var i0 = 0; i0 < nLines; i0++) offsets[i0 + 1] = offsets[i0] + points[i0];
  var nPts = offsets[nLines];
  var world = new Float64Array(2 * nPts);
  var lineBox = new Float64Array(4 * nLines); // x0, y0, x1, y1 at zoom 0

  (function place() {
    // Web Mercator pixels at zoom 0 (as L.CRS.EPSG3857.latLngToPoint(latlng, 0)), in units of
    // 2^-22 pixel: each line's first point and the steps to its next points
    var first = decode(lines.first), unit = Math.pow(2, -22);
    var steps = decode(lines.steps), s = 0;
    for (var l = 0; l < nLines; l++) {
      var x = first[2 * l], y = first[2 * l + 1];
      for (var p = offsets[l]; p < offsets[l + 1]; p++) {
        if (p > offsets[l]) { x += steps[2 * s]; y += steps[2 * s + 1]; s++; }
        world[2 * p] = x * unit;
        world[2 * p + 1] = y * unit;
      }
    }
    for (var i = 0; i < nLines; i++) {
      var x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
      for (var q = offsets[i]; q < offsets[i + 1]; q++) {
        var x = world[2 * q], y = world[2 * q + 1];
        if (x < x0) x0 = x;
        if (x > x1) x1 = x;
        if (y < y0) y0 = y;
        if (y > y1) y1 = y;
      }
      lineBox[4 * i] = x0; lineBox[4 * i + 1] = y0; lineBox[4 * i + 2] = x1; lineBox[4 * i + 3] = y1;
    }
  })();

  // the segments: a line and a direction of travel (+1 along the line)
  var nSeg = data.segments.count;
  var segLine = decode(data.segments.line);
  var segDirection = decode(data.segments.direction);
  var box = new Float64Array(4 * nSeg), bounds = L.latLngBounds([]);
  (function () {
    var gx0 = Infinity, gy0 = Infinity, gx1 = -Infinity, gy1 = -Infinity;
    for (var i = 0; i < nSeg; i++) {
      for (var k = 0; k < 4; k++) box[4 * i + k] = lineBox[4 * segLine[i] + k];
      gx0 = Math.min(gx0, box[4 * i]); gy0 = Math.min(gy0, box[4 * i + 1]);
      gx1 = Math.max(gx1, box[4 * i + 2]); gy1 = Math.max(gy1, box[4 * i + 3]);
    }
    if (nSeg > 0) {
      var crs = L.CRS.EPSG3857;
      bounds = L.latLngBounds(crs.pointToLatLng(L.point(gx0, gy1), 0),
                              crs.pointToLatLng(L.point(gx1, gy0), 0));
    }
  })();

  // the layers' arrays, decoded once
  data.layers.forEach(function (layer) {
    if (layer.kind === "period") {
      ["mri", "low", "high", "left", "right"].forEach(function (k) {
        layer[k] = values(layer[k]);
      });
      layer.band = decode(layer.band);
      layer.passes = decode(layer.passes);
      layer.vehicles = decode(layer.vehicles);
      layer.road_class = decode(layer.road_class);
    } else {
      ["change", "low", "high", "relative"].forEach(function (k) {
        layer[k] = values(layer[k]);
      });
      layer.worse = decode(layer.worse);
    }
  });
  var bands = data.bands;
  var NO_VALUE = "#9e9e9e", NETWORK = "#b8b8b8";
  var CHANGE = {worse: "#d7191c", better: "#2c7bb6", same: "#bdbdbd", open: "#9c6fc4"};

  // ---- the layers: a period's values, or a change between two periods -----------------------
  var layers = data.layers;
  var current = layers.length - 1;
  // the change layers come after the periods; open the latest period
  for (var li = layers.length - 1; li >= 0; li--) {
    if (layers[li].kind === "period") { current = li; break; }
  }

  // a segment's band comes from roadss.road.iri_bands.Bands.band_of: -1 no value, -2 no row
  function colourOf(layer, i) {
    if (layer.kind === "period") {
      var b = layer.band[i];
      return b === -2 ? null : b === -1 ? NO_VALUE : bands.colours[b];
    }
    var w = layer.worse[i];
    if (w === -1) return null;
    if (w === 1) return CHANGE.worse;
    if (layer.high[i] === null) return CHANGE.open; // a period with one pass: no interval
    if (layer.high[i] < 0) return CHANGE.better;
    return CHANGE.same;
  }

  function lineWidth() { return map.getZoom() >= 15 ? 4 : map.getZoom() >= 12 ? 3 : 2; }

  // where segment i is drawn: its line's points a..b, shifted by (nx, ny) on the screen to the
  // right of the direction of travel (the screen's y points down)
  function placed(i, t) {
    var line = segLine[i], a = offsets[line], b = offsets[line + 1] - 1;
    var shift = (lineWidth() * 0.75 + 0.5) * segDirection[i];
    var dx = (world[2 * b] - world[2 * a]) * t.scale, dy = (world[2 * b + 1] - world[2 * a + 1]) * t.scale;
    var len = Math.sqrt(dx * dx + dy * dy) || 1;
    return {a: a, b: b, nx: -dy / len * shift, ny: dx / len * shift};
  }

  // ---- the map ------------------------------------------------------------------------------
  var map = L.map("map", {zoomAnimation: false, fadeAnimation: false, preferCanvas: true,
                          zoomSnap: 0.25, attributionControl: true});
  map.attributionControl.setPrefix(false);
  if (data.tiles) {
    L.tileLayer(data.tiles, {maxZoom: 19, attribution: data.tiles_attribution || ""}).addTo(map);
  }
  map.attributionControl.addAttribution("roadss " + data.version);
  L.control.scale({position: "bottomleft", imperial: bands.units === "in/mi"}).addTo(map);
  if (nSeg > 0) map.fitBounds(bounds, {padding: [20, 20]}); else map.setView([0, 0], 2);

  // the canvas lies in a pane of its own, under the popups (as Leaflet's overlay pane), kept at
  // the container's top left as the map pane moves
  map.createPane("roadss").style.zIndex = 450;
  var canvas = L.DomUtil.create("canvas", "roadss-canvas", map.getPane("roadss"));
  var ctx = canvas.getContext("2d");
  var drawnCount = 0, drawnColours = {}, highlighted = null, firstDraw = null;

  function viewTransform() {
    var scale = Math.pow(2, map.getZoom());
    var origin = map.getPixelBounds().min;
    return {scale: scale, ox: origin.x, oy: origin.y};
  }

  function draw() {
    var size = map.getSize(), ratio = window.devicePixelRatio || 1;
    if (canvas.width !== size.x * ratio || canvas.height !== size.y * ratio) {
      canvas.width = size.x * ratio;
      canvas.height = size.y * ratio;
      canvas.style.width = size.x + "px";
      canvas.style.height = size.y + "px";
    }
    L.DomUtil.setPosition(canvas, map.containerPointToLayerPoint([0, 0]));
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.clearRect(0, 0, size.x, size.y);
    var t = viewTransform(), layer = layers[current];
    var width = lineWidth();
    var paths = {};
    drawnCount = 0;
    drawnColours = {};
    for (var i = 0; i < nSeg; i++) {
      var colour = colourOf(layer, i);
      if (colour === null) continue;
      var x0 = box[4 * i] * t.scale - t.ox, x1 = box[4 * i + 2] * t.scale - t.ox;
      var y0 = box[4 * i + 1] * t.scale - t.oy, y1 = box[4 * i + 3] * t.scale - t.oy;
      if (x1 < -10 || y1 < -10 || x0 > size.x + 10 || y0 > size.y + 10) continue;
      var path = paths[colour] || (paths[colour] = new Path2D());
      var g = placed(i, t), a = g.a, b = g.b, nx = g.nx, ny = g.ny;
      var ax = world[2 * a] * t.scale - t.ox, ay = world[2 * a + 1] * t.scale - t.oy;
      var bx = world[2 * b] * t.scale - t.ox, by = world[2 * b + 1] * t.scale - t.oy;
      path.moveTo(ax + nx, ay + ny);
      if (x1 - x0 > 2 || y1 - y0 > 2) {
        for (var q = a + 1; q < b; q++) {
          path.lineTo(world[2 * q] * t.scale - t.ox + nx, world[2 * q + 1] * t.scale - t.oy + ny);
        }
      }
      path.lineTo(bx + nx, by + ny);
      drawnCount++;
      drawnColours[colour] = (drawnColours[colour] || 0) + 1;
    }
    ctx.lineCap = "round";
    ctx.lineJoin = "round";
    // the whole network underneath, thin: the roads with no pass show as such
    var network = new Path2D();
    for (var l = 0; l < nLines; l++) {
      var lx0 = lineBox[4 * l] * t.scale - t.ox, lx1 = lineBox[4 * l + 2] * t.scale - t.ox;
      var ly0 = lineBox[4 * l + 1] * t.scale - t.oy, ly1 = lineBox[4 * l + 3] * t.scale - t.oy;
      if (lx1 < -10 || ly1 < -10 || lx0 > size.x + 10 || ly0 > size.y + 10) continue;
      var first = offsets[l], last = offsets[l + 1] - 1;
      network.moveTo(world[2 * first] * t.scale - t.ox, world[2 * first + 1] * t.scale - t.oy);
      var whole = lx1 - lx0 > 2 || ly1 - ly0 > 2;
      for (var r = first + 1; r <= last; r++) {
        if (!whole && r < last) continue;
        network.lineTo(world[2 * r] * t.scale - t.ox, world[2 * r + 1] * t.scale - t.oy);
      }
    }
    ctx.strokeStyle = NETWORK;
    ctx.lineWidth = 1;
    ctx.stroke(network);
    if (highlighted !== null) {
      ctx.strokeStyle = "#000000";
      ctx.lineWidth = width + 4;
      ctx.stroke(highlighted.path(t));
    }
    ctx.lineWidth = width;
    // smoothest first, so that where lines overlap (a network seen whole) the worst show
    var order = layer.kind === "period" ? [NO_VALUE].concat(bands.colours) :
      [CHANGE.same, CHANGE.open, CHANGE.better, CHANGE.worse];
    order.forEach(function (c) {
      if (!paths[c]) return;
      ctx.strokeStyle = c;
      ctx.stroke(paths[c]);
    });
    if (firstDraw === null) timings.drawn = firstDraw = performance.now();
  }

  map.on("move zoom resize viewreset", draw);

  // ---- the nearest segment to a point on the screen -----------------------------------------
  function distanceToSegment(px, py, ax, ay, bx, by) {
    var dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
    var u = l2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0;
    u = Math.max(0, Math.min(1, u));
    var ex = ax + u * dx - px, ey = ay + u * dy - py;
    return Math.sqrt(ex * ex + ey * ey);
  }

  function nearest(point, tolerance) {
    var t = viewTransform(), layer = layers[current];
    var best = -1, bestD = tolerance, shift = lineWidth() * 0.75 + 0.5;
    for (var i = 0; i < nSeg; i++) {
      if (colourOf(layer, i) === null) continue;
      var x0 = box[4 * i] * t.scale - t.ox, x1 = box[4 * i + 2] * t.scale - t.ox;
      var y0 = box[4 * i + 1] * t.scale - t.oy, y1 = box[4 * i + 3] * t.scale - t.oy;
      if (point.x < x0 - bestD - shift || point.x > x1 + bestD + shift ||
          point.y < y0 - bestD - shift || point.y > y1 + bestD + shift) continue;
      var g = placed(i, t), nx = g.nx, ny = g.ny;
      for (var q = g.a; q < g.b; q++) {
        var d = distanceToSegment(point.x, point.y,
          world[2 * q] * t.scale - t.ox + nx, world[2 * q + 1] * t.scale - t.oy + ny,
          world[2 * q + 2] * t.scale - t.ox + nx, world[2 * q + 3] * t.scale - t.oy + ny);
        if (d < bestD) { bestD = d; best = i; }
      }
    }
    return best;
  }

  // ---- what a click on a segment tells ------------------------------------------------------
  function fmt(v, digits) {
    if (v === null || v === undefined) return "-";
    return (v / bands.factor).toFixed(digits === undefined ? bands.digits : digits);
  }

  function escapeHtml(text) {
    return String(text).replace(/[&<>"']/g, function (c) {
      return {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}[c];
    });
  }

  function trendChart(i) {
    var periods = [];
    for (var k = 0; k < layers.length; k++) {
      var l = layers[k];
      if (l.kind === "period" && l.mri[i] !== null) {
        periods.push({label: l.label, mri: l.mri[i], low: l.low[i], high: l.high[i],
                      band: l.band[i]});
      }
    }
    if (periods.length < 2) return "";
    var w = 220, h = 78, pad = 6, top = 14, lo = Infinity, hi = -Infinity;
    periods.forEach(function (p) {
      lo = Math.min(lo, p.low === null ? p.mri : p.low);
      hi = Math.max(hi, p.high === null ? p.mri : p.high);
    });
    if (hi - lo < 1e-9) { hi += 0.1; lo -= 0.1; }
    function x(k) { return pad + k * (w - 2 * pad) / (periods.length - 1); }
    function y(v) { return h - pad - (v - lo) / (hi - lo) * (h - pad - top); }
    var svg = '<svg class="roadss-trend" width="' + w + '" height="' + h + '">';
    var line = "";
    periods.forEach(function (p, k) {
      if (p.low !== null && p.high !== null) {
        svg += '<line x1="' + x(k) + '" x2="' + x(k) + '" y1="' + y(p.low) + '" y2="' +
          y(p.high) + '" stroke="#777" stroke-width="2"/>';
      }
      line += (k ? " L" : "M") + x(k).toFixed(1) + " " + y(p.mri).toFixed(1);
      if (periods.length <= 6) {
        svg += '<text x="' + x(k) + '" y="' + Math.max(9, y(p.high === null ? p.mri : p.high) - 3) +
          '" font-size="9" text-anchor="' + (k === 0 ? "start" : k === periods.length - 1 ? "end" :
          "middle") + '">' + fmt(p.mri) + "</text>";
      }
      svg += '<circle cx="' + x(k) + '" cy="' + y(p.mri) + '" r="3.5" fill="' +
        (p.band < 0 ? NO_VALUE : bands.colours[p.band]) + '" stroke="#333"><title>' +
        escapeHtml(p.label) + ": " + fmt(p.mri) + " " + bands.units + "</title></circle>";
    });
    svg += '<path d="' + line + '" fill="none" stroke="#333" stroke-width="1"/></svg>';
    return '<div class="roadss-trend-title">MRI per period (' + escapeHtml(periods[0].label) +
      " to " + escapeHtml(periods[periods.length - 1].label) + ")</div>" + svg;
  }

  function describe(i) {
    var line = segLine[i], layer = layers[current], u = " " + bands.units;
    var name = lines.name[line], kind = lines.functional_class[line];
    var rows = [
      ["road", escapeHtml(data.roads[lines.road[line]]) +
        (name >= 0 ? " (" + escapeHtml(data.names[name]) + ")" : "")],
      ["class", kind === 255 ? "unclassified" : escapeHtml(data.classes[kind])],
      ["segment", lines.segment[line] + ", direction " + (segDirection[i] > 0 ? "+1" : "-1")],
      ["chainage", lines.start[line].toFixed(0) + " - " + lines.end[line].toFixed(0) + " m"],
    ];
    if (layer.kind === "period") {
      var b = layer.band[i];
      rows.push(["period", escapeHtml(layer.label)]);
      rows.push(["MRI", '<span class="roadss-iri">' + fmt(layer.mri[i]) + "</span>" + u +
        " (95 % " + fmt(layer.low[i]) + " - " + fmt(layer.high[i]) + ")"]);
      rows.push(["IRI left, right", fmt(layer.left[i]) + ", " + fmt(layer.right[i]) + u]);
      rows.push(["band", b < 0 ? "no value" : escapeHtml(bands.names[b])]);
      rows.push(["passes", layer.passes[i] + ", vehicles " + layer.vehicles[i]]);
      rows.push(["ISO 8608 class", layer.road_class[i] === 255 ? "-" :
        "ABCDEFGH".charAt(layer.road_class[i])]);
    } else {
      rows.push(["change", escapeHtml(layer.label)]);
      rows.push(["MRI change", '<span class="roadss-iri">' + fmt(layer.change[i]) + "</span>" +
        u + " (95 % " + fmt(layer.low[i]) + " - " + fmt(layer.high[i]) + ")"]);
      rows.push(["relative", layer.relative[i] === null ? "-" :
        (100 * layer.relative[i]).toFixed(1) + " %"]);
      rows.push(["got worse", layer.worse[i] === 1 ? "yes" : layer.high[i] === null ?
        "cannot tell (a period with one pass: no interval)" : "no"]);
    }
    var html = '<table class="roadss-popup" data-segment="' + i + '">';
    rows.forEach(function (r) { html += "<tr><th>" + r[0] + "</th><td>" + r[1] + "</td></tr>"; });
    return html + "</table>" + trendChart(i);
  }

  var popup = L.popup({maxWidth: 320});
  function open(i, latlng) {
    popup.setLatLng(latlng).setContent(describe(i)).openOn(map);
  }
  map.on("click", function (e) {
    var i = nearest(e.containerPoint, 8);
    if (i >= 0) open(i, e.latlng);
  });

  // ---- legend, layer choice, search ---------------------------------------------------------
  var legend = L.control({position: "bottomright"});
  legend.onAdd = function () {
    this._div = L.DomUtil.create("div", "roadss-legend");
    L.DomEvent.disableClickPropagation(this._div);
    return this._div;
  };
  legend.update = function () {
    var layer = layers[current], html;
    if (layer.kind === "period") {
      html = "<b>MRI, " + escapeHtml(bands.units) + "</b>";
      bands.labels.forEach(function (text, b) {
        html += '<div class="roadss-band" data-colour="' + bands.colours[b] + '"><i style="background:' +
          bands.colours[b] + '"></i><span>' + escapeHtml(text) + "</span></div>";
      });
      html += '<div class="roadss-band" data-colour="' + NO_VALUE + '"><i style="background:' +
        NO_VALUE + '"></i><span>no value</span></div>';
      html += '<div class="roadss-band roadss-network"><i style="background:' + NETWORK +
        '"></i><span>no pass</span></div>';
    } else {
      html = "<b>MRI change, " + escapeHtml(layer.label) + "</b>";
      [["worse", "got worse (interval above 0, rise reached)"], ["better", "better (interval below 0)"],
       ["same", "no significant change"],
       ["open", "no interval (a period with one pass)"]].forEach(function (r) {
        html += '<div class="roadss-band" data-colour="' + CHANGE[r[0]] + '"><i style="background:' +
          CHANGE[r[0]] + '"></i><span>' + r[1] + "</span></div>";
      });
    }
    this._div.innerHTML = html;
  };
  legend.addTo(map);

  var panel = L.control({position: "topright"});
  panel.onAdd = function () {
    var div = L.DomUtil.create("div", "roadss-panel");
    L.DomEvent.disableClickPropagation(div);
    L.DomEvent.disableScrollPropagation(div);
    var options = layers.map(function (l, k) {
      return '<option value="' + k + '"' + (k === current ? " selected" : "") + ">" +
        escapeHtml(l.kind === "period" ? "period " + l.label : "change " + l.label) + "</option>";
    }).join("");
    div.innerHTML = '<div class="roadss-title">' + escapeHtml(data.title) + "</div>" +
      '<label>layer <select id="roadss-layer">' + options + "</select></label>" +
      '<form id="roadss-search"><input id="roadss-road" list="roadss-roads" ' +
      'placeholder="road id" autocomplete="off"><button type="submit">find</button></form>' +
      '<datalist id="roadss-roads"></datalist><div id="roadss-status"></div>';
    return div;
  };
  panel.addTo(map);
  (function () {
    var list = document.getElementById("roadss-roads"), html = "";
    var max = Math.min(data.roads.length, 5000); // a longer list slows typing more than it helps
    for (var r = 0; r < max; r++) html += '<option value="' + escapeHtml(data.roads[r]) + '">';
    list.innerHTML = html;
  })();

  function status(text) { document.getElementById("roadss-status").textContent = text; }
  function summary() {
    var layer = layers[current];
    status(drawnCount.toLocaleString("en") + " of " + layer.count.toLocaleString("en") +
      " segments on screen");
  }

  document.getElementById("roadss-layer").addEventListener("change", function (e) {
    current = Number(e.target.value);
    map.closePopup();
    legend.update();
    draw();
    summary();
  });

  function findRoad(id) {
    var r = data.roads.indexOf(id);
    if (r < 0) { // a road id typed in another case, if only one road has it
      var lower = id.toLowerCase(), found = [];
      data.roads.forEach(function (road, k) { if (road.toLowerCase() === lower) found.push(k); });
      if (found.length === 1) { r = found[0]; id = data.roads[r]; }
    }
    if (r < 0) { status("no road " + id + " in this store"); return false; }
    var members = [];
    var x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (var i = 0; i < nSeg; i++) {
      if (lines.road[segLine[i]] !== r) continue;
      members.push(i);
      x0 = Math.min(x0, box[4 * i]); y0 = Math.min(y0, box[4 * i + 1]);
      x1 = Math.max(x1, box[4 * i + 2]); y1 = Math.max(y1, box[4 * i + 3]);
    }
    highlighted = {road: id, members: members, path: function (t) {
      var p = new Path2D();
      members.forEach(function (i) {
        var g = placed(i, t);
        for (var q = g.a; q <= g.b; q++) {
          var x = world[2 * q] * t.scale - t.ox + g.nx, y = world[2 * q + 1] * t.scale - t.oy + g.ny;
          if (q === g.a) p.moveTo(x, y); else p.lineTo(x, y);
        }
      });
      return p;
    }};
    var crs = L.CRS.EPSG3857;
    map.fitBounds(L.latLngBounds(crs.pointToLatLng(L.point(x0, y1), 0),
                                 crs.pointToLatLng(L.point(x1, y0), 0)), {padding: [40, 40],
                                                                          maxZoom: 17});
    draw();
    status("road " + id + ": " + members.length + " segments (both directions)");
    return true;
  }
  document.getElementById("roadss-search").addEventListener("submit", function (e) {
    e.preventDefault();
    findRoad(document.getElementById("roadss-road").value.trim());
  });

  legend.update();
  draw();
  summary();
  map.on("moveend", summary);
  timings.ready = performance.now();

  // what the page's tests and benchmark read
  window.roadssMap = {
    map: map,
    segments: nSeg,
    layers: layers.map(function (l) { return {kind: l.kind, label: l.label, count: l.count}; }),
    drawn: function () { return drawnCount; },
    // segments drawn per colour (#rrggbb) in the last redraw
    colours: function () { return drawnColours; },
    firstDraw: function () { return firstDraw; },
    timings: timings,
    setLayer: function (k) {
      var select = document.getElementById("roadss-layer");
      select.value = String(k);
      select.dispatchEvent(new Event("change"));
    },
    // the container pixel of a point in the middle of segment i as drawn (its middle vertex pair)
    pixelOf: function (i) {
      var t = viewTransform(), g = placed(i, t), m = g.a + Math.floor((g.b - g.a) / 2);
      var mx = (world[2 * m] + world[2 * m + 2]) / 2 * t.scale - t.ox;
      var my = (world[2 * m + 1] + world[2 * m + 3]) / 2 * t.scale - t.oy;
      return {x: mx + g.nx, y: my + g.ny};
    },
    find: findRoad,
    // the index of a segment (road id, segment number, direction), or -1
    indexOf: function (road, segment, direction) {
      var r = data.roads.indexOf(road);
      for (var i = 0; i < nSeg; i++) {
        var line = segLine[i];
        if (lines.road[line] === r && lines.segment[line] === segment &&
            segDirection[i] === direction) return i;
      }
      return -1;
    },
    // the view centred on segment i at a zoom
    show: function (i, zoom) {
      var g = placed(i, viewTransform()), m = g.a + Math.floor((g.b - g.a) / 2);
      var point = L.point((world[2 * m] + world[2 * m + 2]) / 2, (world[2 * m + 1] + world[2 * m + 3]) / 2);
      map.setView(L.CRS.EPSG3857.pointToLatLng(point, 0), zoom);
    },
    nearest: function (x, y) { return nearest(L.point(x, y), 8); },
  };
}
