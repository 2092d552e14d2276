// Browser tests of `kinetree view` in a real headless Chromium (Debian's),
// driven by playwright-core. usage: node view.test.mjs KINETREE_BIN OUT_DIR [BVH]
// Screenshots go to OUT_DIR; the clip checks run where a BVH file is given.
import { chromium } from "playwright-core";
import { spawn, execFileSync } from "node:child_process";
import { mkdirSync } from "node:fs";

const [bin, outDir = "target/browser", bvh] = process.argv.slice(2);
mkdirSync(outDir, { recursive: true });
let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? "ok" : "FAILED"}: ${what}`);
  if (!ok) failures++;
};

function serve(args) {
  return new Promise((resolve, reject) => {
    const child = spawn(bin, ["view", ...args, "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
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

const inked = (page) =>
  page.evaluate(() => {
    const c = document.getElementById("view");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 200 || d[i + 1] < 200 || d[i + 2] < 200) n++;
    return n;
  });

const settle = (page) => page.waitForFunction(() => !window.kinetree.state.busy && !window.kinetree.state.pending);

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

await browser.close();
if (failures) {
  console.log(`${failures} browser check(s) failed`);
  process.exit(1);
}
console.log("all browser checks passed");
