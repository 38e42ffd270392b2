// The mission console: wires the panels to the REST API and the live event stream.
import { api, getToken, setToken } from "./api.js";
import { drawCoverage } from "./chart.js";
import { GraphMap } from "./graphmap.js";
import { Operator } from "./operator.js";
import {
  esc, fmtNum, fmtTime, renderDecision, renderRegion as drawRegion, renderReport, renderStatus as drawStatus,
} from "./panels.js";
import { parseHash, Replay } from "./replay.js";

const $ = (id) => document.getElementById(id);
const state = {
  online: false, health: null, scenes: [], scene: null, followed: null, detail: null, graph: null,
  stream: null, graphDirty: true, polling: null, viserSet: false, selectedRegion: null, sceneShown: false,
  feed: null, replaying: false, historyTimer: null, pendingT: null, frame: null, interventions: [],
};

export function toast(message, kind = "info") {
  const node = document.createElement("div");
  node.className = `toast ${kind}`;
  node.textContent = message;
  $("toasts").appendChild(node);
  setTimeout(() => node.remove(), kind === "error" ? 8000 : 4000);
}
function fail(err) { toast(err.message || String(err), "error"); }

// -- server health ---------------------------------------------------------------------------------
async function checkHealth() {
  try {
    const h = await api.health();
    const wasOffline = !state.online;
    state.online = true;
    state.health = h;
    $("server-badge").textContent = "online";
    $("server-badge").className = "badge online";
    $("banner").classList.add("hidden");
    $("token-box").classList.toggle("hidden", !h.token_required);
    if (!state.viserSet) {
      setViser(h.viser_url);
      $("follow").classList.toggle("hidden", !h.viser_url);
      if (h.viser_url) api.camera().then((c) => showFollow(c.follow)).catch(() => {});
    }
    if (wasOffline) await onReconnect(h);
    openFeed();
  } catch (err) {
    state.online = false;
    $("server-badge").textContent = "offline";
    $("server-badge").className = "badge offline";
    const banner = $("banner");
    banner.textContent = "The console server cannot be reached; retrying every 2 s. Everything here reloads when it is back.";
    banner.classList.remove("hidden");
  }
}

function setViser(url) {
  const frame = $("viser");
  if (!url) { $("viser-note").classList.remove("hidden"); return; }
  const full = url.startsWith(":") ? `${location.protocol}//${location.hostname}${url}` : url;
  frame.src = full;
  state.viserSet = true;
  $("viser-note").classList.add("hidden");
}

async function onReconnect(h) {
  await loadScenes(h.default_scene);
  await loadHistory();
  const link = state.followed ? null : parseHash();
  if (link && !(h.mission_running && h.current_mission === link.mission)) { openLink(link); return; }
  const id = h.current_mission || (state.followed && state.followed);
  if (id) follow(id, h.mission_running);
}

// `#mission=ID&t=123`: that mission, replayed at that moment (a flying one is followed live)
function openLink(link) {
  state.pendingT = link.t === null ? 0 : link.t;
  if (state.followed === link.mission && replay.id === link.mission) {
    replay.seek(state.pendingT);
    state.pendingT = null;
    return;
  }
  follow(link.mission, false);
}

// -- the server-wide live feed ------------------------------------------------------------------------
// One stream for the whole server: every page hears that a mission started (wherever it was started),
// how it goes and that it ended, in the same order, so that two pages show the same state.
function openFeed() {
  if (state.feed) return;
  const feed = new EventSource("/api/feed");
  state.feed = feed;
  const on = (kind, handler) => feed.addEventListener(kind, (e) => handler(JSON.parse(e.data)));
  on("hello", onHello);
  on("mission", onMissionNotice);
  on("status", (n) => {
    if (n.id !== state.followed || state.replaying || !state.detail) return;
    state.detail.status = n.status;
    if (n.coverage && !state.detail.coverage_curve.some((p) => p[0] === n.coverage[0])) {
      state.detail.coverage_curve.push(n.coverage);
    }
    renderStatus(state.detail);
    drawCoverage($("coverage-chart"), state.detail.coverage_curve);
  });
  on("decision", (n) => { if (n.id === state.followed && !state.replaying) renderDecision(n.decision); });
  on("graph", (n) => { if (n.id === state.followed) { state.graphDirty = true; schedulePoll(); } });
  // an intervention taken by the mission on screen, live (the stream gives the floor plan its boxes)
  on("intervention", (n) => {
    if (n.id !== state.followed || state.replaying) return;
    toast(`operator: ${n.event.message}`, n.event.applied ? "ok" : "error");
    noteIntervention(n.event);
  });
}

