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
  keys: [],
  keyTime: 0,
  keysPlaying: false,
  lastExport: null,
  axisLock: null,
  // A second body played beside the model (`--beside`): its points, bones, root.
  beside: null,
};

// Bones of the model, and of the body beside it.
const MODEL_BONES = { line: "#2846a0", joint: "#c82828", root: "#f08c00" };
const BESIDE_BONES = { line: "#2f8f4e", joint: "#1d5e33", root: "#7a9a00" };

function besideShown() {
  return state.beside && $("show-beside").checked;
}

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

// Each geometry's triangle budget (null: all of them). Software WebGL draws
// on the order of a million triangles a second: above SOFTWARE_TRIANGLES in
// a layer, its meshes are simplified by the server in proportion, unless
// "full mesh detail" is on.
function triangleBudgets(shapes) {
  const none = shapes.geometries.map(() => null);
  if (!renderer.software || $("full-detail").checked) return none;
  const drawn = shapes.visuals.reduce((n, v) => n + (shapes.geometries[v.geometry]?.triangles || 0), 0);
  if (drawn <= SOFTWARE_TRIANGLES) return none;
  return shapes.geometries.map((g) => Math.max(MIN_TRIANGLES, Math.floor((g.triangles * SOFTWARE_TRIANGLES) / drawn)));
}

