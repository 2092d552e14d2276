// Browser tests of `kinetree view` in a real headless Chromium (Debian's),
// driven by playwright-core. usage: node view.test.mjs KINETREE_BIN OUT_DIR [CORPUS]
// Screenshots go to OUT_DIR; the clip, mesh and skin checks run where the
// corpus is given (its CMU walk, panda with its COLLADA meshes, the Fox).
import { chromium } from "playwright-core";
import { spawn, execFileSync } from "node:child_process";
import { mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { inflateSync } from "node:zlib";

const [bin, outDir = "target/browser", corpus] = process.argv.slice(2);
const bvh = corpus && `${corpus}/bvh/01_01.bvh`;
mkdirSync(outDir, { recursive: true });
let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? "ok" : "FAILED"}: ${what}`);
  if (!ok) failures++;
};

// Every server started, stopped however this script ends (a failed check
// that throws must not leave one holding the terminal open).
const servers = [];
process.on("exit", () => servers.forEach((c) => c.kill()));
function serve(args) {
  return new Promise((resolve, reject) => {
    const child = spawn(bin, ["view", ...args, "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
    servers.push(child);
    let text = "";
    child.stdout.on("data", (d) => {
      text += d;
      const m = text.match(/http:\/\/127\.0\.0\.1:(\d+)\/\S*/);
      if (m) resolve({ child, url: m[0] });
    });
    child.on("exit", (code) => reject(new Error(`kinetree view exited with ${code}`)));
    setTimeout(() => reject(new Error("kinetree view did not start")), 20000);
  });
}

const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"],
});

async function open(url) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  const page = await context.newPage();
  const errors = [];
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto(url);
  await page.waitForFunction(() => window.kinetree && window.kinetree.ready, null, { timeout: 15000 });
  return { page, errors, context };
}

// Pixels drawn on the overlay (bones, joints, target) or, in the 3D layer,
// off the background colour; and the distinct colours of the 3D layer.
const inked = (page) =>
  page.evaluate(() => {
    const c = document.getElementById("view");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0) n++;
    return n;
  });
const glStats = (page) =>
  page.evaluate(() => {
    const c = document.getElementById("gl");
    const gl = c.getContext("webgl2");
    window.kinetree.redraw();
    const d = new Uint8Array(c.width * c.height * 4);
    gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, d);
    // The background is the commonest colour.
    const counts = new Map();
    for (let i = 0; i < d.length; i += 4 * 97) {
      const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
      counts.set(k, (counts.get(k) || 0) + 1);
    }
    const top = [...counts.entries()].sort((a, b) => b[1] - a[1])[0][0];
    const background = [top >> 16, (top >> 8) & 255, top & 255];
    const colours = new Set();
    let drawn = 0;
    for (let i = 0; i < d.length; i += 4) {
      const off = Math.abs(d[i] - background[0]) + Math.abs(d[i + 1] - background[1]) + Math.abs(d[i + 2] - background[2]);
      // Grid lines are light grey; shapes are what is darker or coloured.
      if (off > 40) {
        drawn++;
        colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      }
    }
    return { drawn, colours: colours.size, pixels: Array.from(d) };
  });

// RGB pixels of a PNG that kinetree wrote (8-bit RGB, filter 0 rows).
function readPng(path) {
  const b = readFileSync(path);
  const width = b.readUInt32BE(16);
  const height = b.readUInt32BE(20);
  const chunks = [];
  for (let at = 8; at < b.length; ) {
    const n = b.readUInt32BE(at);
    if (b.toString("latin1", at + 4, at + 8) === "IDAT") chunks.push(b.subarray(at + 8, at + 8 + n));
    at += 12 + n;
  }
  const raw = inflateSync(Buffer.concat(chunks));
  const rgb = Buffer.alloc(width * height * 3);
  for (let y = 0; y < height; y++) raw.copy(rgb, y * width * 3, y * (width * 3 + 1) + 1, (y + 1) * (width * 3 + 1));
  return { width, height, rgb };
}

const settle = (page) => page.waitForFunction(() => !window.kinetree.state.busy && !window.kinetree.state.pending);

// Moves the clip's timeline to `t` and waits for the pose.
async function seek(page, t) {
  await page.evaluate((time) => {
    window.kinetree.state.time = time;
    document.getElementById("timeline").value = time;
    document.getElementById("timeline").dispatchEvent(new Event("input"));
  }, t);
  await settle(page);
}

// The viewer's camera: the arguments of `render --view-camera` and the canvas size.
const viewCamera = (page) =>
  page.evaluate(() => {
    const { camera } = window.kinetree.state;
    const c = document.getElementById("gl");
    return { view: [camera.azimuth, camera.elevation, camera.distance, ...camera.center], w: c.width, h: c.height };
  });

// How much of the shapes a viewer shot and a rendered PNG of the same
// camera share: pixels off the background in both, over those in either.
function maskOverlap(shot, png, cam) {
  let both = 0;
  let either = 0;
  const off = (p, i) => Math.abs(p[i] - 245) + Math.abs(p[i + 1] - 247) + Math.abs(p[i + 2] - 250) > 6;
  for (let y = 0; y < cam.h; y++) {
    for (let x = 0; x < cam.w; x++) {
      // GL rows run bottom-up.
      const inViewer = off(shot.pixels, ((cam.h - 1 - y) * cam.w + x) * 4);
      const inRender = off(png.rgb, (y * cam.w + x) * 3);
      if (inViewer && inRender) both++;
      if (inViewer || inRender) either++;
    }
  }
  return { share: both / Math.max(either, 1), either };
}

// 1. The built-in humanoid: drawn, sliders move bones, the target is solved.
{
  const { child, url } = await serve([]);
  const { page, errors, context } = await open(url);
  check((await inked(page)) > 500, "the skeleton is drawn (the canvas is not blank)");
  await page.screenshot({ path: `${outDir}/humanoid.png` });
  // The left knee slider moves the left ankle on screen.
  const ankle = await page.evaluate(() => window.kinetree.state.pose.names.indexOf("left_ankle"));
  const before = await page.evaluate((i) => window.kinetree.screenPoint(i), ankle);
  await page.$eval('input[data-joint="left_knee"][data-index]', (el) => {
    el.value = 1.5;
    el.dispatchEvent(new Event("input"));
  });
  await settle(page);
  const after = await page.evaluate((i) => window.kinetree.screenPoint(i), ankle);
  const moved = Math.hypot(after[0] - before[0], after[1] - before[1]);
  check(moved > 5, `moving the knee slider moves the drawn shin (${moved.toFixed(1)} px)`);
  // The IK handle sits on the selected link's origin: FK from the command
  // line, projected with the page's camera.
  await page.selectOption("#frame", "right_hand");
  await settle(page);
  const q = await page.evaluate(() => window.kinetree.state.q.slice());
  const joints = await page.evaluate(() => window.kinetree.state.model.joints.map((j) => [j.name, j.idx_q, j.nq]));
  const named = Object.fromEntries(joints.filter(([, , nq]) => nq === 1).map(([n, i]) => [n, q[i]]));
  const fk = JSON.parse(execFileSync(bin, ["fk", "builtin:humanoid", "--q", JSON.stringify(named)]).toString());
  const hand = fk.frames.right_hand.translation;
  const [hx, hy] = await page.evaluate((p) => window.kinetree.project(p), hand);
  const [gx, gy] = await page.evaluate(() => window.kinetree.targetScreen());
  const off = Math.hypot(hx - gx, hy - gy);
  check(off < 1, `the IK handle sits on right_hand (${off.toFixed(2)} px from its FK origin)`);
  // Drag the target: the pose and the reported error change.
  await page.selectOption("#frame", "right_fingertip");
  await settle(page);
  const q0 = await page.evaluate(() => window.kinetree.state.q.slice());
  const status0 = await page.textContent("#status");
  const [tx, ty] = await page.evaluate(() => window.kinetree.targetScreen());
  const box = await page.locator("#view").boundingBox();
  const sx = box.width / (await page.evaluate(() => document.getElementById("view").width));
  await page.mouse.move(box.x + tx * sx, box.y + ty * sx);
  await page.mouse.down();
  for (let k = 1; k <= 10; k++) await page.mouse.move(box.x + (tx + 6 * k) * sx, box.y + (ty - 4 * k) * sx);
  await page.mouse.up();
  await settle(page);
  const q1 = await page.evaluate(() => window.kinetree.state.q.slice());
  const status1 = await page.textContent("#status");
  const changed = q0.some((x, k) => Math.abs(x - q1[k]) > 1e-6);
  check(changed, "dragging the target changes the pose");
  check(status1 !== status0 && /error [0-9.]+ mm/.test(status1), `the reported error changes: "${status1}"`);
  // The workspace of the chosen frame as a point cloud.
  await page.check("#show-workspace");
  await page.waitForFunction(() => window.kinetree.state.workspace && window.kinetree.state.workspace.length > 1000);
  check(true, "the workspace point cloud is shown");
  await page.screenshot({ path: `${outDir}/humanoid-reach.png` });
  check(errors.length === 0, `no console errors (${errors.join("; ")})`);
  // Keyframes: two keys set from the sliders, exported as BVH, read back
  // by `kinetree sample` with the joints where the page posed them.
  await page.fill("#key-time", "0");
  await page.click("#set-key");
  await page.$eval('input[data-joint="left_knee"][data-index]', (el) => {
    el.value = 0.9;
    el.dispatchEvent(new Event("input"));
  });
  await settle(page);
  await page.fill("#key-time", "1");
  await page.click("#set-key");
  const ticks = await page.locator("#key-ticks .tick").count();
  check(ticks === 2, `two keys set, two ticks drawn (${ticks})`);
  const posed = await page.evaluate(() => {
    const { state } = window.kinetree;
    return Object.fromEntries(state.pose.names.map((n, i) => [n, state.pose.points[i]]));
  });
  await page.click("#export-bvh");
  await page.waitForFunction(() => window.kinetree.state.lastExport);
  await settle(page);
  const bytes = await page.evaluate(() => Array.from(window.kinetree.state.lastExport));
  writeFileSync(`${outDir}/keys.bvh`, Buffer.from(bytes));
  const sampled = JSON.parse(execFileSync(bin, ["sample", `${outDir}/keys.bvh`, "--times", "1"]).toString());
  const sampledJoints = sampled.frames[0].joints;
  let worst = 0;
  let compared = 0;
  for (const [name, p] of Object.entries(sampledJoints)) {
    if (!posed[name]) continue;
    worst = Math.max(worst, Math.hypot(p[0] - posed[name][0], p[1] - posed[name][1], p[2] - posed[name][2]));
    compared++;
  }
  check(compared > 10 && worst < 1e-4, `the exported BVH round-trips through kinetree sample (${compared} joints, ${worst.toExponential(1)} m)`);
  // Dragging the handle's z arrow moves the target along z only.
  const targetBefore = await page.evaluate(() => window.kinetree.state.target.slice());
  const [zx, zy] = await page.evaluate(() => window.kinetree.handleTips()[2]);
  await page.mouse.move(box.x + zx * sx, box.y + zy * sx);
  await page.mouse.down();
  for (let k = 1; k <= 5; k++) await page.mouse.move(box.x + zx * sx, box.y + (zy - 6 * k) * sx);
  await page.mouse.up();
  await settle(page);
  const targetAfter = await page.evaluate(() => window.kinetree.state.target.slice());
  const shift = targetAfter.map((c, k) => c - targetBefore[k]);
  check(Math.abs(shift[2]) > 1e-3 && Math.abs(shift[0]) < 1e-12 && Math.abs(shift[1]) < 1e-12,
    `the z arrow moves the target along z only (Δ ${shift.map((d) => d.toFixed(3)).join(", ")})`);
  // A second tab switching models leaves the first one's model alone.
  const other = await open(url);
  await other.page.selectOption("#model", "builtin:arm6");
  await other.page.waitForFunction(() => window.kinetree.state.model.nq === 6);
  await page.selectOption("#frame", "left_hand");
  await settle(page);
  const nq = await page.evaluate(() => window.kinetree.api("GET", "/api/model").then((m) => m.nq));
  check(nq === q.length, `a second tab's switch leaves this tab's model (nq ${nq})`);
  await other.context.close();
  await context.close();
  child.kill();
}

// 2. A BVH clip plays along its timeline.
if (bvh) {
  const { child, url } = await serve([bvh]);
  const { page, errors, context } = await open(url);
  check(await page.isVisible("#playback"), "a clip shows its timeline");
  const p0 = await page.evaluate(() => window.kinetree.state.pose.points.map((p) => p.slice()));
  await page.click("#play");
  await page.waitForTimeout(1500);
  await page.click("#play");
  await settle(page);
  const t = await page.evaluate(() => window.kinetree.state.time);
  const p1 = await page.evaluate(() => window.kinetree.state.pose.points);
  const shift = Math.max(...p1.map((p, i) => Math.hypot(p[0] - p0[i][0], p[1] - p0[i][1], p[2] - p0[i][2])));
  check(t > 0.5, `the timeline advanced to ${t.toFixed(3)} s`);
  check(shift > 0, `the pose changed along the clip (${shift.toFixed(3)} units)`);
  check(Number(await page.inputValue("#timeline")) > 0.5, "the timeline slider follows");
  await page.screenshot({ path: `${outDir}/clip.png` });
  check(errors.length === 0, `no console errors (${errors.join("; ")})`);
  await context.close();
  child.kill();
}

// 3. Panda with its COLLADA meshes: lit, on its links, fast enough.
if (corpus) {
  const { child, url } = await serve([`${corpus}/urdf/panda.urdf`]);
  const { page, errors, context } = await open(url);
  const stats = await glStats(page);
  check(stats.colours > 50, `panda's meshes are shaded (${stats.colours} colours, ${stats.drawn} pixels)`);
  // Each link's origin (inside its joint's housing) is covered by mesh:
  // its pixel changes when the meshes are hidden.
  const links = ["panda_link1", "panda_link2", "panda_link3", "panda_link4", "panda_link5", "panda_link6", "panda_link7"];
  const originPixels = () =>
    page.evaluate((names) => {
      const { state } = window.kinetree;
      return names.map((name) => {
        const k = state.model.frames.indexOf(name);
        const [x, y] = window.kinetree.project(state.pose.frame_points[k]);
        return window.kinetree.glPixel(x, y).join(",");
      });
    }, links);
  const withMeshes = await originPixels();
  await page.uncheck("#show-meshes");
  const without = await originPixels();
  await page.check("#show-meshes");
  const covered = links.filter((_, k) => withMeshes[k] !== without[k]).length;
  check(covered >= 6, `the meshes cover their links (${covered} of ${links.length} link origins)`);
  // A click on a link's mesh selects that link; the IK handle moves to its origin.
  const [cx, cy] = await page.evaluate(() => {
    const { state } = window.kinetree;
    return window.kinetree.project(state.pose.frame_points[state.model.frames.indexOf("panda_link4")]);
  });
  const view = await page.locator("#view").boundingBox();
  const ratio = view.width / (await page.evaluate(() => document.getElementById("view").width));
  await page.mouse.click(view.x + cx * ratio, view.y + cy * ratio);
  await settle(page);
  const picked = await page.inputValue("#frame");
  const handle = await page.evaluate(() => {
    const { state } = window.kinetree;
    const k = state.model.frames.indexOf(document.getElementById("frame").value);
    const [fx, fy] = window.kinetree.project(state.pose.frame_points[k]);
    const [tx, ty] = window.kinetree.targetScreen();
    return Math.hypot(fx - tx, fy - ty);
  });
  check(["panda_link3", "panda_link4", "panda_link5"].includes(picked) && handle < 1,
    `a click on panda_link4's housing selects ${picked}, the handle on its origin (${handle.toFixed(2)} px)`);
  // `kinetree render` with the viewer's camera draws the same picture: the
  // masks of the two (shapes against the background) overlap.
  await page.uncheck("#show-grid");
  await page.uncheck("#show-shadows");
  const cam = await viewCamera(page);
  const q = await page.evaluate(() => {
    const { state } = window.kinetree;
    return Object.fromEntries(state.model.joints.filter((j) => j.nq === 1).map((j) => [j.name, state.q[j.idx_q]]));
  });
  const shot = await glStats(page);
  execFileSync(bin, ["render", `${corpus}/urdf/panda.urdf`, "--q", JSON.stringify(q), `--view-camera=${cam.view.join(",")}`,
    "--size", `${cam.w}x${cam.h}`, "--no-grid", "-o", `${outDir}/panda-render.png`], { stdio: ["ignore", "ignore", "ignore"] });
  const overlap = maskOverlap(shot, readPng(`${outDir}/panda-render.png`), cam);
  console.log(`measure: panda render/viewer mask overlap ${(100 * overlap.share).toFixed(1)}% of ${overlap.either} pixels`);
  check(overlap.share >= 0.9, `render and the viewer draw the same panda (${(100 * overlap.share).toFixed(1)}% of the masks overlap)`);
  await page.check("#show-grid");
  const fps = await page.evaluate(() => window.kinetree.fps(2000));
  console.log(`measure: panda meshes ${fps.toFixed(1)} frames per second`);
  check(fps > 5, `panda draws at ${fps.toFixed(1)} frames per second`);
  await page.screenshot({ path: `${outDir}/panda.png` });
  // In software WebGL the meshes come simplified to the page's budget;
  // "full mesh detail" fetches them whole.
  const software = await page.evaluate(() => renderer.software);
  const drawn = await page.evaluate(() => renderer.triangles());
  await page.check("#full-detail");
  await page.waitForFunction((n) => renderer.triangles() !== n, drawn, { timeout: 15000 });
  const whole = await page.evaluate(() => renderer.triangles());
  check(whole === 134924 && (software ? drawn <= 20000 && drawn > 10000 : drawn === whole),
    `panda draws ${drawn} triangles by default, ${whole} at full detail`);
  const fullFps = await page.evaluate(() => window.kinetree.fps(2000));
  console.log(`measure: panda full detail (${whole} triangles) ${fullFps.toFixed(1)} frames per second`);
  check(errors.length === 0, `no console errors (${errors.join("; ")})`);
  await context.close();
  child.kill();
}

