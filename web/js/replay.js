// Replay of a recorded mission on a timeline: play, pause, speed, scrub, the marks of its decisions,
// phase changes, interventions and end. Each moment is one request (the 3D view is drawn there too
// when this server has one); the panels draw the answer with the same code as a live moment. At most
// one request is in flight: a scrub that outruns the server shows the latest position asked for.
import { api } from "./api.js";

const FRAME_PERIOD_MS = 250;  // how often playback asks for a new moment
const MARK_GAP_PX = 6;
const MARK_WEIGHT = ["intervention", "end", "decision", "phase"];
const MARK_LABELS = { decision: "decision", phase: "phase change", intervention: "operator", end: "end" };

function fmt(s) {
  const m = Math.floor(s / 60), r = Math.floor(s % 60);
  return `${m}:${String(r).padStart(2, "0")}`;
}

export class Replay {
  // els: {bar, play, speed, scrub, marks, time, torn, leave}; onFrame(frame), onEngage(engaged),
  // use3d(): whether to draw the moment in the 3D view as well
  constructor(els, { onFrame, onEngage, use3d }) {
    Object.assign(this, { els, onFrame, onEngage, use3d });
    this.id = null;
    this.timeline = null;
    this.t = 0;
    this.engaged = false;  // the user took the timeline: the panels show its moment, not the end
    this.playing = false;
    this.inflight = false;
    this.wanted = null;
    this.timer = null;
    this.hashAt = 0;
    els.play.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    els.scrub.addEventListener("input", () => this.seek(Number(els.scrub.value), { keepPlaying: true }));
    els.scrub.addEventListener("change", () => this.writeHash());
    els.leave.addEventListener("click", () => this.disengage());
    els.speed.addEventListener("change", () => { this.lastWall = performance.now(); });
  }

  // The timeline of a finished mission; false when it has no recording. `t`: open at this moment
  // (a deep link), else at its end without taking over the panels.
  async open(id, t = null) {
    if (this.id === id && this.timeline) {
      if (t !== null) this.seek(t);
      return true;
    }
    this.close();
    this.id = id;
    let timeline;
    try { timeline = await api.timeline(id); } catch (err) {
      if (this.id === id) this.id = null;
      return false;
    }
    if (this.id !== id) return false;
    this.timeline = timeline;
    const { scrub, bar, torn } = this.els;
    scrub.max = String(timeline.duration_s);
    bar.classList.remove("hidden");
    bar.dataset.mission = id;
    torn.classList.toggle("hidden", !timeline.torn);
    this.drawMarks();
    if (t !== null) this.seek(t);
    else { this.t = timeline.duration_s; this.showTime(); }
    return true;
  }

  close() {
    this.pause();
    if (this.engaged) this.disengage(false);
    this.id = null;
    this.timeline = null;
    this.els.bar.classList.add("hidden");
    delete this.els.bar.dataset.mission;
  }

  // One tick a moment: marks closer than MARK_GAP_PX on the track share it (its title lists them all,
  // its colour is the weightiest kind's), so that none hides another. Drawn again when the page resizes.
  drawMarks() {
    if (!this.timeline) return;
    const box = this.els.marks;
    box.replaceChildren();
    const d = this.timeline.duration_s || 1;
    const near = (d * MARK_GAP_PX) / Math.max(box.clientWidth, 100);
    const groups = [];
    for (const m of this.timeline.marks) {
      const last = groups[groups.length - 1];
      if (last && m.time_s - last[0].time_s <= near) last.push(m);
      else groups.push([m]);
    }
    for (const group of groups) {
      const first = group[0];
      const kind = MARK_WEIGHT.find((k) => group.some((m) => m.kind === k)) || first.kind;
      const tick = document.createElement("button");
      tick.type = "button";
      tick.className = `mark ${kind}`;
      tick.style.left = `${(100 * first.time_s) / d}%`;
      tick.title = group.map((m) => `${fmt(m.time_s)} · ${MARK_LABELS[m.kind] || m.kind}: ${m.label}`).join("\n");
      tick.dataset.t = String(first.time_s);
      tick.dataset.count = String(group.length);
      tick.addEventListener("click", () => { this.seek(first.time_s); this.writeHash(); });
      box.appendChild(tick);
    }
  }

