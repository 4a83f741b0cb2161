"""The landscape explorer: one self-contained, offline HTML page (docs/landscape.md).

Sliders choose the wing angles theta_L and theta_R on a grid (by default every 5 deg from 0 to
the robot's ``theta_wing_max``). For each pair of angles the page shows the pitch-roll
potential-energy landscape as a heat map, with the upside-down start minimum, the saddle, the
minimax path to upright and the barrier's value, and a 3D view of the robot's shape at those
angles (its body box and wing shells, drawn by a small script on a canvas; drag to turn it).

Everything is computed here, in Python, by :func:`selfright.models.landscape.energy_landscape`
on a coarse grid (5 deg by default), and embedded in the page: heights quantised to 8 bits per
landscape (the barrier itself is stored exactly), paths as grid indices. The page loads
nothing from the network.
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from selfright.geometry.morphology import Morphology
from selfright.geometry.shape import body_box_corners, total_com, wing_pose, wing_shell_mesh
from selfright.models import landscape
from selfright.units import DEG

STEP = 5.0 * DEG
"""Default wing-angle step of the sliders (rad)."""
RESOLUTION = 5.0 * DEG
"""Default landscape grid step (rad): 72 x 72 cells, a page of about 2 MB."""
MESH = (9, 5)
"""Samples (along, around) of each wing shell in the 3D view."""


@dataclass(frozen=True)
class ExplorerData:
    """Every landscape of the explorer, on its wing-angle grid (SI units, rad).

    Attributes
    ----------
    name : str
        The morphology's name.
    theta : ndarray, shape (k,)
        Wing angles of the sliders (rad), from 0 to theta_wing_max.
    resolution : float
        Landscape grid step (rad).
    landscapes : list of list of Landscape
        ``landscapes[i][j]`` at theta_L = theta[i], theta_R = theta[j].
    wings : dict of str to ndarray
        ``"left"``/``"right"``: shell vertices at each angle, shape (k, n_psi * n_phi, 3) (m).
    body : ndarray, shape (8, 3)
        Body box corners (m).
    morphology : Morphology
        The robot.
    """

    name: str
    theta: np.ndarray
    resolution: float
    landscapes: list[list[landscape.Landscape]]
    wings: dict[str, np.ndarray]
    body: np.ndarray
    morphology: Morphology

    def barrier(self, i: int, j: int) -> float:
        """The barrier (m) at slider positions ``i`` (theta_L) and ``j`` (theta_R).

        Parameters
        ----------
        i, j : int
            Indices into :attr:`theta`.
        """
        return float(self.landscapes[i][j].barrier)


def wing_angles(theta_max: float, step: float = STEP) -> np.ndarray:
    """0, step, 2 step, ... and ``theta_max`` itself (rad), shape (k,).

    Parameters
    ----------
    theta_max : float
        The joint limit (rad), > 0.
    step : float
        Grid step (rad), > 0.
    """
    n = int(math.floor(theta_max / step + 1e-9))
    out = list(step * np.arange(n + 1))
    if theta_max - out[-1] > 1e-9:
        out.append(theta_max)
    return np.minimum(np.array(out), theta_max)


def explorer_data(
    m: Morphology, step: float = STEP, resolution: float = RESOLUTION, progress: bool = False
) -> ExplorerData:
    """Compute every landscape of the explorer of ``m``.

    Parameters
    ----------
    m : Morphology
        The robot.
    step : float
        Wing-angle step of the sliders (rad), in (0, theta_wing_max].
    resolution : float
        Landscape grid step (rad), dividing 90 deg, at most 30 deg.
    progress : bool
        Show a progress bar on a terminal.
    """
    from selfright.errors import check_range
    from selfright.progress import track

    check_range("step", step, 0.0, m.theta_wing_max, lo_open=True, unit="rad")
    landscape.check_resolution(resolution)
    theta = wing_angles(m.theta_wing_max, step)
    cells = [(i, j) for i in range(theta.size) for j in range(theta.size)]
    grid: list[list[landscape.Landscape]] = [[] for _ in theta]
    for i, j in track(cells, "explorer landscapes", enabled=progress, unit="landscapes"):
        shape = landscape.robot_shape(m, float(theta[i]), float(theta[j]))
        grid[i].append(landscape.energy_landscape(shape, resolution=resolution))
    wings = {}
    for side in ("left", "right"):
        v, _ = wing_shell_mesh(m, side, *MESH)
        posed = []
        for t in theta:
            R, d = wing_pose(m, side, float(t))
            posed.append(v @ R.T + d)
        wings[side] = np.array(posed)
    return ExplorerData(m.name, theta, resolution, grid, wings, body_box_corners(m), m)


def _cell(angle: np.ndarray, n: int, res: float) -> np.ndarray:
    """Grid index of angles (rad) on [-pi, pi) of ``n`` cells of ``res``."""
    return np.round((np.asarray(angle) + math.pi) / res).astype(int) % n


def page_data(data: ExplorerData) -> dict[str, object]:
    """The data the page embeds: JSON-ready, heights quantised, angles in degrees.

    Parameters
    ----------
    data : ExplorerData
        The computed landscapes.
    """
    n = data.landscapes[0][0].z_com.shape[0]
    res = data.resolution
    heights = bytearray()
    cells = []
    for i, row in enumerate(data.landscapes):
        for j, ls in enumerate(row):
            z = ls.z_com
            lo, hi = float(z.min()), float(z.max())
            q = np.round((z - lo) / max(hi - lo, 1e-300) * 255.0).astype(np.uint8)
            heights.extend(q.tobytes())
            path = np.column_stack([_cell(ls.path[:, 0], n, res), _cell(ls.path[:, 1], n, res)])
            com = total_com(data.morphology, float(data.theta[i]), float(data.theta[j]))
            cells.append(
                {
                    "z_min_m": lo,
                    "z_max_m": hi,
                    "barrier_m": float(ls.barrier),
                    "start": [int(v) for v in _cell(ls.start[:2], n, res)],
                    "saddle": [int(v) for v in _cell(ls.saddle[:2], n, res)],
                    "path": path.tolist(),
                    "heading_change_deg": float(ls.heading_change / DEG),
                    "com_m": [float(c) for c in com],
                }
            )
    return {
        "name": data.name,
        "theta_deg": [round(float(t / DEG), 6) for t in data.theta],
        "resolution_deg": round(res / DEG, 9),
        "n": n,
        "heights": base64.b64encode(bytes(heights)).decode(),
        "cells": cells,
        "body_m": data.body.tolist(),
        "mesh": list(MESH),
        "wings_m": {k: np.round(v, 6).tolist() for k, v in data.wings.items()},
    }


def explorer_html(data: ExplorerData) -> str:
    """The explorer page: HTML with its data and script inline, no network access.

    Parameters
    ----------
    data : ExplorerData
        The computed landscapes.
    """
    doc = json.dumps(page_data(data), separators=(",", ":")).replace("</", "<\\/")
    title = data.name.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return (
        _TEMPLATE.replace("__TITLE__", title)
        .replace("__STYLE__", _STYLE)
        .replace("__SCRIPT__", _SCRIPT)
        .replace("__DATA__", doc)
    )


def write_explorer(data: ExplorerData, path: str | Path) -> Path:
    """Write the explorer page of ``data`` to ``path`` whole (a temporary file renamed).

    Parameters
    ----------
    data : ExplorerData
        The computed landscapes.
    path : str or Path
        The HTML file; its folder must exist.
    """
    from selfright.atomic import write_atomic

    return write_atomic(Path(path), explorer_html(data).encode("utf-8"))


_STYLE = """
body{font-family:sans-serif;margin:1em;max-width:72em}
#panels{display:flex;flex-wrap:wrap;gap:1.5em}
#panels>div{width:440px}
canvas{border:1px solid #999;background:#fff}
label{display:inline-block;min-width:12em}
.value{font-weight:bold}
#barrier{font-size:1.2em;font-weight:bold}
.legend{font-size:0.85em;color:#333}
"""

_TEMPLATE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>selfright explorer: __TITLE__</title>
<style>__STYLE__</style></head>
<body>
<h1>Landscape explorer: __TITLE__</h1>
<p>
<label for="theta-left">theta_L = <span class="value" id="theta-left-value"></span> deg</label>
<input type="range" id="theta-left" min="0" step="1" value="0"><br>
<label for="theta-right">theta_R = <span class="value" id="theta-right-value"></span> deg</label>
<input type="range" id="theta-right" min="0" step="1" value="0">
</p>
<p>Barrier from upside down to upright: <span id="barrier"></span>
&nbsp; heading change along the path: <span id="heading"></span></p>
<div id="panels">
<div><canvas id="landscape" width="432" height="432"></canvas>
<div class="legend">CoM height over body pitch (vertical, -180 to 180 deg) and roll (horizontal,
-180 to 180 deg); dark is low. Circle: start (upside down); cross: saddle; white line: minimax
path; star: upright (0, 0). Lowest to highest: <span id="z-range"></span>.</div></div>
<div><canvas id="shape" width="432" height="432"></canvas>
<div class="legend">The robot in its body frame (x forward, y left, z dorsal), drag to turn.
Grey: body box; blue: left wing; red: right wing; black dot: CoM.</div></div>
</div>
<script id="explorer-data" type="application/json">__DATA__</script>
<script>__SCRIPT__</script>
</body></html>
"""

_SCRIPT = r"""
(function(){
const D = JSON.parse(document.getElementById('explorer-data').textContent);
const raw = atob(D.heights); const H = new Uint8Array(raw.length);
for (let k = 0; k < raw.length; k++) H[k] = raw.charCodeAt(k);
const n = D.n, k = D.theta_deg.length;
const L = document.getElementById('theta-left'), R = document.getElementById('theta-right');
L.max = R.max = String(k - 1);
const stops = [[68,1,84],[59,82,139],[33,145,140],[94,201,98],[253,231,37]];
function colour(v){ const x = v / 255 * (stops.length - 1), i = Math.min(Math.floor(x), stops.length - 2), f = x - i;
  const a = stops[i], b = stops[i + 1];
  return 'rgb(' + [0,1,2].map(c => Math.round(a[c] + f * (b[c] - a[c]))).join(',') + ')'; }
let view = {az: -0.9, el: 0.45};
function drawLandscape(i, j){
  const c = document.getElementById('landscape'), g = c.getContext('2d'), s = c.width / n;
  const off = (i * k + j) * n * n, cell = D.cells[i * k + j];
  for (let p = 0; p < n; p++) for (let r = 0; r < n; r++) {
    g.fillStyle = colour(H[off + p * n + r]);
    g.fillRect(r * s, (n - 1 - p) * s, s + 0.5, s + 0.5); }
  const xy = q => [(q[1] + 0.5) * s, (n - 1 - q[0] + 0.5) * s];
  g.strokeStyle = 'white'; g.lineWidth = 2; g.beginPath();
  let last = null;
  for (const q of cell.path) { const [x, y] = xy(q);
    if (last && (Math.abs(q[0] - last[0]) > n / 2 || Math.abs(q[1] - last[1]) > n / 2)) g.moveTo(x, y);
    else if (last) g.lineTo(x, y); else g.moveTo(x, y);
    last = q; }
  g.stroke();
  const [sx, sy] = xy(cell.start); g.fillStyle = 'white'; g.strokeStyle = 'black'; g.lineWidth = 1.5;
  g.beginPath(); g.arc(sx, sy, 6, 0, 2 * Math.PI); g.fill(); g.stroke();
  const [cx, cy] = xy(cell.saddle); g.strokeStyle = 'red'; g.lineWidth = 3; g.beginPath();
  g.moveTo(cx - 6, cy - 6); g.lineTo(cx + 6, cy + 6); g.moveTo(cx + 6, cy - 6); g.lineTo(cx - 6, cy + 6); g.stroke();
  const [ux, uy] = xy([n / 2, n / 2]); g.fillStyle = 'yellow'; g.strokeStyle = 'black'; g.lineWidth = 1;
  g.beginPath(); for (let t = 0; t < 10; t++) { const a = Math.PI / 5 * t - Math.PI / 2, rr = t % 2 ? 3 : 8;
    g.lineTo(ux + rr * Math.cos(a), uy + rr * Math.sin(a)); } g.closePath(); g.fill(); g.stroke();
}
function project(p, scale, cx, cy){
  const ca = Math.cos(view.az), sa = Math.sin(view.az), ce = Math.cos(view.el), se = Math.sin(view.el);
  const x1 = ca * p[0] - sa * p[1], y1 = sa * p[0] + ca * p[1];
  return [cx + scale * y1, cy - scale * (ce * p[2] - se * x1)];
}
function drawShape(i, j){
  const c = document.getElementById('shape'), g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const all = D.body_m.concat(D.wings_m.left[i], D.wings_m.right[j]);
  let ext = 0; const mid = [0, 0, 0];
  for (const p of all) for (let a = 0; a < 3; a++) mid[a] += p[a] / all.length;
  for (const p of all) ext = Math.max(ext, Math.hypot(p[0] - mid[0], p[1] - mid[1], p[2] - mid[2]));
  const scale = 0.45 * c.width / ext, P = q => project([q[0] - mid[0], q[1] - mid[1], q[2] - mid[2]], scale, c.width / 2, c.height / 2);
  const line = (a, b) => { const u = P(a), v = P(b); g.moveTo(u[0], u[1]); g.lineTo(v[0], v[1]); };
  g.strokeStyle = '#777'; g.lineWidth = 1.5; g.beginPath();
  const B = D.body_m;
  for (let a = 0; a < 8; a++) for (let b = a + 1; b < 8; b++) if ([1,2,4].includes(a ^ b)) line(B[a], B[b]);
  g.stroke();
  const [np_, nf] = D.mesh;
  for (const [side, idx, col] of [['left', i, '#1f77b4'], ['right', j, '#d62728']]) {
    const V = D.wings_m[side][idx]; g.strokeStyle = col; g.lineWidth = 1; g.beginPath();
    for (let a = 0; a < np_; a++) for (let b = 0; b < nf; b++) {
      if (a + 1 < np_) line(V[a * nf + b], V[(a + 1) * nf + b]);
      if (b + 1 < nf) line(V[a * nf + b], V[a * nf + b + 1]); }
    g.stroke(); }
  const com = P(D.cells[i * k + j].com_m); g.fillStyle = 'black'; g.beginPath(); g.arc(com[0], com[1], 4, 0, 2 * Math.PI); g.fill();
}
function update(){
  const i = Number(L.value), j = Number(R.value), cell = D.cells[i * k + j];
  document.getElementById('theta-left-value').textContent = D.theta_deg[i];
  document.getElementById('theta-right-value').textContent = D.theta_deg[j];
  const b = document.getElementById('barrier');
  b.dataset.barrierM = String(cell.barrier_m);
  b.dataset.thetaLeftDeg = String(D.theta_deg[i]); b.dataset.thetaRightDeg = String(D.theta_deg[j]);
  b.textContent = (cell.barrier_m * 1000).toFixed(3) + ' mm';
  document.getElementById('heading').textContent = cell.heading_change_deg.toFixed(1) + ' deg';
  document.getElementById('z-range').textContent = (cell.z_min_m * 100).toFixed(2) + ' to ' + (cell.z_max_m * 100).toFixed(2) + ' cm';
  drawLandscape(i, j); drawShape(i, j);
}
L.addEventListener('input', update); R.addEventListener('input', update);
const sc = document.getElementById('shape'); let drag = null;
sc.addEventListener('mousedown', e => { drag = [e.clientX, e.clientY]; });
window.addEventListener('mouseup', () => { drag = null; });
window.addEventListener('mousemove', e => { if (!drag) return;
  view.az += (e.clientX - drag[0]) * 0.01; view.el = Math.max(-1.5, Math.min(1.5, view.el + (e.clientY - drag[1]) * 0.01));
  drag = [e.clientX, e.clientY]; update(); });
update();
})();
"""