// The shapes of a layer, each geometry fetched once, for the 3D layer.
async function loadShapes(layer) {
  if (!renderer) return;
  const shapes = await api("GET", "/api/shapes?layer=" + layer);
  const budgets = triangleBudgets(shapes);
  const geometries = await Promise.all(
    shapes.geometries.map((_, k) => {
      const budget = budgets[k] === null ? "" : `&triangles=${budgets[k]}`;
      const closed = shapes.geometries[k].closed;
      return apiBytes(`/api/geometry?layer=${layer}&id=${k}${budget}`).then((b) => renderer.uploadGeometry(b, closed));
    }),
  );
  renderer.release(renderer.layers[layer]?.geometries);
  renderer.layers[layer] = { visuals: shapes.visuals, geometries };
  if (layer === "visual" && shapes.skins) {
    renderer.release(renderer.layers.skins);
    renderer.layers.skins = await Promise.all(
      shapes.skins.map((info, k) => apiBytes("/api/skin?id=" + k).then((b) => renderer.uploadSkin(b, info))),
    );
    await Promise.all(
      shapes.skins.map((info, k) =>
        info.textured
          ? apiBytes("/api/texture?id=" + k).then((b) => renderer.uploadTexture(renderer.layers.skins[k], new Blob([b])))
          : null,
      ),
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
    grid: $("show-grid").checked,
    shadows: $("show-shadows").checked,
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
  const beside = besideShown() ? state.beside.points : [];
  const pts = state.pose.points.concat(shapes, beside).map(toZUp);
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
  if ($("show-bones").checked) drawBones(screen, bones, root, MODEL_BONES);
  if (besideShown()) {
    const b = state.beside;
    drawBones(b.points.map(project), b.bones, b.root, BESIDE_BONES);
  }
  finishDraw();
}

function drawBones(screen, bones, root, colours) {
  ctx.lineCap = "round";
  ctx.strokeStyle = colours.line;
  ctx.lineWidth = 4;
  for (const [a, b] of bones) {
    ctx.beginPath();
    ctx.moveTo(screen[a][0], screen[a][1]);
    ctx.lineTo(screen[b][0], screen[b][1]);
    ctx.stroke();
  }
  screen.forEach(([x, y], i) => {
    if (i === 0 && root !== 0) return;
    ctx.fillStyle = i === root ? colours.root : colours.joint;
    ctx.beginPath();
    ctx.arc(x, y, i === root ? 6 : 4, 0, 2 * Math.PI);
    ctx.fill();
  });
}

// A motion's contacts at this time: points, and forces as arrows (the
// largest a sixth of the view).
function drawContacts(contacts) {
  const largest = Math.max(1e-9, ...contacts.map((c) => Math.hypot(...(c.force || [0, 0, 0]))));
  const reach = state.camera.distance / 6;
  for (const c of contacts) {
    if (!c.point) continue;
    const [x, y] = project(c.point);
    if (c.force) {
      const tip = add(c.point, scale(c.force, reach / largest));
      const [tx, ty] = project(tip);
      ctx.strokeStyle = "#e67e00";
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(tx, ty);
      ctx.stroke();
    }
    ctx.fillStyle = "#d0261d";
    ctx.beginPath();
    ctx.arc(x, y, 4, 0, 2 * Math.PI);
    ctx.fill();
  }
}

function finishDraw() {
  if ($("show-axes").checked) drawAxes();
  if (state.pose.contacts) drawContacts(state.pose.contacts);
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
    // The handle's axes: drag an arrow to move the target along it.
    handleTips().forEach(([tx, ty], k) => {
      ctx.strokeStyle = ctx.fillStyle = HANDLE_COLORS[k];
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(tx, ty);
      ctx.stroke();
      ctx.beginPath();
      ctx.arc(tx, ty, 4, 0, 2 * Math.PI);
      ctx.fill();
    });
    ctx.strokeStyle = "#1e9c3c";
    ctx.fillStyle = "rgba(30,156,60,0.35)";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(x, y, 9, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
  }
}

const HANDLE_COLORS = ["#dc1e1e", "#1ea01e", "#1e3cdc"];
// The screen points of the handle's axis tips (model x, y, z).
function handleTips() {
  const length = 0.12 * state.camera.distance;
  return [0, 1, 2].map((k) => {
    const e = [0, 0, 0];
    e[k] = length;
    return project(add(state.target, e));
  });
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

// A ball joint's quaternion [x, y, z, w] as roll, pitch and yaw (radians:
// x, then y, then z, about the parent's axes: q = qz · qy · qx), and back.
function quatToEuler(q) {
  const [x, y, z, w] = q;
  const roll = Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const pitch = Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x))));
  const yaw = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return [roll, pitch, yaw];
}
function eulerToQuat([roll, pitch, yaw]) {
  const [cr, sr] = [Math.cos(roll / 2), Math.sin(roll / 2)];
  const [cp, sp] = [Math.cos(pitch / 2), Math.sin(pitch / 2)];
  const [cy, sy] = [Math.cos(yaw / 2), Math.sin(yaw / 2)];
  return [
    sr * cp * cy - cr * sp * sy,
    cr * sp * cy + sr * cp * sy,
    cr * cp * sy - sr * sp * cy,
    cr * cp * cy + sr * sp * sy,
  ];
}
const EULER_NAMES = ["roll x", "pitch y", "yaw z"];
// Software WebGL: meshes simplified to about this many triangles a layer
// (30 frames a second or more on two cores), none to fewer than MIN_TRIANGLES, and
// shadows (every triangle drawn twice) off by default above half of it.
const SOFTWARE_TRIANGLES = 20000;
const MIN_TRIANGLES = 12;
const SOFTWARE_SHADOW_TRIANGLES = SOFTWARE_TRIANGLES / 2;
const DEG = 180 / Math.PI;

// The value a slider shows: degrees for angles, metres for lengths.
function shown(input) {
  return input.dataset.unit === "deg" ? Number(input.value) * DEG : Number(input.value);
}

function updateSliders() {
  for (const input of document.querySelectorAll("#sliders input[type=range]")) {
    let value;
    if (input.dataset.ball !== undefined) {
      const i = Number(input.dataset.ball);
      value = quatToEuler(state.q.slice(i, i + 4))[Number(input.dataset.axis)];
    } else {
      value = state.q[Number(input.dataset.index)];
    }
    input.value = value;
    input.nextElementSibling.value = shown(input).toFixed(input.dataset.unit === "deg" ? 1 : 3);
  }
}

