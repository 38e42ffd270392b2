// The Bench page: pick a results store, show its Table I, missions and figures, and lay two missions'
// coverage curves and tracks side by side. Reads /api/bench only.

import { coverageFrame } from "./chart.js";
import { esc } from "./panels.js";
import { svgEl as el } from "./svg.js";

const $ = (id) => document.getElementById(id);
const state = { store: null, missions: [], picks: { a: null, b: null }, details: { a: null, b: null } };

function num(v, digits = 0) {
  return v === null || v === undefined ? "–" : Number(v).toFixed(digits);
}
async function get(path) {
  const response = await fetch(path, { cache: "no-store" });
  const data = await response.json().catch(() => null);
  if (!response.ok) throw new Error((data && data.detail) || `${response.status} ${response.statusText}`);
  return data;
}
function banner(message) {
  const box = $("bench-banner");
  box.textContent = message || "";
  box.classList.toggle("hidden", !message);
}
function label(m) {
  return `${m.scene} · ${m.strategy} · ${m.budget} · seed ${m.seed}`;
}

async function loadStores() {
  const stores = await get("/api/bench/stores");
  const select = $("store-select");
  select.replaceChildren(...stores.map((s) => {
    const option = document.createElement("option");
    option.value = s.name;
    option.textContent = `${s.name} (${s.missions} missions${s.failed ? `, ${s.failed} failed` : ""})`;
    return option;
  }));
  if (!stores.length) {
    $("store-badge").textContent = "no store in the bench folder";
    $("figures").textContent = "Run `explorer bench --out DATA_DIR/bench/NAME` to make one.";
    return;
  }
  const wanted = new URLSearchParams(location.search).get("store");
  select.value = stores.some((s) => s.name === wanted) ? wanted : stores[0].name;
  await showStore(select.value);
}

async function showStore(name) {
  banner("");
  const detail = await get(`/api/bench/stores/${encodeURIComponent(name)}`);
  state.store = name;
  state.missions = detail.missions;
  state.picks = { a: null, b: null };
  state.details = { a: null, b: null };
  $("store-badge").textContent = name;
  $("store-badge").className = "badge online";
  $("store-version").textContent = `code ${detail.code_version}`;
  $("bench-table").querySelector("tbody").innerHTML = detail.table.map((r) => `<tr>
    <td title="${esc(r.label)}">${esc(r.label)}</td><td>${esc(r.strategy)}</td><td class="num">${r.missions}</td>
    <td class="num">${r.failed}</td><td class="num">${r.home}</td><td class="num">${num(r.coverage, 2)}</td>
    <td class="num">${num(r.exploration_time_s)}</td><td class="num">${num(r.volume_free_m3)}</td>
    <td class="num">${num(r.path_length_m)}</td><td class="num">${num(r.path_over_oracle, 2)}</td>
    <td class="num">${num(r.time_over_oracle, 2)}</td></tr>`).join("");
  $("missions-count").textContent = `${detail.missions.length} in the store`;
  $("missions").querySelector("tbody").innerHTML = detail.missions.map((m, i) => `<tr data-index="${i}" class="${m.status === "ok" ? "" : "failed"}">
    <td><input type="radio" name="pick-a" value="${i}" aria-label="A: ${esc(label(m))}" ${m.status === "ok" ? "" : "disabled"}></td>
    <td><input type="radio" name="pick-b" value="${i}" aria-label="B: ${esc(label(m))}" ${m.status === "ok" ? "" : "disabled"}></td>
    <td title="${esc(m.scene)}">${esc(m.scene)}</td><td>${esc(m.strategy)}</td><td>${esc(m.budget)}</td><td class="num">${m.seed}</td>
    <td title="${esc(m.error || "")}">${esc(m.status)}</td><td class="num">${num(m.coverage, 2)}</td>
    <td class="num">${num(m.exploration_time_s)}</td><td class="num">${num(m.path_over_oracle, 2)}</td>
    <td title="${esc(m.end_reason || "")}">${esc(m.end_reason || "")}</td></tr>`).join("");
  drawCompare();
  await showFigures(name);
}

async function showFigures(name) {
  const box = $("figures");
  box.textContent = "making the figures…";
  const names = await get(`/api/bench/stores/${encodeURIComponent(name)}/figures`);
  if (state.store !== name) return;
  box.classList.remove("muted");
  box.replaceChildren(...names.map((figure) => {
    const fig = document.createElement("figure");
    const img = document.createElement("img");
    img.src = `/api/bench/stores/${encodeURIComponent(name)}/figures/${encodeURIComponent(figure)}`;
    img.alt = figure;
    const caption = document.createElement("figcaption");
    caption.textContent = figure;
    fig.append(img, caption);
    return fig;
  }));
}

