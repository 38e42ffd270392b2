// The console's panels drawn from API data: the live status, the last decision, a region's detail,
// the result of a finished mission; and the formatting they share. No state here: app.js owns it.

const $ = (id) => document.getElementById(id);

const FORMULAS = {
  phi2: "φ2 · best: the nearest neighbouring candidate, less what its frontier is worth",
  phi3: "φ3 · bestNeigh: through visited regions to the nearest candidate",
  phi4: "φ4 · bestHome: the cheapest way home",
  none: "nothing left that φ1 allows",
};
const TABLE_LABELS = {
  frontier_time_s: "Frontier time", planning_time_s: "Planning (MP) time", execution_time_s: "Execution time",
  regions_explored: "Regions explored", regions_infeasible: "Regions infeasible", volume_free_m3: "Free volume",
  volume_occupied_m3: "Occupied volume", volume_total_m3: "Total volume", exploration_time_s: "Exploration time",
};

// -- small helpers ------------------------------------------------------------------------------------
export function esc(text) {
  return String(text ?? "").replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c]));
}
export function fmtTime(s) {
  if (s === null || s === undefined) return "–";
  const m = Math.floor(s / 60), r = Math.floor(s % 60);
  return `${m}:${String(r).padStart(2, "0")}`;
}
export function fmtNum(v, unit = "", digits = 0) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (typeof v === "boolean") return v ? "yes" : "no";
  if (typeof v !== "number") return esc(v);
  return `${v.toFixed(digits)}${unit ? " " + unit : ""}`;
}
export function fmtMetric(key, v) {
  if (key.endsWith("_m3")) return fmtNum(v, "m³", 1);
  if (key.endsWith("_s")) return fmtNum(v, "s", 1);
  if (key === "coverage") return v === null || v === undefined ? "–" : `${(100 * v).toFixed(1)} %`;
  return fmtNum(v);
}

// -- rendering --------------------------------------------------------------------------------------
export function renderStatus(d, endurance) {
  const s = d.status || {};
  $("st-phase").textContent = d.state === "running" ? (s.phase || "starting") : d.state;
  $("st-phase").title = d.end_reason ? `ended: ${d.end_reason}` : "";
  $("st-time").textContent = fmtTime(s.time_s);
  $("st-battery").textContent = fmtNum(s.battery_remaining_s, "s");
  $("bar-battery").style.width = endurance && s.battery_remaining_s != null ? `${Math.max(0, Math.min(100, 100 * s.battery_remaining_s / endurance))}%` : "0";
  $("st-coverage").textContent = s.coverage == null ? "–" : `${(100 * s.coverage).toFixed(1)} %`;
  $("bar-coverage").style.width = s.coverage == null ? "0" : `${Math.min(100, 100 * s.coverage)}%`;
  $("st-volume").textContent = fmtNum(s.free_volume_m3, "m³");
  $("st-region").textContent = s.current_region || "–";
  const ended = d.state !== "running" && d.end_reason ? `ended: ${d.end_reason}. ` : "";
  $("st-message").textContent = d.error ? `${ended}error: ${d.error}` : `${ended}${s.message || ""}`;
}

export function regionWhy(decision, id) {
  const regions = decision && decision.explanation && (decision.explanation.regions || decision.explanation);
  return regions && typeof regions === "object" ? regions[id] : null;
}

export function renderDecision(dec) {
  const box = $("decision");
  if (!dec) { box.className = "decision muted"; box.textContent = "No decision yet."; return; }
  box.className = "decision";
  const why = regionWhy(dec, dec.chosen);
  const route = (dec.route || []).map((r) => `<span class="chip">${esc(r)}</span>`).join("→");
  const cost = dec.explanation && dec.explanation.cost_m != null ? ` · cost ${dec.explanation.cost_m.toFixed(1)} m` : "";
  box.innerHTML = `
    <div class="head"><span class="formula">${esc(dec.formula || "–")}</span>
      <span>${dec.chosen ? "chose <b>" + esc(dec.chosen) + "</b>" : "no region chosen"}</span>
      <span class="muted small">t = ${fmtTime(dec.time_s)}${cost}</span></div>
    <div class="muted small">${esc(FORMULAS[dec.formula] || "")}</div>
    ${route ? `<div>${route}</div>` : ""}
    ${why && why.sentence ? `<p class="why">${esc(why.sentence)}</p>` : ""}`;
}

// n: a graph node; decision: the graph's decision (its explanation when the node has none)
export function renderRegion(n, decision) {
  const p = n.predicates || {};
  const why = n.explanation || regionWhy(decision, n.id);
  const reasons = why && (why.reasons || (Array.isArray(why) ? why : null));
  const sentence = why && why.sentence;
  const chosen = n.chosen ? '<span class="chip ok">chosen</span>' : "";
  const rejected = reasons && reasons.some((r) => String(r).startsWith("rejected")) ? '<span class="chip bad">rejected</span>' : "";
  $("region-detail").className = "";
  $("region-detail").innerHTML = `
    <div class="head"><b>${esc(n.id)}</b> <span class="chip">${esc(n.type)}</span>
      <span class="chip" style="color:var(--${n.state})">${esc(n.state)}</span>${chosen}${rejected}</div>
    ${sentence ? `<p class="why">${esc(sentence)}</p>` : '<p class="why muted small">The last decision says nothing about this region.</p>'}
    ${reasons && reasons.length ? `<ul class="reasons">${reasons.map((r) => `<li>${esc(r)}</li>`).join("")}</ul>` : ""}
    <dl class="kv">
      <dt>exp</dt><dd>${esc(p.exp)}</dd><dt>vis</dt><dd>${esc(p.vis)}</dd><dt>gas</dt><dd>${esc(p.gas)}</dd>
      <dt>entrance</dt><dd>${fmtNum(p.entrance_width_m, "m", 2)}</dd><dt>volume</dt><dd>${fmtNum(p.volume_m3, "m³", 1)}</dd>
      <dt>conn</dt><dd>${(p.conn || []).map(esc).join(", ") || "–"}</dd>
      <dt>discovered</dt><dd>${fmtTime(p.discovered_time_s)}</dd><dt>explored</dt><dd>${p.explored_time_s == null ? "–" : fmtTime(p.explored_time_s)}</dd>
      ${p.derived && p.derived.length ? `<dt>derived</dt><dd class="mono">${p.derived.map(esc).join(" ")}</dd>` : ""}
    </dl>`;
}

export function renderReport(d) {
  const box = $("report");
  const m = d.metrics || {};
  const keys = Object.keys(TABLE_LABELS).filter((k) => m[k] !== undefined);
  const extra = ["coverage", "path_length_m", "planner_calls", "returned_home", "battery_left_s"].filter((k) => m[k] !== undefined);
  const links = Object.entries(d.downloads || {}).map(([name, url]) => `<a href="${esc(url)}" download>${esc(name)}</a>`).join("");
  box.className = "";
  box.innerHTML = `
    <div class="head"><span class="state ${esc(d.state)}">${esc(d.state)}</span> <span class="muted">${esc(d.end_reason || "")}</span></div>
    <dl class="kv">${[...keys, ...extra].map((k) => `<dt>${esc(TABLE_LABELS[k] || k.replaceAll("_", " "))}</dt><dd>${fmtMetric(k, m[k])}</dd>`).join("")}</dl>
    ${d.error ? `<p class="why" style="color:var(--bad)">${esc(d.error)}</p>` : ""}
    <div class="downloads">${links || '<span class="muted small">no files</span>'}</div>`;
}
