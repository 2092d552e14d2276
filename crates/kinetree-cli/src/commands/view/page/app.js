// kinetree view: draws the model the server poses, on a 2D canvas through
// its own orbiting camera. The server does all kinematics (FK, IK, clips);
// this page only asks and draws.
"use strict";

const canvas = document.getElementById("view");
const ctx = canvas.getContext("2d");
const $ = (id) => document.getElementById(id);

const state = {
  model: null,
  q: [],
  pose: null,
  target: null,
  workspace: null,
  camera: { azimuth: -0.6, elevation: 0.35, distance: 3, center: [0, 0, 0] },
  playing: false,
  time: 0,
  busy: false,
  pending: null,
  lastError: null,
};

// The API token comes in the page's URL (as `kinetree view` printed it);
// each tab names its own session so that tabs do not share a scene.
const token = new URLSearchParams(location.search).get("token");
const session = (() => {
  let id = sessionStorage.getItem("kinetree-session");
  if (!id) {
    const bytes = crypto.getRandomValues(new Uint8Array(12));
    id = Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");
    sessionStorage.setItem("kinetree-session", id);
  }
  return id;
})();

async function api(method, path, body) {
  const headers = { "X-Kinetree-Session": session };
  if (token) headers["X-Kinetree-Token"] = token;
  if (body) headers["Content-Type"] = "application/json";
  const response = await fetch(path, {
    method,
    headers,
    body: body ? JSON.stringify(body) : undefined,
  });
  const value = await response.json();
  if (!response.ok) {
    throw new Error(value.error || response.statusText);
  }
  return value;
}

// Turns a model-space point into the z-up space the camera orbits in.
function toZUp(p) {
  return state.model && state.model.up === "y" ? [p[0], -p[2], p[1]] : p;
}
function fromZUp(p) {
  return state.model && state.model.up === "y" ? [p[0], p[2], -p[1]] : p;
}

function cameraBasis() {
  const { azimuth: a, elevation: e } = state.camera;
  const right = [Math.cos(a), Math.sin(a), 0];
  const forward = [-Math.sin(a) * Math.cos(e), Math.cos(a) * Math.cos(e), -Math.sin(e)];
  const up = [
    right[1] * forward[2] - right[2] * forward[1],
    right[2] * forward[0] - right[0] * forward[2],
    right[0] * forward[1] - right[1] * forward[0],
  ];
  return { right, up, forward };
}

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];

// Perspective projection of a model-space point to canvas pixels.
function project(p) {
  const { right, up, forward } = cameraBasis();
  const d = sub(toZUp(p), state.camera.center);
  const depth = state.camera.distance + dot(d, forward);
  const f = (0.9 * Math.min(canvas.width, canvas.height)) / Math.max(depth, 1e-3);
  return [canvas.width / 2 + dot(d, right) * f, canvas.height / 2 - dot(d, up) * f, depth];
}

// The model-space point under pixel (x, y) at the depth of `reference`.
function unproject(x, y, reference) {
  const { right, up, forward } = cameraBasis();
  const depth = project(reference)[2];
  const f = (0.9 * Math.min(canvas.width, canvas.height)) / Math.max(depth, 1e-3);
  const d = add(
    add(scale(right, (x - canvas.width / 2) / f), scale(up, -(y - canvas.height / 2) / f)),
    scale(forward, depth - state.camera.distance),
  );
  return fromZUp(add(d, state.camera.center));
}

function frameTheModel() {
  const pts = state.pose.points.map(toZUp);
  const lo = [0, 1, 2].map((k) => Math.min(...pts.map((p) => p[k])));
  const hi = [0, 1, 2].map((k) => Math.max(...pts.map((p) => p[k])));
  state.camera.center = lo.map((l, k) => (l + hi[k]) / 2);
  const size = Math.max(...hi.map((h, k) => h - lo[k]), 0.1);
  state.camera.distance = 1.6 * size;
}