async function pick(which, index) {
  const m = state.missions[index];
  state.picks[which] = index;
  $(`pick-${which}`).textContent = `${which.toUpperCase()}: ${label(m)}`;
  for (const row of $("missions").querySelectorAll("tbody tr")) {
    row.classList.toggle(`pick-${which}`, Number(row.dataset.index) === index);
  }
  const detail = await get(`/api/bench/stores/${encodeURIComponent(state.store)}/missions/${m.key}`);
  if (state.picks[which] !== index) return;
  state.details[which] = detail;
  drawCompare();
}

function drawCompare() {
  const { a, b } = state.details;
  drawCurves($("compare-curves"), [["a", a], ["b", b]].filter(([, d]) => d));
  const tracks = [a, b].filter(Boolean).flatMap((d) => d.track);
  const bounds = tracks.length ? {
    x0: Math.min(...tracks.map((p) => p[1])), x1: Math.max(...tracks.map((p) => p[1])),
    y0: Math.min(...tracks.map((p) => p[2])), y1: Math.max(...tracks.map((p) => p[2])),
  } : null;
  drawTrack($("track-a"), a, "a", bounds);
  drawTrack($("track-b"), b, "b", bounds);
  $("compare-panel").dataset.ready = [a ? "a" : "", b ? "b" : ""].join("");
}

function drawCurves(svg, picked) {
  const tMax = Math.max(10, ...picked.flatMap(([, d]) => d.curve.map((p) => p[0])));
  const { x, y, m, w, h } = coverageFrame(svg, tMax, 300, 160);
  for (const t of [0, tMax / 2, tMax]) {
    el("text", { x: x(t), y: m.t + h + 15, "text-anchor": "middle", class: "tick" }, svg).textContent = `${Math.round(t)}s`;
  }
  if (!picked.length) {
    el("text", { x: m.l + w / 2, y: m.t + h / 2, "text-anchor": "middle", class: "empty" }, svg).textContent = "pick two missions";
    return;
  }
  for (const [which, d] of picked) {
    const path = d.curve.map((p, i) => `${i ? "L" : "M"}${x(p[0]).toFixed(1)},${y(p[1]).toFixed(1)}`).join("");
    el("path", { d: path, class: `curve-${which}` }, svg);
  }
}

function drawTrack(svg, detail, which, bounds) {
  const box = svg.getBoundingClientRect();
  const W = Math.max(200, box.width), H = Math.max(160, box.height);
  svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
  svg.replaceChildren();
  if (!detail || !detail.track.length || !bounds) {
    el("text", { x: W / 2, y: H / 2, "text-anchor": "middle", class: "empty" }, svg).textContent = detail ? "no track" : `pick ${which.toUpperCase()}`;
    return;
  }
  const pad = 12;
  const span = Math.max(bounds.x1 - bounds.x0, bounds.y1 - bounds.y0, 1);
  const scale = Math.min((W - 2 * pad) / span, (H - 2 * pad) / span);
  const px = (v) => pad + (v - bounds.x0) * scale;
  const py = (v) => H - pad - (v - bounds.y0) * scale;
  const d = detail.track.map((p, i) => `${i ? "L" : "M"}${px(p[1]).toFixed(1)},${py(p[2]).toFixed(1)}`).join("");
  el("path", { d, class: `path-${which}` }, svg);
  const home = detail.track[0];
  el("circle", { cx: px(home[1]), cy: py(home[2]), r: 4, class: "home" }, svg);
  el("text", { x: W - pad, y: pad, "text-anchor": "end", class: "tick" }, svg).textContent = `${span.toFixed(0)} m across`;
}

$("store-select").addEventListener("change", (e) => showStore(e.target.value).catch((err) => banner(err.message)));
$("missions").addEventListener("change", (e) => {
  if (e.target.name === "pick-a") pick("a", Number(e.target.value)).catch((err) => banner(err.message));
  if (e.target.name === "pick-b") pick("b", Number(e.target.value)).catch((err) => banner(err.message));
});
window.addEventListener("resize", drawCompare);
loadStores().catch((err) => banner(err.message));