function onHello(h) {
  if (state.health) { state.health.mission_running = h.mission_running; state.health.current_mission = h.current_mission; }
  scheduleHistory();
  if (h.mission && h.mission.state === "running") onMissionNotice(h.mission);
  else if (h.mission && (!state.followed || h.mission.id > state.followed) && !state.replaying && !parseHash()) {
    follow(h.mission.id, false);  // a newer mission started and ended before this page's feed was open
    updateButtons();
  } else updateButtons();
}

// A mission started elsewhere is followed at once unless this page is replaying one; its end, or any
// change of state, refreshes the history and, if it is the one on screen, the panels.
function onMissionNotice(m) {
  const running = m.state === "running";
  if (state.health) {
    state.health.mission_running = running;
    state.health.current_mission = running ? m.id : null;
  }
  scheduleHistory();
  if (running && m.id !== state.followed && !state.replaying) {
    follow(m.id, true);
  } else if (running && m.id !== state.followed) {
    toast(`mission ${m.id} started (${m.scene}); the page goes on replaying`, "info");
  } else if (m.id === state.followed) {
    schedulePoll();
  }
  updateButtons();
}

function schedulePoll() {
  clearTimeout(state.polling);
  state.polling = setTimeout(poll, 120);
}

function scheduleHistory() {
  clearTimeout(state.historyTimer);
  state.historyTimer = setTimeout(loadHistory, 150);
}

// -- scenes -----------------------------------------------------------------------------------------
async function loadScenes(preferred) {
  try {
    state.scenes = await api.scenes();
  } catch (err) { return fail(err); }
  const sel = $("scene-select");
  const keep = sel.value || preferred;
  sel.replaceChildren();
  for (const origin of ["bundled", "uploaded"]) {
    const group = document.createElement("optgroup");
    group.label = origin === "bundled" ? "Bundled scenes" : "Uploaded scenes";
    for (const s of state.scenes.filter((x) => x.origin === origin)) {
      const opt = document.createElement("option");
      opt.value = s.name;
      opt.textContent = s.name;
      group.appendChild(opt);
    }
    if (group.children.length) sel.appendChild(group);
  }
  const names = state.scenes.map((s) => s.name);
  sel.value = names.includes(keep) ? keep : (names.includes(preferred) ? preferred : names[0] || "");
  selectScene(sel.value);  // not awaited: its facts (ground truth) may take a while and hold nothing else up
}

async function selectScene(name) {
  if (!name) return;
  const summary = state.scenes.find((s) => s.name === name);
  renderPresets(summary ? summary.presets : []);
  $("scene-description").textContent = summary ? summary.description : "";
  const img = $("scene-preview");
  img.classList.add("hidden");
  $("preview-note").textContent = "loading preview…";
  $("preview-note").classList.remove("hidden");
  img.onload = () => { img.classList.remove("hidden"); $("preview-note").classList.add("hidden"); };
  img.onerror = () => { $("preview-note").textContent = "no preview available"; };
  img.src = `/api/scenes/${encodeURIComponent(name)}/preview.png`;
  $("scene-facts").innerHTML = "<dt>ground truth</dt><dd class='muted'>computing…</dd>";
  try {
    const d = await api.scene(name);
    if ($("scene-select").value !== name) return;
    state.scene = d;
    const size = d.bounds_max.map((v, i) => (v - d.bounds_min[i]).toFixed(0)).join(" × ");
    $("scene-facts").innerHTML = `
      <dt>extent</dt><dd>${size} m</dd>
      <dt>reachable free</dt><dd>${fmtNum(d.reachable_free_volume_m3, "m³")}</dd>
      <dt>feasible free</dt><dd>${fmtNum(d.feasible_free_volume_m3, "m³")}</dd>
      <dt>hazards</dt><dd>${d.hazards.length ? d.hazards.map((h) => esc(h.gas || h.vision)).join(", ") : "none"}</dd>
      <dt>endurance</dt><dd>${fmtNum(d.robot.endurance_s, "s")}</dd>`;
  } catch (err) {
    $("scene-facts").innerHTML = "";
    fail(err);
  }
}

