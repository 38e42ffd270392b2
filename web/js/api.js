// The console's only door to the server: JSON over fetch, errors as readable messages.

const TOKEN_KEY = "explorer-token";

export class ApiError extends Error {
  constructor(status, detail) {
    super(detail);
    this.status = status;
  }
}

export function getToken() {
  return localStorage.getItem(TOKEN_KEY) || "";
}

export function setToken(token) {
  if (token) localStorage.setItem(TOKEN_KEY, token);
  else localStorage.removeItem(TOKEN_KEY);
}

async function request(method, path, body, isForm = false) {
  const headers = {};
  const token = getToken();
  if (token) headers["Authorization"] = `Bearer ${token}`;
  let payload;
  if (body !== undefined) {
    if (isForm) payload = body;
    else {
      headers["Content-Type"] = "application/json";
      payload = JSON.stringify(body);
    }
  }
  let response;
  try {
    response = await fetch(path, { method, headers, body: payload, cache: "no-store" });
  } catch (err) {
    throw new ApiError(0, "the server cannot be reached (is it running?)");
  }
  const type = response.headers.get("content-type") || "";
  const data = type.includes("application/json") ? await response.json().catch(() => null) : null;
  if (!response.ok) {
    const detail = data && data.detail ? (typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail))
      : `${response.status} ${response.statusText}`;
    throw new ApiError(response.status, detail);
  }
  return data;
}

export const api = {
  health: () => request("GET", "/api/health"),
  scenes: () => request("GET", "/api/scenes"),
  scene: (name) => request("GET", `/api/scenes/${encodeURIComponent(name)}`),
  uploadScene: (files) => {
    const form = new FormData();
    for (const f of files) form.append("files", f, f.name);
    return request("POST", "/api/scenes", form, true);
  },
  missions: () => request("GET", "/api/missions"),
  mission: (id) => request("GET", `/api/missions/${encodeURIComponent(id)}`),
  start: (body) => request("POST", "/api/missions", body),
  abort: (id) => request("POST", `/api/missions/${encodeURIComponent(id)}/abort`),
  recall: (id) => request("POST", `/api/missions/${encodeURIComponent(id)}/recall`),
  graph: (id) => request("GET", `/api/missions/${encodeURIComponent(id)}/graph`),
  report: (id) => request("GET", `/api/missions/${encodeURIComponent(id)}/report`),
  timeline: (id) => request("GET", `/api/missions/${encodeURIComponent(id)}/timeline`),
  // full precision: a mark's moment must include the event it marks
  frame: (id, t) => request("GET", `/api/missions/${encodeURIComponent(id)}/frame?t=${Number(t)}`),
  showReplay: (id, t) => request("PUT", "/api/scene3d/replay", { mission_id: id, time_s: Number(t) }),
  intervene: (id, body) => request("POST", `/api/missions/${encodeURIComponent(id)}/interventions`, body),
  rules: () => request("GET", "/api/rules"),
  setRules: (source) => request("PUT", "/api/rules", { source }),
  camera: () => request("GET", "/api/scene3d/camera"),
  setFollow: (follow) => request("PUT", "/api/scene3d/camera", { follow }),
};
