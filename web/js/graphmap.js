// The semantic graph seen from above: regions at their (x, y) centroids, conn edges, colours by
// state; the route of the last decision highlighted; a click selects a region.

import { svgEl as el } from "./svg.js";

const COLOURS = { current: "#ffc400", explored: "#3cc878", unexplored: "#5096ff", infeasible: "#eb4646" };


export class GraphMap {
  constructor(svg, onSelect) {
    this.svg = svg;
    this.onSelect = onSelect;
    this.selected = null;
    this.view = null;
    this.extent = null;
    this.zones = [];  // the operator's no-go boxes: [{name, min: [x, y, z], max: [x, y, z]}]
    this.toWorld = null;
    this.drawing = null;
    svg.addEventListener("pointerdown", (e) => this.dragStart(e));
    svg.addEventListener("pointermove", (e) => this.dragMove(e));
    svg.addEventListener("pointerup", (e) => this.dragEnd(e));
  }

  // Draw mode: the next drag on the floor plan is a box; onBox({min: [x, y], max: [x, y]}) in metres.
  startDrawing(onBox) {
    this.drawing = { onBox, from: null, rect: null };
    this.svg.classList.add("drawing");
  }

  stopDrawing() {
    if (this.drawing && this.drawing.rect) this.drawing.rect.remove();
    this.drawing = null;
    this.svg.classList.remove("drawing");
  }

  svgPoint(e) {
    const box = this.svg.getBoundingClientRect();
    const vb = this.svg.viewBox.baseVal;
    return [((e.clientX - box.left) * vb.width) / box.width, ((e.clientY - box.top) * vb.height) / box.height];
  }

  dragStart(e) {
    if (!this.drawing || !this.toWorld) return;
    e.preventDefault();
    this.svg.setPointerCapture(e.pointerId);
    this.drawing.from = this.svgPoint(e);
    this.drawing.rect = el("rect", { class: "zone drawing-rect", x: this.drawing.from[0], y: this.drawing.from[1], width: 0, height: 0 }, this.svg);
  }

  dragMove(e) {
    const d = this.drawing;
    if (!d || !d.from) return;
    const [x, y] = this.svgPoint(e);
    d.rect.setAttribute("x", Math.min(x, d.from[0]));
    d.rect.setAttribute("y", Math.min(y, d.from[1]));
    d.rect.setAttribute("width", Math.abs(x - d.from[0]));
    d.rect.setAttribute("height", Math.abs(y - d.from[1]));
  }

  dragEnd(e) {
    const d = this.drawing;
    if (!d || !d.from) return;
    const a = this.toWorld(...d.from), b = this.toWorld(...this.svgPoint(e));
    const onBox = d.onBox;
    this.stopDrawing();
    onBox({ min: [Math.min(a[0], b[0]), Math.min(a[1], b[1])], max: [Math.max(a[0], b[0]), Math.max(a[1], b[1])] });
  }

  select(id) {
    this.selected = id;
    this.draw(this.view);
  }

  // view: GraphOut from /api/missions/{id}/graph; scene: SceneDetail (bounds) or null
  draw(view, scene) {
    this.view = view;
    if (scene) this.extent = { min: scene.bounds_min, max: scene.bounds_max };
    const svg = this.svg;
    const box = svg.getBoundingClientRect();
    const W = Math.max(200, box.width), H = Math.max(140, box.height);
    svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
    svg.replaceChildren();
    const nodes = view ? view.nodes : [];
    if (!nodes.length) {
      el("text", { x: W / 2, y: H / 2, "text-anchor": "middle", class: "empty" }, svg).textContent =
        view ? "no regions known yet" : "start a mission or pick one from the history";
      return;
    }
    const xs = nodes.map((n) => n.position[0]), ys = nodes.map((n) => n.position[1]);
    let x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
    if (this.extent) {
      x0 = Math.min(x0, this.extent.min[0]); x1 = Math.max(x1, this.extent.max[0]);
      y0 = Math.min(y0, this.extent.min[1]); y1 = Math.max(y1, this.extent.max[1]);
    }
    const pad = 26;
    const span = Math.max(x1 - x0, y1 - y0, 1);
    const s = Math.min((W - 2 * pad) / Math.max(x1 - x0, span * 0.2), (H - 2 * pad) / Math.max(y1 - y0, span * 0.2));
    const ox = (W - (x1 - x0) * s) / 2, oy = (H - (y1 - y0) * s) / 2;
    const px = (x) => ox + (x - x0) * s;
    const py = (y) => H - (oy + (y - y0) * s); // north up
    this.toWorld = (sx, sy) => [x0 + (sx - ox) / s, y0 + (H - sy - oy) / s];
    for (const z of this.zones) {
      const zx = px(z.min[0]), zy = py(z.max[1]);
      const zone = el("rect", { x: zx, y: zy, width: Math.max(2, px(z.max[0]) - zx), height: Math.max(2, py(z.min[1]) - zy), class: "zone" }, svg);
      el("title", {}, zone).textContent = `no-go box ${z.name}`;
      el("text", { x: zx + 3, y: zy + 11, class: "zone-label" }, svg).textContent = z.name;
    }
    const where = Object.fromEntries(nodes.map((n) => [n.id, [px(n.position[0]), py(n.position[1])]]));
    const route = (view.decision && view.decision.route) || [];
    const onRoute = new Set(route.slice(1).map((r, i) => [route[i], r].sort().join("|")));
    for (const e of view.edges) {
      const a = where[e.source], b = where[e.target];
      if (!a || !b) continue;
      const cls = onRoute.has([e.source, e.target].sort().join("|")) ? "edge route" : "edge";
      el("line", { x1: a[0], y1: a[1], x2: b[0], y2: b[1], class: cls }, svg);
    }
    for (const n of nodes) {
      const [cx, cy] = where[n.id];
      const r = n.type === "void" ? 10 : n.type === "entry" ? 5 : 7;
      if (n.id === view.robot_region) el("circle", { cx, cy, r: r + 5, class: "robot" }, svg);
      const classes = ["node"];
      if (n.chosen) classes.push("chosen");
      if (n.id === this.selected) classes.push("selected");
      const shape = n.type === "entry"
        ? el("rect", { x: cx - r, y: cy - r, width: 2 * r, height: 2 * r, rx: 2 }, svg)
        : el("circle", { cx, cy, r }, svg);
      shape.setAttribute("class", classes.join(" "));
      shape.setAttribute("fill", COLOURS[n.state] || "#888");
      shape.setAttribute("data-region", n.id);
      shape.setAttribute("tabindex", "0");
      const title = el("title", {}, shape);
      title.textContent = `${n.label} (${n.state})`;
      shape.addEventListener("click", () => { this.selected = n.id; this.onSelect(n); this.draw(this.view); });
      el("text", { x: cx + r + 3, y: cy + 4, class: "label" }, svg).textContent = n.id;
    }
  }
}
