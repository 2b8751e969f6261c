"""The 3-D gamut view as HTML: a canvas, the surfaces as JSON and a small inline renderer.

No library, no file and no request from the network: the script below projects the
surfaces with a rotation (orthographic), sorts the reference's quads and the display's
wireframe segments back to front (painter's algorithm) and draws them on a 2-D canvas;
dragging with the mouse (or a finger: pointer events) turns the view, the arrow keys too.
The reference's quads are filled with their own colour (CIELAB → sRGB, the matrix from
colour-science, sent with the data), translucent.

:func:`view3d_fragment` is the ``<figure>`` the verification report embeds;
:func:`render_view3d_page` the page ``calib gamut --view3d FILE.html`` writes.
"""

from __future__ import annotations

import json
from html import escape

import numpy as np

from calib.gamut.view3d import DEFAULT_ANGLE, LabSurface

__all__ = ["render_view3d_page", "view3d_fragment"]

_SCRIPT = """
(function (id) {
  var canvas = document.getElementById(id);
  var data = JSON.parse(document.getElementById(id + "-data").textContent);
  var n = data.n, az = data.angle[0] * Math.PI / 180, el = data.angle[1] * Math.PI / 180;
  function points(flat) {
    var out = [];
    for (var i = 0; i < flat.length; i += 3) out.push([flat[i + 1], flat[i + 2], flat[i] - 50]);
    return out;
  }
  var ref = points(data.reference.Lab), disp = points(data.display.Lab);
  function at(f, i, j) { return (f * n + i) * n + j; }
  var quads = [], edges = [];
  for (var f = 0; f < 6; f++) for (var i = 0; i < n; i++) for (var j = 0; j < n; j++) {
    if (i < n - 1 && j < n - 1) {
      quads.push([at(f, i, j), at(f, i + 1, j), at(f, i + 1, j + 1), at(f, i, j + 1)]);
    }
    if (i < n - 1) edges.push([at(f, i, j), at(f, i + 1, j)]);
    if (j < n - 1) edges.push([at(f, i, j), at(f, i, j + 1)]);
  }
  var M = data.XYZ_to_sRGB;
  function finv(t) { return t > 6 / 29 ? t * t * t : 3 * (6 / 29) * (6 / 29) * (t - 4 / 29); }
  function encode(c) {
    c = Math.min(1, Math.max(0, c));
    return Math.round(255 * (c <= 0.0031308 ? 12.92 * c : 1.055 * Math.pow(c, 1 / 2.4) - 0.055));
  }
  var colours = quads.map(function (q) {
    var a = 0, b = 0, L = 0;
    q.forEach(function (k) { a += ref[k][0] / 4; b += ref[k][1] / 4; L += ref[k][2] / 4 + 12.5; });
    var fy = (L + 16) / 116;
    var XYZ = [data.white[0] * finv(fy + a / 500), finv(fy), data.white[2] * finv(fy - b / 200)];
    var rgb = M.map(function (row) {
      return encode(row[0] * XYZ[0] + row[1] * XYZ[1] + row[2] * XYZ[2]);
    });
    return "rgb(" + rgb.join(",") + ")";
  });
  var axes = [[[-128, 0, -50], [128, 0, -50], "a*"], [[0, -128, -50], [0, 128, -50], "b*"],
              [[0, 0, -50], [0, 0, 50], "L*"]];
  function draw() {
    var w = canvas.clientWidth || 600, h = Math.round(w * 0.8), dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
    canvas.style.height = h + "px";
    var ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, w, h);
    var ca = Math.cos(az), sa = Math.sin(az), ce = Math.cos(el), se = Math.sin(el);
    var s = Math.min(w, h) / 290;
    function project(p) {
      var x = p[0] * ca - p[1] * sa, y = p[0] * sa + p[1] * ca, z = p[2];
      return [w / 2 + s * x, h / 2 + 10 - s * (z * ce + y * se), y * ce - z * se];
    }
    ctx.lineWidth = 1; ctx.strokeStyle = "#9aa4b1"; ctx.fillStyle = "#5b6674";
    ctx.font = "12px sans-serif";
    axes.forEach(function (axis) {
      var p = project(axis[0]), q = project(axis[1]);
      ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
      ctx.fillText(axis[2], q[0] + 4, q[1] - 4);
    });
    var P = ref.map(project), Q = disp.map(project), items = [];
    quads.forEach(function (q, k) {
      items.push([(P[q[0]][2] + P[q[1]][2] + P[q[2]][2] + P[q[3]][2]) / 4, 0, k]);
    });
    edges.forEach(function (e, k) { items.push([(Q[e[0]][2] + Q[e[1]][2]) / 2, 1, k]); });
    items.sort(function (u, v) { return v[0] - u[0]; });
    items.forEach(function (item) {
      ctx.beginPath();
      if (item[1] === 0) {
        var q = quads[item[2]];
        ctx.moveTo(P[q[0]][0], P[q[0]][1]);
        for (var c = 1; c < 4; c++) ctx.lineTo(P[q[c]][0], P[q[c]][1]);
        ctx.closePath(); ctx.globalAlpha = 0.32; ctx.fillStyle = colours[item[2]]; ctx.fill();
      } else {
        var e = edges[item[2]];
        ctx.moveTo(Q[e[0]][0], Q[e[0]][1]); ctx.lineTo(Q[e[1]][0], Q[e[1]][1]);
        ctx.globalAlpha = 0.85; ctx.strokeStyle = "#1d232b"; ctx.stroke();
      }
    });
    ctx.globalAlpha = 1; ctx.fillStyle = "#1d232b"; ctx.font = "13px sans-serif";
    ctx.fillText("solid: " + data.reference.title, 10, 18);
    ctx.fillText("wireframe: " + data.display.title, 10, 36);
    ctx.fillStyle = "#5b6674"; ctx.font = "12px sans-serif";
    ctx.fillText("drag to turn", 10, h - 10);
    var degrees = [az, el].map(function (r) { return Math.round(r * 180 / Math.PI); });
    canvas.setAttribute("data-angle", degrees.join(","));
  }
  var drag = null;
  canvas.addEventListener("pointerdown", function (e) {
    drag = [e.clientX, e.clientY, az, el]; e.preventDefault();
  });
  window.addEventListener("pointermove", function (e) {
    if (!drag) return;
    az = drag[2] + (e.clientX - drag[0]) * 0.01;
    el = Math.max(-1.55, Math.min(1.55, drag[3] + (e.clientY - drag[1]) * 0.01));
    draw();
  });
  window.addEventListener("pointerup", function () { drag = null; });
  canvas.addEventListener("keydown", function (e) {
    var turn = {ArrowLeft: [-0.1, 0], ArrowRight: [0.1, 0], ArrowUp: [0, -0.1],
                ArrowDown: [0, 0.1]}[e.key];
    if (!turn) return;
    az += turn[0]; el = Math.max(-1.55, Math.min(1.55, el + turn[1])); draw(); e.preventDefault();
  });
  window.addEventListener("resize", draw);
  draw();
})
"""