function renderPresets(presets) {
  const sel = $("preset");
  sel.replaceChildren();
  for (const p of presets) {
    const opt = document.createElement("option");
    opt.value = p.name;
    opt.textContent = `${p.name} (${p.budget_s ? p.budget_s + " s" : "unlimited"})`;
    sel.appendChild(opt);
  }
  const battery = new Option("battery only (no budget)", "");
  const custom = new Option("custom budget…", "__custom");
  sel.append(battery, custom);
  $("budget-row").classList.toggle("hidden", sel.value !== "__custom");
}

async function uploadScene(files) {
  if (!files.length) return;
  try {
    const s = await api.uploadScene(files);
    toast(`scene ${s.name} uploaded`, "ok");
    await loadScenes(s.name);
    $("scene-select").value = s.name;
    await selectScene(s.name);
  } catch (err) { fail(err); }
  $("scene-upload").value = "";
}

// -- missions ---------------------------------------------------------------------------------------
async function startMission(ev) {
  ev.preventDefault();
  const preset = $("preset").value;
  const body = {
    scene: $("scene-select").value, strategy: $("strategy").value, seed: Number($("seed").value || 0),
    speed: Number($("speed").value),
  };
  if (preset === "__custom") body.budget_s = Number($("budget").value);
  else if (preset) body.preset = preset;
  $("start").disabled = true;
  try {
    const created = await api.start(body);
    toast(`mission ${created.id} started`, "ok");
    if (state.followed !== created.id) follow(created.id, true);
    scheduleHistory();
  } catch (err) {
    fail(err);
    updateButtons();
  }
}

async function control(action) {
  const id = state.followed;
  if (!id) return;
  try {
    const out = await api[action](id);
    toast(out.message, out.accepted ? "ok" : "info");
  } catch (err) { fail(err); }
}

function follow(id, running) {
  if (replay.id && replay.id !== id) replay.close();
  if (running) { replay.close(); state.pendingT = null; }
  state.followed = id;
  graphMap.zones = [];
  state.sceneShown = false;
  state.graphDirty = true;
  state.selectedRegion = null;
  $("mission-id").textContent = id;
  if (state.stream) state.stream.close();
  state.stream = null;
  if (running) openStream(id);
  poll();
}

// The operator's no-go boxes on the floor plan, from a mission's intervention events.
function setZones(events) {
  graphMap.zones = (events || []).filter((e) => e.action === "no_go" && e.applied && e.details)
    .map((e) => ({ name: e.details.name, min: e.details.min, max: e.details.max }));
}

// An intervention of the mission on screen, from its stream or the feed (whichever comes first).
function noteIntervention(item) {
  const key = (e) => `${e.time_s}|${e.action}|${e.message}`;
  if (state.interventions.some((e) => key(e) === key(item))) return;
  state.interventions.push(item);
  setZones(state.interventions);
  if (!state.replaying) drawGraph();
}

function openStream(id) {
  const stream = new EventSource(`/api/missions/${encodeURIComponent(id)}/events`);
  state.stream = stream;
  state.interventions = [];
  stream.addEventListener("intervention", (e) => noteIntervention(JSON.parse(e.data)));
  const dirty = () => { state.graphDirty = true; };
  for (const kind of ["region", "decision"]) stream.addEventListener(kind, dirty);
  stream.addEventListener("end", () => { state.graphDirty = true; setTimeout(poll, 300); });
  stream.addEventListener("close", () => { stream.close(); if (state.stream === stream) state.stream = null; poll(); });
}

