// The operator's interventions in the flying mission: a no-go box (drawn on the graph's floor plan or
// typed in), a new budget, "explore this region next" (the Region panel's button), and the rules
// (viewed and changed in a dialog; clingo's error is shown with its line, which is selected).
import { api } from "./api.js";

const $ = (id) => document.getElementById(id);

export class Operator {
  // ctx: { mission(): the flying mission's id or null, scene(): SceneDetail or null,
  //        selectedRegion(): {id, state} or null, graphMap, toast(msg, kind), fail(err) }
  constructor(ctx) {
    this.ctx = ctx;
    $("op-nogo").addEventListener("click", () => this.openNoGo());
    $("op-budget").addEventListener("click", () => this.openBudget());
    $("op-rules").addEventListener("click", () => this.openRules());
    $("op-prefer").addEventListener("click", () => this.prefer());
    $("nogo-draw").addEventListener("click", () => this.draw());
    $("nogo-dialog").addEventListener("close", () => { if ($("nogo-dialog").returnValue === "send") this.sendNoGo(); });
    $("budget-dialog").addEventListener("close", () => { if ($("budget-dialog").returnValue === "send") this.sendBudget(); });
    $("rules-form").addEventListener("submit", (e) => {
      if (e.submitter && e.submitter.value === "send") { e.preventDefault(); this.sendRules(); }
    });
  }

  // Buttons follow the mission: the interventions need a flying one; the rules can be seen any time.
  update() {
    const flying = !!this.ctx.mission();
    $("op-nogo").disabled = !flying;
    $("op-budget").disabled = !flying;
    const region = this.ctx.selectedRegion();
    $("op-prefer").classList.toggle("hidden", !(flying && region && region.state !== "explored"));
  }

  openNoGo(box = null) {
    const scene = this.ctx.scene();
    const lo = box ? box.min : scene ? scene.bounds_min : [0, 0, 0];
    const hi = box ? box.max : scene ? scene.bounds_max : [1, 1, 1];
    const z0 = scene ? scene.bounds_min[2] : 0, z1 = scene ? scene.bounds_max[2] : 3;
    const set = (id, v) => { $(id).value = Number(v).toFixed(1); };
    if (box || !$("nogo-min-x").value) {
      set("nogo-min-x", lo[0]); set("nogo-min-y", lo[1]); set("nogo-min-z", box ? z0 : lo[2]);
      set("nogo-max-x", hi[0]); set("nogo-max-y", hi[1]); set("nogo-max-z", box ? z1 : hi[2]);
    }
    $("nogo-dialog").showModal();
  }

  // Close the dialog, let the user drag a box on the floor plan (the whole height of the scene), reopen.
  draw() {
    $("nogo-dialog").close("draw");
    this.ctx.toast("drag the no-go box on the semantic graph's floor plan", "info");
    document.getElementById("graph-map").scrollIntoView({ block: "nearest" });
    this.ctx.graphMap.startDrawing((box) => this.openNoGo(box));
  }

  async sendNoGo() {
    const id = this.ctx.mission();
    if (!id) return;
    const v = (k) => Number($(k).value);
    const body = { action: "no_go", min: [v("nogo-min-x"), v("nogo-min-y"), v("nogo-min-z")],
                   max: [v("nogo-max-x"), v("nogo-max-y"), v("nogo-max-z")] };
    if ($("nogo-name").value.trim()) body.name = $("nogo-name").value.trim();
    await this.send(id, body);
  }

  openBudget() {
    const scene = this.ctx.scene();
    if (!$("budget-value").value && scene) $("budget-value").value = Math.round(scene.robot.endurance_s);
    $("budget-dialog").showModal();
  }

  async sendBudget() {
    const id = this.ctx.mission();
    if (id) await this.send(id, { action: "budget", budget_s: Number($("budget-value").value) });
  }

  async prefer() {
    const id = this.ctx.mission(), region = this.ctx.selectedRegion();
    if (id && region) await this.send(id, { action: "prefer", region: region.id });
  }

  async send(id, body) {
    try {
      const out = await api.intervene(id, body);
      this.ctx.toast(out.message, out.accepted ? "ok" : "info");
    } catch (err) { this.ctx.fail(err); }
  }

  async openRules() {
    $("rules-error").classList.add("hidden");
    try {
      const r = await api.rules();
      $("rules-text").value = r.source;
      $("rules-state").textContent = r.custom ? "changed from the console" : "rules.lp as shipped";
    } catch (err) { return this.ctx.fail(err); }
    $("rules-dialog").showModal();
  }

  async sendRules() {
    const box = $("rules-error");
    try {
      const r = await api.setRules($("rules-text").value);
      box.classList.add("hidden");
      $("rules-state").textContent = "changed from the console";
      $("rules-dialog").close("sent");
      this.ctx.toast(r.applied_to ? `new rules: mission ${r.applied_to} takes them before its next decision`
        : "new rules: the next missions use them", "ok");
    } catch (err) {
      box.textContent = err.message;
      box.classList.remove("hidden");
      const m = /line (\d+)/.exec(err.message);
      if (m) selectLine($("rules-text"), Number(m[1]));
    }
  }
}

// Select line `n` (1-based) of a textarea and scroll it into view.
function selectLine(area, n) {
  const lines = area.value.split("\n");
  const start = lines.slice(0, n - 1).reduce((sum, l) => sum + l.length + 1, 0);
  area.focus();
  area.setSelectionRange(start, start + (lines[n - 1] || "").length);
  const lineHeight = parseFloat(getComputedStyle(area).lineHeight) || 16;
  area.scrollTop = Math.max(0, (n - 4) * lineHeight);
  area.dataset.errorLine = String(n);
}