_PAGE_CSS = (
    "body{margin:0;font-family:system-ui,sans-serif;color:#1d232b}"
    "main{max-width:820px;margin:0 auto;padding:16px}h1{font-size:1.3rem}"
    "figure{margin:0}figcaption{color:#5b6674;font-size:.9rem}"
)


def _data(display: LabSurface, reference: LabSurface, angle: tuple[float, float]) -> str:
    import colour

    from calib.colorimetry import D50_XYZ

    space = colour.RGB_COLOURSPACES["sRGB"]
    adaptation = colour.adaptation.matrix_chromatic_adaptation_VonKries(
        np.asarray(D50_XYZ), colour.xy_to_XYZ(space.whitepoint), transform="Bradford"
    )
    XYZ_to_sRGB = np.asarray(space.matrix_XYZ_to_RGB) @ adaptation

    def flat(surface: LabSurface) -> list[float]:
        return np.round(surface.Lab.reshape(-1), 1).tolist()

    data = {
        "n": int(display.Lab.shape[1]),
        "angle": [float(angle[0]), float(angle[1])],
        "white": np.asarray(D50_XYZ, dtype=float).tolist(),
        "XYZ_to_sRGB": np.round(XYZ_to_sRGB, 6).tolist(),
        "reference": {"title": reference.title, "Lab": flat(reference)},
        "display": {"title": display.title, "Lab": flat(display)},
    }
    # inside <script>: no "</" can end it early, no "<!--" can open a comment
    return json.dumps(data, separators=(",", ":"), ensure_ascii=True).replace("<", "\\u003c")


def view3d_fragment(
    display: LabSurface,
    reference: LabSurface,
    element_id: str = "gamut3d",
    angle: tuple[float, float] = DEFAULT_ANGLE,
) -> str:
    """Return the ``<figure>`` of the 3-D view: canvas, data and script, self-contained."""
    if display.Lab.shape != reference.Lab.shape:
        raise ValueError("the display and reference surfaces must be sampled alike")
    label = f"{display.title} against {reference.title} in CIELAB, drag to turn"
    return (
        f'<figure class="view3d"><canvas id="{element_id}" tabindex="0" role="img" '
        f'aria-label="{escape(label)}" style="width:100%;max-width:760px;display:block;'
        'touch-action:none;cursor:grab"></canvas>'
        f"<figcaption>CIELAB D50, relative colorimetric: {escape(reference.title)} as the "
        f"translucent solid, {escape(display.title)} as the wireframe. Drag (or the arrow "
        "keys) to turn it.</figcaption>"
        f'<script type="application/json" id="{element_id}-data">'
        f"{_data(display, reference, angle)}</script>"
        f"<script>{_SCRIPT.strip()}({json.dumps(element_id)});</script>"
        "<noscript>The 3-D view needs JavaScript.</noscript></figure>"
    )


def render_view3d_page(
    display: LabSurface, reference: LabSurface, angle: tuple[float, float] = DEFAULT_ANGLE
) -> str:
    """Return the standalone page of the 3-D view."""
    title = f"Gamut of {display.title} against {reference.title}"
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)}</title><style>{_PAGE_CSS}</style></head>"
        f"<body><main><h1>{escape(title)}</h1>"
        f"{view3d_fragment(display, reference, angle=angle)}</main></body></html>\n"
    )