async function poll() {
  clearTimeout(state.polling);
  const id = state.followed;
  if (!id) return;
  let running = false;
  try {
    const d = await api.mission(id);
    if (id !== state.followed) return;
    state.detail = d;
    running = d.state === "running";
    if (!state.sceneShown) { state.sceneShown = true; await showMission(d); }
    if (!state.replaying) {
      renderStatus(d);
      renderDecision(d.last_decision);
      drawCoverage($("coverage-chart"), d.coverage_curve);
      if (state.graphDirty || !running) {
        state.graphDirty = false;
        state.graph = await api.graph(id);
        drawGraph();
      }
    }
    if (!running) {
      renderReport(d);
      scheduleHistory();
      const t = state.pendingT;
      state.pendingT = null;
      if (id === state.followed && await replay.open(id, t) && !state.replaying) {
        setZones(replay.timeline.interventions);
        drawGraph();
      }
    } else if (replay.id) replay.close();
  } catch (err) {
    if (err.status === 404) { state.followed = null; fail(err); }
  }
  updateButtons();
  if (running) state.polling = setTimeout(poll, 1000);  // the feed asks for more at once when things change
}

// A mission followed from the history or started elsewhere (the API, another console) may fly another
// scene than the one selected: the Scene panel turns to it once, so its facts, the graph's floor plan
// and the battery bar (the scene's endurance) belong to the mission on screen; the Mission form takes
// its strategy, preset (or budget) and seed, so that Start flies it again unless the user changes them.
// The form is set before the scene's facts arrive (its ground truth may take a while to compute).
async function showMission(d) {
  const sel = $("scene-select");
  let facts = null;
  if (d.scene && sel.value !== d.scene && state.scenes.some((s) => s.name === d.scene)) {
    sel.value = d.scene;
    facts = selectScene(d.scene);  // renders the scene's presets at once, its facts later
  }
  if (d.strategy) $("strategy").value = d.strategy;
  if (d.seed != null) $("seed").value = d.seed;
  const presets = [...$("preset").options].map((o) => o.value);
  if (d.preset && presets.includes(d.preset)) $("preset").value = d.preset;
  else if (d.budget_s) { $("preset").value = "__custom"; $("budget").value = d.budget_s; }
  else $("preset").value = "";
  $("budget-row").classList.toggle("hidden", $("preset").value !== "__custom");
  if (facts) await facts;
}

// A replayed moment: the panels as they were then (the 3D view was drawn by the same request).
function renderFrame(frame, timeline) {
  state.frame = frame;
  renderStatus({ state: "running", status: frame.status || { time_s: frame.time_s } });
  $("st-message").textContent = `replay at ${fmtTime(frame.time_s)}${frame.status && frame.status.message ? " · " + frame.status.message : ""}`;
  renderDecision(frame.last_decision);
  setZones(frame.interventions);
  state.graph = frame.graph;
  drawGraph();
  drawCoverage($("coverage-chart"), frame.coverage_curve, { tMax: timeline.duration_s, cursor: frame.time_s });
}

function onEngage(engaged) {
  state.replaying = engaged;
  state.frame = null;
  if (!engaged) { state.graphDirty = true; poll(); }  // the mission's end again
  updateButtons();
}

function drawCoverage3() {
  if (state.replaying && state.frame && replay.timeline) {
    drawCoverage($("coverage-chart"), state.frame.coverage_curve, { tMax: replay.timeline.duration_s, cursor: state.frame.time_s });
  } else drawCoverage($("coverage-chart"), state.detail ? state.detail.coverage_curve : []);
}

function drawGraph() {
  const scene = state.scene && state.detail && state.scene.name === state.detail.scene ? state.scene : null;
  graphMap.draw(state.graph, scene);
  if (state.selectedRegion) {
    const n = state.graph && state.graph.nodes.find((x) => x.id === state.selectedRegion);
    if (n) renderRegion(n);
  }
}

function renderStatus(d) {
  drawStatus(d, state.scene ? state.scene.robot.endurance_s : null);
}

function renderRegion(n) {
  state.selectedRegion = n.id;
  operator.update();
  drawRegion(n, state.graph && state.graph.decision);
}

function updateButtons() {
  const running = !!(state.detail && state.detail.state === "running" && state.detail.id === state.followed);
  const busy = state.health && state.health.mission_running;
  $("start").disabled = running || (busy && !state.detail) || !state.online;
  $("abort").disabled = !running;
  $("recall").disabled = !running;
  const badge = $("mission-badge");
  badge.textContent = running ? `flying · ${state.followed}` : "no mission flying";
  badge.className = `badge ${running ? "running" : "idle"}`;
  badge.title = state.replaying ? `replaying ${state.followed}` : "";
  operator.update();
}