// 4. The skinned Fox: deformed on the GPU, moving along its clip.
if (corpus) {
  const { child, url } = await serve([`${corpus}/gltf/Fox.gltf`]);
  const { page, errors, context } = await open(url);
  const at = async (t) => {
    await seek(page, t);
    return glStats(page);
  };
  const a = await at(0.5);
  const b = await at(1.5);
  check(a.colours > 30 && a.drawn > 5000, `the Fox is drawn shaded (${a.colours} colours, ${a.drawn} pixels)`);
  let changed = 0;
  for (let i = 0; i < a.pixels.length; i += 4) if (a.pixels[i] !== b.pixels[i]) changed++;
  check(changed > 1000, `the skinned mesh moves between 0.5 s and 1.5 s (${changed} pixels changed)`);
  // `kinetree render` of the Fox at the same time and camera.
  await page.uncheck("#show-grid");
  await page.uncheck("#show-shadows");
  const still = await at(0.5);
  const cam = await viewCamera(page);
  execFileSync(bin, ["render", `${corpus}/gltf/Fox.gltf`, "--time", "0.5", `--view-camera=${cam.view.join(",")}`,
    "--size", `${cam.w}x${cam.h}`, "--no-grid", "-o", `${outDir}/fox-render.png`], { stdio: ["ignore", "ignore", "ignore"] });
  const overlap = maskOverlap(still, readPng(`${outDir}/fox-render.png`), cam);
  console.log(`measure: Fox render/viewer mask overlap ${(100 * overlap.share).toFixed(1)}% of ${overlap.either} pixels`);
  check(overlap.share >= 0.9 && overlap.either > 5000,
    `render and the viewer draw the same Fox at 0.5 s (${(100 * overlap.share).toFixed(1)}% of the masks overlap)`);
  await page.check("#show-grid");
  await page.check("#show-shadows");
  const fps = await page.evaluate(() => window.kinetree.fps(2000));
  console.log(`measure: Fox skinned ${fps.toFixed(1)} frames per second`);
  await page.screenshot({ path: `${outDir}/fox.png` });
  check(errors.length === 0, `no console errors (${errors.join("; ")})`);
  await context.close();
  child.kill();
}

