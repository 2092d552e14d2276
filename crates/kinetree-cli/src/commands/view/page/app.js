// kinetree view: draws the model the server poses through its own orbiting
// camera: the shapes in WebGL2 (gl.js) on one canvas, bones, joints, frames
// and the IK target on a 2D canvas over it. The server does all kinematics
// (FK, IK, clips, skin matrices); this page only asks and draws.
"use strict";

const canvas = document.getElementById("view");
const ctx = canvas.getContext("2d");
const glCanvas = document.getElementById("gl");
let renderer = null;
try {
  renderer = new window.KinetreeRenderer(glCanvas);
} catch (e) {
  console.warn("kinetree view: no 3D layer: " + e.message);
}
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

async function apiBytes(path) {
  const headers = { "X-Kinetree-Session": session };
  if (token) headers["X-Kinetree-Token"] = token;
  const response = await fetch(path, { headers });
  if (!response.ok) throw new Error((await response.json()).error || response.statusText);
  return response.arrayBuffer();
}

// The shapes of a layer, each geometry fetched once, for the 3D layer.
async function loadShapes(layer) {
  if (!renderer) return;
  const shapes = await api("GET", "/api/shapes?layer=" + layer);
  const geometries = await Promise.all(
    shapes.geometries.map((_, k) => apiBytes(`/api/geometry?layer=${layer}&id=${k}`).then((b) => renderer.uploadGeometry(b))),
  );
  renderer.layers[layer] = { visuals: shapes.visuals, geometries };
  if (layer === "visual" && shapes.skins) {
    renderer.layers.skins = await Promise.all(
      shapes.skins.map((_, k) => apiBytes("/api/skin?id=" + k).then((b) => renderer.uploadSkin(b))),
    );
  }
  for (const w of shapes.warnings) console.warn("kinetree view: " + w);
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

// The camera as matrices for the 3D layer (row-major): model space → view
// (x right, y up, z the depth in front) → clip, the same projection as
// `project`, so that both layers agree to the pixel.
function viewMatrix() {
  const { right, up, forward } = cameraBasis();
  const u = state.model && state.model.up === "y" ? [[1, 0, 0], [0, 0, -1], [0, 1, 0]] : [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const c = state.camera.center;
  const rows = [right, up, forward].map((axis) => [0, 1, 2].map((k) => axis[0] * u[0][k] + axis[1] * u[1][k] + axis[2] * u[2][k]));
  const shift = [right, up, forward].map((axis) => -dot(axis, c));
  shift[2] += state.camera.distance;
  return [...rows[0], shift[0], ...rows[1], shift[1], ...rows[2], shift[2], 0, 0, 0, 1];
}
function projMatrix() {
  const f = 0.9 * Math.min(canvas.width, canvas.height);
  const near = Math.max(1e-3, state.camera.distance * 0.01);
  const far = state.camera.distance * 100;
  const a = (far + near) / (far - near);
  const b = (-2 * far * near) / (far - near);
  return [(2 * f) / canvas.width, 0, 0, 0, 0, (2 * f) / canvas.height, 0, 0, 0, 0, a, b, 0, 0, 1, 0];
}
function glScene() {
  const { right, up, forward } = cameraBasis();
  const toward = fromZUp(scale(forward, -1));
  const normalize = (v) => scale(v, 1 / Math.hypot(...v));
  const key = normalize(add(add(toward, scale(fromZUp(up), 0.9)), scale(fromZUp(right), -0.5)));
  return {
    view: viewMatrix(),
    proj: projMatrix(),
    up: state.model.up === "y" ? [0, 1, 0] : [0, 0, 1],
    toward,
    key,
    half: normalize(add(key, toward)),
    jointPoses: state.pose.joint_poses,
    skin: state.pose.skin,
    grid: true,
    layers: { visual: $("show-meshes").checked, collision: $("show-collision").checked },
  };
}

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
  const shapes = renderer ? renderer.corners(state.pose.joint_poses) : [];
  const pts = state.pose.points.concat(shapes).map(toZUp);
  const lo = [0, 1, 2].map((k) => Math.min(...pts.map((p) => p[k])));
  const hi = [0, 1, 2].map((k) => Math.max(...pts.map((p) => p[k])));
  state.camera.center = lo.map((l, k) => (l + hi[k]) / 2);
  const size = Math.max(...hi.map((h, k) => h - lo[k]), 0.1);
  state.camera.distance = 1.6 * size;
}

function draw() {
  if (renderer) {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    if (state.pose) renderer.draw(glScene());
  } else {
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
  }
  if (!state.pose) return;
  if (!renderer) drawGrid();
  if (state.workspace && $("show-workspace").checked) {
    ctx.fillStyle = "rgba(120,120,120,0.35)";
    for (const p of state.workspace) {
      const [x, y] = project(p);
      ctx.fillRect(x - 1, y - 1, 2, 2);
    }
  }
  const { points, bones, root } = state.pose;
  const screen = points.map(project);
  if ($("show-bones").checked) drawBones(screen, bones, root);
  finishDraw();
}

function drawBones(screen, bones, root) {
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
}

function finishDraw() {
  if ($("show-axes").checked) drawAxes();
  const selected = state.model.frames.indexOf($("frame").value);
  (state.pose.frame_points || []).forEach((p, i) => {
    // Over meshes only the selected frame is marked.
    if (i !== selected && !$("show-bones").checked) return;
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
  // Shapes where the model has them; bones alone where it has none.
  const look = model.shapes || model.skinned;
  $("show-meshes").checked = true;
  $("show-bones").checked = !look;
  $("show-collision").checked = false;
  if (renderer) {
    renderer.layers = { visual: null, collision: null, skins: [] };
    await loadShapes("visual");
    const pts = pose.points.concat(renderer.corners(pose.joint_poses)).map(toZUp);
    const floor = Math.min(0, ...pts.map((p) => p[2]));
    const size = Math.max(1, ...pts.map((p) => Math.hypot(p[0], p[1]))) * 1.5;
    renderer.setGrid(model.up, floor, size);
  }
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
$("show-bones").addEventListener("change", draw);
$("show-meshes").addEventListener("change", draw);
$("show-collision").addEventListener("change", () => {
  if ($("show-collision").checked && renderer && !renderer.layers.collision) {
    request(() => loadShapes("collision").then(draw));
  } else draw();
});
$("screenshot").addEventListener("click", () => {
  const out = document.createElement("canvas");
  out.width = canvas.width;
  out.height = canvas.height;
  const c = out.getContext("2d");
  draw();
  if (renderer) c.drawImage(glCanvas, 0, 0);
  c.drawImage(canvas, 0, 0);
  const a = document.createElement("a");
  a.href = out.toDataURL("image/png");
  a.download = (state.model ? state.model.label.replace(/[^A-Za-z0-9_.-]/g, "_") : "kinetree") + ".png";
  a.click();
});
// Keys: Space plays or pauses a clip, arrows step it, F frames the model.
window.addEventListener("keydown", (e) => {
  if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
  if (e.key === " " && state.model && state.model.clip) {
    e.preventDefault();
    $("play").click();
  } else if ((e.key === "ArrowRight" || e.key === "ArrowLeft") && state.model && state.model.clip) {
    e.preventDefault();
    const { start, end } = state.model.clip;
    state.time = Math.min(end, Math.max(start, state.time + (e.key === "ArrowRight" ? 1 : -1) / 30));
    showTime();
  } else if (e.key === "f") {
    frameTheModel();
    draw();
  }
});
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

// Both canvases at the screen's own resolution (HiDPI): the camera works in
// canvas pixels, and mouse positions are scaled to them.
function resize() {
  const r = canvas.getBoundingClientRect();
  const ratio = window.devicePixelRatio || 1;
  for (const c of [canvas, glCanvas]) {
    c.width = Math.max(200, Math.round(r.width * ratio));
    c.height = Math.max(200, Math.round(r.height * ratio));
  }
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
  // Frames per second of the 3D layer drawn as fast as the browser lets it, over `ms`.
  fps: (ms) =>
    new Promise((resolve) => {
      const start = performance.now();
      let frames = 0;
      const step = () => {
        draw();
        frames++;
        if (performance.now() - start < ms) requestAnimationFrame(step);
        else resolve((1000 * frames) / (performance.now() - start));
      };
      requestAnimationFrame(step);
    }),
  // The 3D layer's pixel at canvas pixel (x, y), top-left origin.
  redraw: () => draw(),
  glPixel: (x, y) => {
    draw();
    const gl = renderer.gl;
    const px = new Uint8Array(4);
    gl.readPixels(Math.round(x), glCanvas.height - 1 - Math.round(y), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return Array.from(px);
  },
  targetScreen: () => project(state.target),
};

resize();
api("GET", "/api/model")
  .then(load)
  .catch((e) => setStatus("Error: " + e.message, "unreached"));
requestAnimationFrame(tick);