// -- history ----------------------------------------------------------------------------------------
let historyAsked = 0;
async function loadHistory() {
  const asked = ++historyAsked;
  let rows;
  try { rows = await api.missions(); } catch (err) { return; }
  if (asked !== historyAsked) return;  // a later answer is on its way: this one may be older
  const body = $("history").querySelector("tbody");
  body.replaceChildren();
  for (const r of rows) {
    const tr = document.createElement("tr");
    tr.dataset.id = r.id;
    if (r.id === state.followed) tr.classList.add("selected");
    const cov = r.metrics && r.metrics.coverage != null ? `${Math.round(100 * r.metrics.coverage)}%` : "–";
    const started = new Date(r.created_at * 1000).toLocaleTimeString([], { hour: "2-digit", minute: "2-digit", hour12: false });
    tr.title = `${r.id} · seed ${r.seed} · ${r.preset || (r.budget_s ? r.budget_s + " s budget" : "no budget")}`;
    tr.innerHTML = `<td class="mono">${esc(started)}</td><td>${esc(r.scene)}</td><td>${esc(r.strategy)}</td>
      <td><span class="state ${esc(r.state)}">${esc(r.state)}</span></td><td class="num">${cov}</td>`;
    tr.addEventListener("click", () => follow(r.id, r.state === "running"));
    body.appendChild(tr);
  }
  if (!rows.length) body.innerHTML = '<tr><td colspan="5" class="muted">No missions yet.</td></tr>';
}

// -- wiring -----------------------------------------------------------------------------------------
const graphMap = new GraphMap($("graph-map"), (n) => renderRegion(n));
const operator = new Operator({
  mission: () => (state.detail && state.detail.state === "running" && state.detail.id === state.followed && !state.replaying
    ? state.followed : null),
  scene: () => (state.scene && state.detail && state.scene.name === state.detail.scene ? state.scene : state.scene),
  selectedRegion: () => (state.selectedRegion && state.graph ? state.graph.nodes.find((x) => x.id === state.selectedRegion) || null : null),
  graphMap, toast, fail,
});
const replay = new Replay(
  { bar: $("timeline"), play: $("tl-play"), speed: $("tl-speed"), scrub: $("tl-scrub"), marks: $("tl-marks"),
    time: $("tl-time"), torn: $("tl-torn"), leave: $("tl-leave") },
  { onFrame: renderFrame, onEngage, use3d: () => !!(state.health && state.health.viser_url && !state.health.mission_running) });

$("scene-select").addEventListener("change", (e) => selectScene(e.target.value));
$("scene-upload").addEventListener("change", (e) => uploadScene([...e.target.files]));
$("preset").addEventListener("change", (e) => $("budget-row").classList.toggle("hidden", e.target.value !== "__custom"));
$("mission-form").addEventListener("submit", startMission);
$("abort").addEventListener("click", () => control("abort"));
$("recall").addEventListener("click", () => control("recall"));
$("history-refresh").addEventListener("click", loadHistory);
$("token").value = getToken();
$("token").addEventListener("change", (e) => setToken(e.target.value.trim()));
window.addEventListener("resize", () => { drawGraph(); drawCoverage3(); replay.drawMarks(); });
window.addEventListener("hashchange", () => { const link = parseHash(); if (link && state.online) openLink(link); });
$("fullsize").addEventListener("click", () => setFullSize(!document.body.classList.contains("full3d")));
document.addEventListener("keydown", (e) => {
  if (e.key === "Escape" && document.body.classList.contains("full3d")) setFullSize(false);
});
$("follow").addEventListener("click", async () => {
  const want = $("follow").getAttribute("aria-pressed") !== "true";
  try { showFollow((await api.setFollow(want)).follow); } catch (err) { fail(err); }
});

// The 3D view over the whole page below the top bar (the timeline stays under it); Esc leaves.
function setFullSize(on) {
  document.body.classList.toggle("full3d", on);
  replay.drawMarks();
  $("fullsize").setAttribute("aria-pressed", String(on));
  $("fullsize").textContent = on ? "⤡ Leave full size" : "⤢ Full size";
}

function showFollow(on) {
  $("follow").setAttribute("aria-pressed", String(on));
  $("follow").classList.toggle("on", on);
}

drawCoverage($("coverage-chart"), []);
graphMap.draw(null);
checkHealth();
setInterval(checkHealth, 2000);