// 5. A source beside its retargeted result (the repository's walk onto the
// built-in humanoid): its bones drawn in their own green, moving with the clip.
{
  const walk = new URL("../../tests/data/bvh/walk.bvh", import.meta.url).pathname;
  const motion = `${outDir}/walk-humanoid.jsonl`;
  execFileSync(bin, ["retarget", walk, "--to", "builtin:humanoid", "--out", motion], { stdio: ["ignore", "ignore", "ignore"] });
  const { child, url } = await serve(["builtin:humanoid", "--motion", motion, "--beside", walk]);
  const { page, errors, context } = await open(url);
  check(await page.isVisible("#beside-option"), "the beside option is shown");
  // Overlay pixels of the beside bones' colour (#2f8f4e), by their centre of mass.
  const green = () =>
    page.evaluate(() => {
      const c = document.getElementById("view");
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      let sx = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i + 3] > 200 && Math.abs(d[i] - 0x2f) + Math.abs(d[i + 1] - 0x8f) + Math.abs(d[i + 2] - 0x4e) < 30) {
          n++;
          sx += (i / 4) % c.width;
        }
      }
      return { n, x: n ? sx / n : 0 };
    });
  const at = async (t) => {
    await seek(page, t);
    return green();
  };
  const a = await at(0.2);
  const b = await at(1.5);
  check(a.n > 200, `the source's bones are drawn beside the model (${a.n} green pixels)`);
  check(Math.abs(a.x - b.x) > 3 || Math.abs(a.n - b.n) > 20, `they move with the clip (centre ${a.x.toFixed(0)} → ${b.x.toFixed(0)} px)`);
  await page.screenshot({ path: `${outDir}/beside.png` });
  await page.uncheck("#show-beside");
  const hidden = await green();
  check(hidden.n < 20, `unchecked, the source is not drawn (${hidden.n} green pixels)`);
  check(errors.length === 0, `no console errors (${errors.join("; ")})`);
  await context.close();
  child.kill();
}

await browser.close();
if (failures) {
  console.log(`${failures} browser check(s) failed`);
  process.exit(1);
}
console.log("all browser checks passed");