function draw() {
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (!state.pose) return;
  drawGrid();
  if (state.workspace && $("show-workspace").checked) {
    ctx.fillStyle = "rgba(120,120,120,0.35)";
    for (const p of state.workspace) {
      const [x, y] = project(p);
      ctx.fillRect(x - 1, y - 1, 2, 2);
    }
  }
  const { points, bones, root } = state.pose;
  const screen = points.map(project);
  ctx.lineCap = "round";
  ctx.strokeStyle = "#2846a0";
  ctx.lineWidth = 4;
  for (const [a, b] of bones) {
    ctx.beginPath();
    ctx.moveTo(screen[a][0], screen[a][1]);
    ctx.lineTo(screen[b][0], screen[b][1]);
    ctx.stroke();
  }
  screen.forEach(([x, y], i) => {
    if (i === 0 && root !== 0) return;
    ctx.fillStyle = i === root ? "#f08c00" : "#c82828";
    ctx.beginPath();
    ctx.arc(x, y, i === root ? 6 : 4, 0, 2 * Math.PI);
    ctx.fill();
  });
  if ($("show-axes").checked) drawAxes();
  const selected = state.model.frames.indexOf($("frame").value);
  (state.pose.frame_points || []).forEach((p, i) => {
    const [x, y] = project(p);
    ctx.fillStyle = i === selected ? "#1e9c3c" : "#555555";
    ctx.fillRect(x - 2, y - 2, 4, 4);
  });
  if (state.target) {
    const [x, y] = project(state.target);
    ctx.strokeStyle = "#1e9c3c";
    ctx.fillStyle = "rgba(30,156,60,0.35)";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(x, y, 9, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
  }
}

function drawGrid() {
  const pts = state.pose.points.map(toZUp);
  const floor = Math.min(0, ...pts.map((p) => p[2]));
  const size = state.camera.distance / 1.6;
  const step = Math.pow(10, Math.floor(Math.log10(size))) / 2;
  const n = Math.ceil(size / step);
  const [cx, cy] = state.camera.center;
  const x0 = Math.round(cx / step) * step;
  const y0 = Math.round(cy / step) * step;
  ctx.strokeStyle = "#dddddd";
  ctx.lineWidth = 1;
  for (let k = -n; k <= n; k++) {
    for (const [a, b] of [
      [[x0 + k * step, y0 - n * step, floor], [x0 + k * step, y0 + n * step, floor]],
      [[x0 - n * step, y0 + k * step, floor], [x0 + n * step, y0 + k * step, floor]],
    ]) {
      const pa = project(fromZUp(a));
      const pb = project(fromZUp(b));
      ctx.beginPath();
      ctx.moveTo(pa[0], pa[1]);
      ctx.lineTo(pb[0], pb[1]);
      ctx.stroke();
    }
  }
}

function drawAxes() {
  const { points, axes } = state.pose;
  if (!axes) return;
  const length = 0.08 * (state.camera.distance / 1.6);
  const colors = ["#dc1e1e", "#1ea01e", "#1e3cdc"];
  axes.forEach((frame, i) => {
    if (i === 0) return;
    const o = project(points[i]);
    frame.forEach((axis, k) => {
      const e = project(add(points[i], scale(axis, length)));
      ctx.strokeStyle = colors[k];
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(o[0], o[1]);
      ctx.lineTo(e[0], e[1]);
      ctx.stroke();
    });
  });
}

function setStatus(text, kind) {
  const el = $("status");
  el.textContent = text;
  el.className = "status " + (kind || "");
}

// One request at a time; the latest wish waits and replaces older ones.
function request(job) {
  if (state.busy) {
    state.pending = job;
    return;
  }
  state.busy = true;
  job()
    .catch((e) => {
      state.lastError = e.message;
      setStatus("Error: " + e.message, "unreached");
    })
    .finally(() => {
      state.busy = false;
      const next = state.pending;
      state.pending = null;
      if (next) request(next);
    });
}

function showPose(pose) {
  state.pose = pose;
  if (state.target === null) placeTargetAtFrame();
  draw();
}

// The selected frame's origin, as the server posed it (frames are links and
// operational frames, listed in the order of model.frames).
function framePoint() {
  const i = state.model.frames.indexOf($("frame").value);
  const points = state.pose.frame_points || [];
  return i >= 0 && points[i] ? points[i] : state.pose.points[state.pose.points.length - 1];
}

function placeTargetAtFrame() {
  if (state.pose) state.target = framePoint().slice();
}

// A ball joint's quaternion [x, y, z, w] as a rotation vector, and back.
function quatToVector(q) {
  const s = Math.hypot(q[0], q[1], q[2]);
  const angle = 2 * Math.atan2(s, q[3]);
  const k = s > 1e-12 ? angle / s : 2;
  return [q[0] * k, q[1] * k, q[2] * k];
}
function vectorToQuat(r) {
  const angle = Math.hypot(r[0], r[1], r[2]);
  const k = angle > 1e-12 ? Math.sin(angle / 2) / angle : 0.5;
  return [r[0] * k, r[1] * k, r[2] * k, Math.cos(angle / 2)];
}

function updateSliders() {
  for (const input of document.querySelectorAll("#sliders input")) {
    let value;
    if (input.dataset.ball !== undefined) {
      const i = Number(input.dataset.ball);
      value = quatToVector(state.q.slice(i, i + 4))[Number(input.dataset.axis)];
    } else {
      value = state.q[Number(input.dataset.index)];
    }
    input.value = value;
    input.nextElementSibling.textContent = Number(value).toFixed(2);
  }
}

function ballSliders(box, j, start) {
  const r = quatToVector(state.q.slice(start, start + 4));
  const inputs = [];
  for (let axis = 0; axis < 3; axis++) {
    const row = document.createElement("label");
    row.className = "slider";
    const name = document.createElement("span");
    name.textContent = `${j.name} r${"xyz"[axis]}`;
    const input = document.createElement("input");
    input.type = "range";
    input.min = -Math.PI;
    input.max = Math.PI;
    input.step = 0.01;
    input.dataset.ball = start;
    input.dataset.axis = axis;
    input.dataset.joint = j.name;
    input.value = r[axis];
    const value = document.createElement("span");
    value.textContent = r[axis].toFixed(2);
    inputs.push(input);
    input.addEventListener("input", () => {
      const v = inputs.map((el) => Number(el.value));
      state.q.splice(start, 4, ...vectorToQuat(v));
      value.textContent = Number(input.value).toFixed(2);
      request(posture);
    });
    row.append(name, input, value);
    box.append(row);
  }
}

function posture() {
  return api("POST", "/api/fk", { q: state.q }).then(showPose);
}

function solve() {
  const body = {
    q: state.q,
    frame: $("frame").value,
    target: state.target,
    solver: $("solver").value,
    hold_base: $("hold-base").checked,
  };
  return api("POST", "/api/ik", body).then((r) => {
    state.q = r.q;
    updateSliders();
    showPose(r);
    const mm = (r.position_error * 1000).toFixed(2);
    if (r.status === "invalid_input") setStatus("Not solved: the solver refused its input", "unreached");
    else if (r.converged) setStatus(`Reached: error ${mm} mm (${r.iterations} iterations)`, "reached");
    else setStatus(`Not reached (${r.status}): error ${mm} mm`, "unreached");
  });
}

function buildSliders() {
  // Translations without limits range over twice the model's farthest point.
  const reach = Math.max(2, ...state.pose.points.flat().map((x) => 2 * Math.abs(x)));
  const box = $("sliders");
  box.textContent = "";
  for (const j of state.model.joints) {
    if (j.kind === "spherical") ballSliders(box, j, j.idx_q);
    if (j.kind === "floating") ballSliders(box, j, j.idx_q + 3);
    for (let k = 0; k < j.nq; k++) {
      if (j.kind === "spherical" || (j.kind === "floating" && k >= 3)) continue;
      let [lo, hi] = j.limits[k];
      const linear = j.kind === "prismatic" || j.kind === "floating";
      if (lo === null || hi === null) [lo, hi] = linear ? [-reach, reach] : [-Math.PI, Math.PI];
      const row = document.createElement("label");
      row.className = "slider";
      const name = document.createElement("span");
      name.textContent = j.nq > 1 ? `${j.name}[${k}]` : j.name;
      const input = document.createElement("input");
      input.type = "range";
      input.min = lo;
      input.max = hi;
      input.step = (hi - lo) / 500;
      input.dataset.index = j.idx_q + k;
      input.dataset.joint = j.name;
      input.value = state.q[j.idx_q + k];
      const value = document.createElement("span");
      value.textContent = Number(input.value).toFixed(2);
      input.addEventListener("input", () => {
        state.q[j.idx_q + k] = Number(input.value);
        value.textContent = Number(input.value).toFixed(2);
        request(posture);
      });
      row.append(name, input, value);
      box.append(row);
    }
  }
}

async function load(model) {
  state.model = model;
  state.q = model.q.slice();
  state.target = null;
  state.workspace = null;
  $("title").textContent = model.label;
  const fill = (select, items) => {
    select.textContent = "";
    for (const item of items) {
      const o = document.createElement("option");
      o.value = o.textContent = item;
      select.append(o);
    }
  };
  fill($("model"), model.models);
  fill($("frame"), model.frames);
  fill($("solver"), model.solvers);
  if (model.frames.length) $("frame").value = model.frames[model.frames.length - 1];
  $("playback").hidden = !model.clip;
  if (model.clip) {
    $("timeline").min = model.clip.start;
    $("timeline").max = model.clip.end;
    $("timeline").value = model.clip.start;
    state.time = model.clip.start;
  }
  const pose = await api("POST", "/api/fk", { q: state.q });
  state.pose = pose;
  buildSliders();
  frameTheModel();
  showPose(pose);
  window.kinetree.ready = true;
}

// Playback: the timeline advances in real time; poses come from the server.
let lastFrame = null;
function tick(now) {
  if (state.playing && state.model.clip) {
    if (lastFrame !== null) {
      const { start, end } = state.model.clip;
      state.time += (now - lastFrame) / 1000;
      if (state.time > end) state.time = start + ((state.time - start) % Math.max(end - start, 1e-9));
      showTime();
    }
    lastFrame = now;
  } else {
    lastFrame = null;
  }
  requestAnimationFrame(tick);
}

function showTime() {
  $("timeline").value = state.time;
  $("time").textContent = state.time.toFixed(3) + " s";
  const t = state.time;
  request(() =>
    api("GET", "/api/clip?t=" + t).then((r) => {
      state.q = r.q;
      updateSliders();
      showPose(r);
      // The target rides with its frame while the clip plays.
      placeTargetAtFrame();
      draw();
    }),
  );
}

// Mouse: drag the target if it is under the pointer, else orbit (shift: pan).
let drag = null;
canvas.addEventListener("mousedown", (e) => {
  const r = canvas.getBoundingClientRect();
  const x = ((e.clientX - r.left) * canvas.width) / r.width;
  const y = ((e.clientY - r.top) * canvas.height) / r.height;
  let mode = e.shiftKey ? "pan" : "orbit";
  if (state.target) {
    const [tx, ty] = project(state.target);
    if (Math.hypot(tx - x, ty - y) < 14) mode = "target";
  }
  drag = { mode, x, y };
  canvas.style.cursor = "grabbing";
});
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const r = canvas.getBoundingClientRect();
  const x = ((e.clientX - r.left) * canvas.width) / r.width;
  const y = ((e.clientY - r.top) * canvas.height) / r.height;
  const dx = x - drag.x;
  const dy = y - drag.y;
  drag.x = x;
  drag.y = y;
  if (drag.mode === "target") {
    state.target = unproject(x, y, state.target);
    draw();
    request(solve);
  } else if (drag.mode === "orbit") {
    state.camera.azimuth -= dx * 0.01;
    state.camera.elevation = Math.max(-1.5, Math.min(1.5, state.camera.elevation + dy * 0.01));
    draw();
  } else {
    const { right, up } = cameraBasis();
    const f = (0.9 * Math.min(canvas.width, canvas.height)) / state.camera.distance;
    state.camera.center = add(state.camera.center, add(scale(right, -dx / f), scale(up, dy / f)));
    draw();
  }
});
window.addEventListener("mouseup", () => {
  drag = null;
  canvas.style.cursor = "grab";
});
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  state.camera.distance *= Math.exp(e.deltaY * 0.001);
  draw();
}, { passive: false });