  engage() {
    if (this.engaged) return;
    this.engaged = true;
    this.els.leave.classList.remove("hidden");
    this.els.bar.classList.add("engaged");
    this.onEngage(true);
  }

  disengage(notify = true) {
    this.pause();
    this.engaged = false;
    this.els.leave.classList.add("hidden");
    this.els.bar.classList.remove("engaged");
    if (location.hash.includes("mission=")) history.replaceState(null, "", location.pathname + location.search);
    if (notify) this.onEngage(false);
  }

  seek(t, { keepPlaying = false } = {}) {
    if (!this.timeline) return;
    if (!keepPlaying) this.pause();
    this.engage();
    this.t = Math.max(0, Math.min(this.timeline.duration_s, Number(t) || 0));
    this.showTime();
    this.request(this.t);
  }

  play() {
    if (!this.timeline) return;
    this.engage();
    if (this.t >= this.timeline.duration_s - 1e-6) this.t = 0;  // from the start again
    this.playing = true;
    this.els.play.textContent = "❚❚";
    this.els.play.title = "pause";
    this.lastWall = performance.now();
    this.tick();
  }

  pause() {
    const was = this.playing;
    this.playing = false;
    clearTimeout(this.timer);
    this.els.play.textContent = "▶";
    this.els.play.title = "play";
    if (was) this.writeHash();
  }

  async tick() {
    if (!this.playing) return;
    const now = performance.now();
    this.t = Math.min(this.timeline.duration_s, this.t + ((now - this.lastWall) / 1000) * Number(this.els.speed.value));
    this.lastWall = now;
    this.showTime();
    await this.request(this.t);
    if (now - this.hashAt > 1000) this.writeHash();
    if (this.t >= this.timeline.duration_s) { this.pause(); return; }
    if (this.playing) this.timer = setTimeout(() => this.tick(), Math.max(0, FRAME_PERIOD_MS - (performance.now() - now)));
  }

  showTime() {
    const d = this.timeline ? this.timeline.duration_s : 0;
    this.els.scrub.value = String(this.t);
    this.els.time.textContent = `${fmt(this.t)} / ${fmt(d)}`;
    this.els.bar.dataset.t = this.t.toFixed(1);
  }

  writeHash() {
    if (!this.id || !this.engaged) return;
    this.hashAt = performance.now();
    history.replaceState(null, "", `#mission=${encodeURIComponent(this.id)}&t=${Math.round(this.t)}`);
  }

  // One moment from the server; while one is on its way, only the latest asked for is kept.
  async request(t) {
    if (this.inflight) { this.wanted = t; return; }
    this.inflight = true;
    const id = this.id;
    try {
      let frame;
      if (this.use3d()) {
        try { frame = await api.showReplay(id, t); } catch (err) {
          if (![401, 403, 404, 409].includes(err.status)) throw err;
          frame = await api.frame(id, t);  // the 3D view is busy with a live mission, or not ours
        }
      } else frame = await api.frame(id, t);
      if (id === this.id && this.engaged) this.onFrame(frame, this.timeline);
    } catch (err) {
      this.pause();
    } finally {
      this.inflight = false;
    }
    if (this.wanted !== null) {
      const next = this.wanted;
      this.wanted = null;
      await this.request(next);
    }
  }
}

// `#mission=ID&t=123` -> {mission, t} (t null when absent), or null
export function parseHash(hash = location.hash) {
  const params = new URLSearchParams(hash.replace(/^#/, ""));
  const mission = params.get("mission");
  if (!mission) return null;
  const t = params.has("t") ? Number(params.get("t")) : null;
  return { mission, t: Number.isFinite(t) ? t : null };
}