// The joints in chains: a chain starts at the root or where the tree
// branches and runs down while each joint has one child.
function chains(joints) {
  const children = new Map();
  for (const j of joints) children.set(j.parent, (children.get(j.parent) || 0) + 1);
  const chainOf = new Map();
  const out = [];
  for (const j of joints) {
    const parentChain = chainOf.get(j.parent);
    if (parentChain === undefined || children.get(j.parent) > 1) {
      out.push({ name: j.name, joints: [j] });
      chainOf.set(j.index, out.length - 1);
    } else {
      out[parentChain].joints.push(j);
      chainOf.set(j.index, parentChain);
    }
  }
  return out;
}

// One slider row: a range in radians or metres and a typed value in degrees or metres.
function sliderRow(box, label, lo, hi, unit, value, onInput, data) {
  const row = document.createElement("label");
  row.className = "slider";
  row.dataset.name = label.toLowerCase();
  const name = document.createElement("span");
  name.textContent = label;
  name.title = label;
  const input = document.createElement("input");
  input.type = "range";
  input.min = lo;
  input.max = hi;
  input.step = (hi - lo) / 1000;
  input.dataset.unit = unit;
  Object.assign(input.dataset, data);
  input.value = value;
  const typed = document.createElement("input");
  typed.type = "number";
  typed.className = "typed";
  typed.step = unit === "deg" ? 1 : 0.01;
  typed.setAttribute("aria-label", `${label} in ${unit === "deg" ? "degrees" : "metres"}`);
  typed.value = shown(input).toFixed(unit === "deg" ? 1 : 3);
  input.addEventListener("input", () => {
    typed.value = shown(input).toFixed(unit === "deg" ? 1 : 3);
    onInput(Number(input.value));
  });
  typed.addEventListener("change", () => {
    const v = Number(typed.value);
    if (!Number.isFinite(v)) return;
    input.value = unit === "deg" ? v / DEG : v;
    onInput(Number(input.value));
  });
  row.append(name, input, typed);
  box.append(row);
  return input;
}

// Roll, pitch and yaw sliders of a ball joint (or a floating base's rotation).
function ballSliders(box, j, start) {
  const e = quatToEuler(state.q.slice(start, start + 4));
  const inputs = [];
  for (let axis = 0; axis < 3; axis++) {
    const limit = axis === 1 ? Math.PI / 2 : Math.PI;
    inputs.push(
      sliderRow(box, `${j.name} ${EULER_NAMES[axis]}`, -limit, limit, "deg", e[axis], () => {
        state.q.splice(start, 4, ...eulerToQuat(inputs.map((el) => Number(el.value))));
        request(posture);
      }, { ball: start, axis, joint: j.name }),
    );
  }
}

function buildSliders() {
  // Translations without limits range over twice the model's farthest point.
  const reach = Math.max(2, ...state.pose.points.flat().map((x) => 2 * Math.abs(x)));
  const box = $("sliders");
  box.textContent = "";
  for (const chain of chains(state.model.joints)) {
    const group = document.createElement("details");
    group.open = true;
    const summary = document.createElement("summary");
    summary.textContent = `${chain.name} (${chain.joints.length})`;
    group.append(summary);
    for (const j of chain.joints) {
      if (j.kind === "floating") {
        ["x", "y", "z"].forEach((axis, k) => {
          const i = j.idx_q + k;
          sliderRow(group, `${j.name} ${axis}`, -reach, reach, "m", state.q[i], (v) => {
            state.q[i] = v;
            request(posture);
          }, { index: i, joint: j.name });
        });
        ballSliders(group, j, j.idx_q + 3);
        continue;
      }
      if (j.kind === "spherical") {
        ballSliders(group, j, j.idx_q);
        continue;
      }
      for (let k = 0; k < j.nq; k++) {
        let [lo, hi] = j.limits[k];
        const linear = j.kind === "prismatic" || (j.kind === "planar" && k < 2);
        if (lo === null || hi === null) [lo, hi] = linear ? [-reach, reach] : [-Math.PI, Math.PI];
        const label = j.nq > 1 ? `${j.name} ${j.kind === "planar" ? ["x", "y", "θ"][k] : k}` : j.name;
        const i = j.idx_q + k;
        sliderRow(group, label, lo, hi, linear ? "m" : "deg", state.q[i], (v) => {
          state.q[i] = v;
          request(posture);
        }, { index: i, joint: j.name });
      }
    }
    box.append(group);
  }
  filterSliders();
}

