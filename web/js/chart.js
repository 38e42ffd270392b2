// Coverage over simulated time as inline SVG (no library).

import { svgEl as el } from "./svg.js";

function niceStep(span, target) {
  const raw = span / target;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * mag >= raw) return m * mag;
  return 10 * mag;
}

// curve: [[time_s, coverage 0..1], ...]; opts.tMax: the time axis' length (a replay's duration),
// opts.cursor: a moment to mark with a vertical line (the replay's)
// The frame of a coverage chart in `svg` (at least minW x minH): the grid and the coverage ticks;
// returns the scales x(t), y(coverage) and the plot box {m, w, h} for the caller's time ticks and curves.
export function coverageFrame(svg, tMax, minW, minH) {
  const box = svg.getBoundingClientRect();
  const W = Math.max(minW, box.width), H = Math.max(minH, box.height);
  svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
  svg.replaceChildren();
  const m = { l: 38, r: 10, t: 10, b: 24 };
  const w = W - m.l - m.r, h = H - m.t - m.b;
  const x = (t) => m.l + (t / tMax) * w;
  const y = (c) => m.t + (1 - Math.min(1, Math.max(0, c))) * h;
  for (const c of [0, 0.25, 0.5, 0.75, 1]) {
    el("line", { x1: m.l, x2: m.l + w, y1: y(c), y2: y(c), class: "grid" }, svg);
    el("text", { x: m.l - 6, y: y(c) + 3, "text-anchor": "end", class: "tick" }, svg).textContent = `${Math.round(c * 100)}%`;
  }
  return { x, y, m, w, h };
}

export function drawCoverage(svg, curve, opts = {}) {
  const tMax = Math.max(10, opts.tMax || 0, ...curve.map((p) => p[0]));
  const { x, y, m, w, h } = coverageFrame(svg, tMax, 200, 140);
  const step = niceStep(tMax, 5);
  for (let t = 0; t <= tMax + 1e-9; t += step) {
    el("text", { x: x(t), y: m.t + h + 15, "text-anchor": "middle", class: "tick" }, svg).textContent = `${Math.round(t)}s`;
  }
  el("line", { x1: m.l, x2: m.l + w, y1: m.t + h, y2: m.t + h, class: "axis" }, svg);
  el("line", { x1: m.l, x2: m.l, y1: m.t, y2: m.t + h, class: "axis" }, svg);
  if (opts.cursor != null) el("line", { x1: x(opts.cursor), x2: x(opts.cursor), y1: m.t, y2: m.t + h, class: "cursor" }, svg);
  if (!curve.length) {
    el("text", { x: m.l + w / 2, y: m.t + h / 2, "text-anchor": "middle", class: "empty" }, svg).textContent = "no coverage data yet";
    return;
  }
  const pts = [[0, curve[0][1] > 0 ? 0 : curve[0][1]], ...curve];
  const d = pts.map((p, i) => `${i ? "L" : "M"}${x(p[0]).toFixed(1)},${y(p[1]).toFixed(1)}`).join("");
  el("path", { d: `${d}L${x(pts[pts.length - 1][0]).toFixed(1)},${y(0)}L${x(0)},${y(0)}Z`, class: "area" }, svg);
  el("path", { d, class: "curve" }, svg);
  const last = curve[curve.length - 1];
  el("circle", { cx: x(last[0]), cy: y(last[1]), r: 3, fill: "#3cc878" }, svg);
}