$("frame").addEventListener("change", () => {
  placeTargetAtFrame();
  state.workspace = null;
  if ($("show-workspace").checked) fetchWorkspace();
  draw();
});
$("show-axes").addEventListener("change", () => request(posture));
$("show-workspace").addEventListener("change", () => {
  if ($("show-workspace").checked && !state.workspace) fetchWorkspace();
  draw();
});
function fetchWorkspace() {
  const frame = encodeURIComponent($("frame").value);
  request(() =>
    api("GET", "/api/workspace?frame=" + frame).then((r) => {
      state.workspace = r.points;
      draw();
    }),
  );
}
$("model").addEventListener("change", () => {
  request(() => api("POST", "/api/load", { model: $("model").value }).then(load));
});
$("play").addEventListener("click", () => {
  state.playing = !state.playing;
  $("play").textContent = state.playing ? "Pause" : "Play";
});
$("timeline").addEventListener("input", () => {
  state.time = Number($("timeline").value);
  showTime();
});

function resize() {
  const r = canvas.getBoundingClientRect();
  canvas.width = Math.max(200, Math.round(r.width));
  canvas.height = Math.max(200, Math.round(r.height));
  draw();
}
window.addEventListener("resize", resize);

// For tests and scripts: the state and where a point is drawn.
window.kinetree = {
  ready: false,
  state,
  screenPoint: (i) => project(state.pose.points[i]),
  project: (p) => project(p),
  api,
  targetScreen: () => project(state.target),
};

resize();
api("GET", "/api/model")
  .then(load)
  .catch((e) => setStatus("Error: " + e.message, "unreached"));
requestAnimationFrame(tick);