// Shows the rows whose name holds the search text, and their chains.
function filterSliders() {
  const text = $("joint-search").value.trim().toLowerCase();
  for (const group of document.querySelectorAll("#sliders details")) {
    let any = false;
    for (const row of group.querySelectorAll(".slider")) {
      const show = !text || row.dataset.name.includes(text);
      row.hidden = !show;
      any = any || show;
    }
    group.hidden = !any;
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

async function load(model) {
  state.model = model;
  state.keys = [];
  state.keysPlaying = false;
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
  state.beside = null;
  $("beside-option").hidden = !model.beside;
  if (model.beside && model.clip) {
    state.beside = (await api("GET", "/api/clip?t=" + model.clip.start)).beside || null;
  }
  // Shapes where the model has them; bones alone where it has none.
  const look = model.shapes || model.skinned;
  $("show-meshes").checked = true;
  $("show-bones").checked = !look;
  $("show-collision").checked = false;
  if (renderer) {
    const old = renderer.layers;
    renderer.release([...(old.visual?.geometries || []), ...(old.collision?.geometries || []), ...(old.skins || [])]);
    renderer.layers = { visual: null, collision: null, skins: [] };
    $("full-detail").checked = !renderer.software;
    await loadShapes("visual");
    // Shadows draw every triangle twice: in software, only for light models.
    $("show-shadows").checked = !(renderer.software && renderer.triangles() > SOFTWARE_SHADOW_TRIANGLES);
    const beside = state.beside ? state.beside.points : [];
    const pts = pose.points.concat(renderer.corners(pose.joint_poses), beside).map(toZUp);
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
  const playingKeys = state.keysPlaying && state.keys.length > 1;
  if ((state.playing && state.model.clip) || playingKeys) {
    if (lastFrame !== null) {
      const dt = ((now - lastFrame) / 1000) * Number($("speed").value);
      if (playingKeys) {
        const end = state.keys[state.keys.length - 1].t;
        state.keyTime += dt;
        if (state.keyTime > end) state.keyTime = $("loop").checked ? state.keyTime % Math.max(end, 1e-9) : end;
        showKeyTime();
      } else {
        const { start, end } = state.model.clip;
        state.time += dt;
        if (state.time > end) {
          if ($("loop").checked) state.time = start + ((state.time - start) % Math.max(end - start, 1e-9));
          else {
            state.time = end;
            $("play").click();
          }
        }
        showTime();
      }
    }
    lastFrame = now;
  } else {
    lastFrame = null;
  }
  requestAnimationFrame(tick);
}

// Keyframes: whole poses at times, played as the server's spline.
function keyBodies() {
  return state.keys.map((k) => ({ t: k.t, q: k.q }));
}
function showKeyTime() {
  $("key-time").value = state.keyTime.toFixed(3);
  const t = state.keyTime;
  request(() =>
    api("POST", "/api/spline", { keys: keyBodies(), t }).then((r) => {
      state.q = r.q;
      updateSliders();
      showPose(r);
    }),
  );
}
function drawKeys() {
  const list = $("key-list");
  list.textContent = "";
  const end = Math.max(1, ...state.keys.map((k) => k.t));
  const ticks = $("key-ticks");
  ticks.textContent = "";
  state.keys.forEach((key, i) => {
    const tick = document.createElement("span");
    tick.className = "tick";
    tick.style.left = `${(100 * key.t) / end}%`;
    tick.title = `${key.t.toFixed(3)} s`;
    ticks.append(tick);
    const row = document.createElement("div");
    row.className = "key";
    const time = document.createElement("input");
    time.type = "number";
    time.step = 0.1;
    time.min = 0;
    time.value = key.t;
    time.setAttribute("aria-label", `key ${i + 1} time`);
    time.addEventListener("change", () => {
      const t = Number(time.value);
      if (Number.isFinite(t) && t >= 0 && !state.keys.some((k, j) => j !== i && k.t === t)) key.t = t;
      state.keys.sort((a, b) => a.t - b.t);
      drawKeys();
    });
    const go = document.createElement("button");
    go.type = "button";
    go.textContent = "Go";
    go.addEventListener("click", () => {
      state.keyTime = key.t;
      showKeyTime();
    });
    const del = document.createElement("button");
    del.type = "button";
    del.textContent = "Delete";
    del.addEventListener("click", () => {
      state.keys.splice(i, 1);
      drawKeys();
    });
    row.append(`Key ${i + 1} at `, time, " s ", go, del);
    list.append(row);
  });
}
async function exportKeys(format) {
  const headers = { "X-Kinetree-Session": session, "Content-Type": "application/json" };
  if (token) headers["X-Kinetree-Token"] = token;
  const response = await fetch("/api/export", {
    method: "POST",
    headers,
    body: JSON.stringify({ keys: keyBodies(), format, fps: 30 }),
  });
  if (!response.ok) throw new Error((await response.json()).error || response.statusText);
  const blob = await response.blob();
  state.lastExport = new Uint8Array(await blob.arrayBuffer());
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = `keys.${format}`;
  a.click();
  setStatus(`Exported ${state.keys.length} keys as ${format.toUpperCase()}`, "reached");
}

function showTime() {
  $("timeline").value = state.time;
  $("time").textContent = state.time.toFixed(3) + " s";
  const t = state.time;
  request(() =>
    api("GET", "/api/clip?t=" + t).then((r) => {
      state.q = r.q;
      state.beside = r.beside || null;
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
  let axis = null;
  if (state.target) {
    const [tx, ty] = project(state.target);
    if (Math.hypot(tx - x, ty - y) < 14) mode = "target";
    else {
      handleTips().forEach(([hx, hy], k) => {
        if (Math.hypot(hx - x, hy - y) < 10) {
          mode = "target";
          axis = k;
        }
      });
    }
  }
  drag = { mode, x, y, x0: x, y0: y, axis };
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
  if (drag.mode === "target" && drag.axis !== null) {
    // Along the arrow: the pointer's motion measured on the arrow's screen direction.
    const [ox, oy] = project(state.target);
    const [hx, hy] = handleTips()[drag.axis];
    const span = Math.hypot(hx - ox, hy - oy);
    if (span > 1) {
      const along = (dx * (hx - ox) + dy * (hy - oy)) / (span * span);
      state.target = state.target.slice();
      state.target[drag.axis] += along * 0.12 * state.camera.distance;
    }
    draw();
    request(solve);
  } else if (drag.mode === "target") {
    const moved = unproject(x, y, state.target);
    if (state.axisLock) {
      const k = "xyz".indexOf(state.axisLock);
      state.target = state.target.map((c, i) => (i === k ? moved[i] : c));
    } else {
      state.target = moved;
    }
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
// A click (a press that barely moves) selects the link under the pointer:
// its shape in the 3D layer, else the nearest link origin within 20 px.
window.addEventListener("mouseup", () => {
  if (drag && drag.mode !== "target" && Math.hypot(drag.x - drag.x0, drag.y - drag.y0) < 4) {
    selectAt(drag.x0, drag.y0);
  }
  drag = null;
  canvas.style.cursor = "grab";
});
function selectAt(x, y) {
  let link = null;
  if (renderer && $("show-meshes").checked && state.pose) {
    const v = renderer.pick(glScene(), x, y);
    if (v && v.link) link = v.link;
  }
  if (!link && state.pose && state.pose.frame_points) {
    let best = 20;
    state.pose.frame_points.forEach((p, i) => {
      const [px, py] = project(p);
      const d = Math.hypot(px - x, py - y);
      if (d < best) {
        best = d;
        link = state.model.frames[i];
      }
    });
  }
  if (link && state.model.frames.includes(link)) {
    $("frame").value = link;
    $("frame").dispatchEvent(new Event("change"));
    setStatus(`Selected ${link}: drag the green target (hold X, Y or Z to move along an axis)`);
  }
}
// X, Y or Z held while dragging the target: it moves along that world axis.
window.addEventListener("keydown", (e) => {
  if (["x", "y", "z"].includes(e.key) && !(e.target instanceof HTMLInputElement)) state.axisLock = e.key;
});
window.addEventListener("keyup", (e) => {
  if (e.key === state.axisLock) state.axisLock = null;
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
$("show-beside").addEventListener("change", () => {
  frameTheModel();
  draw();
});
$("show-meshes").addEventListener("change", draw);
$("show-shadows").addEventListener("change", draw);
$("show-grid").addEventListener("change", draw);
// Meshes again, at the detail asked for.
$("full-detail").addEventListener("change", () => {
  if (!renderer) return;
  const layers = ["visual", "collision"].filter((l) => renderer.layers[l]);
  request(() => Promise.all(layers.map(loadShapes)).then(draw));
});
$("show-collision").addEventListener("change", () => {
  if ($("show-collision").checked && renderer && !renderer.layers.collision) {
    request(() => loadShapes("collision").then(draw));
  } else draw();
});
// View presets, as `kinetree render --camera` names them (azimuth and
// elevation about the up axis), and framing the whole model.
const VIEWS = { front: [0, 0], side: [Math.PI / 2, 0], top: [0, Math.PI / 2 - 1e-3], iso: [-0.6, 0.35] };
for (const button of document.querySelectorAll("button[data-view]")) {
  button.addEventListener("click", () => {
    [state.camera.azimuth, state.camera.elevation] = VIEWS[button.dataset.view];
    draw();
  });
}
$("frame-all").addEventListener("click", () => {
  frameTheModel();
  draw();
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
    stepClip(e.key === "ArrowRight" ? 1 : -1);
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
$("joint-search").addEventListener("input", filterSliders);
$("step-back").addEventListener("click", () => stepClip(-1));
$("step-forward").addEventListener("click", () => stepClip(1));
function stepClip(direction) {
  const { start, end } = state.model.clip;
  state.time = Math.min(end, Math.max(start, state.time + direction / 30));
  showTime();
}
$("set-key").addEventListener("click", () => {
  const t = Number($("key-time").value);
  if (!Number.isFinite(t) || t < 0) return setStatus("The key time must be a number of seconds ≥ 0", "unreached");
  const at = state.keys.findIndex((k) => k.t === t);
  const key = { t, q: state.q.slice() };
  if (at >= 0) state.keys[at] = key;
  else state.keys.push(key);
  state.keys.sort((a, b) => a.t - b.t);
  // The next key a second later, as animators step.
  $("key-time").value = (t + 1).toFixed(3);
  drawKeys();
});
$("play-keys").addEventListener("click", () => {
  if (state.keys.length < 2) return setStatus("Set two keys or more to play them", "unreached");
  state.keysPlaying = !state.keysPlaying;
  if (state.keysPlaying) state.keyTime = 0;
  $("play-keys").textContent = state.keysPlaying ? "Stop keys" : "Play keys";
});
$("export-bvh").addEventListener("click", () => request(() => exportKeys("bvh")));
$("export-glb").addEventListener("click", () => request(() => exportKeys("glb")));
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
  handleTips: () => handleTips(),
};

resize();
api("GET", "/api/model")
  .then(load)
  .catch((e) => setStatus("Error: " + e.message, "unreached"));
requestAnimationFrame(tick);
