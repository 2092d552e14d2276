// Frames per second of `kinetree view` in headless Chromium (Debian's),
// as BENCHMARKS.md reports them: the page drawing continuously for 3 s,
// RUNS times in one page, and the time to the first picture.
// usage: node bench/view_fps.mjs KINETREE_BIN MODEL [RUNS] [--full-detail]
// (playwright-core from .ci/browser: `cd .ci/browser && npm install` first)
import { chromium } from "../.ci/browser/node_modules/playwright-core/index.mjs";
import { spawn } from "node:child_process";

const args = process.argv.slice(2);
const full = args.includes("--full-detail");
const [bin, model, runs = "5"] = args.filter((a) => a !== "--full-detail");
const server = spawn(bin, ["view", model, "--port", "0"], { stdio: ["ignore", "pipe", "ignore"] });
const url = await new Promise((resolve, reject) => {
  let text = "";
  server.stdout.on("data", (d) => {
    text += d;
    const m = text.match(/http:\/\/127\.0\.0\.1:\d+\/\S*/);
    if (m) resolve(m[0]);
  });
  server.on("exit", (code) => reject(new Error(`kinetree view exited with ${code}`)));
});
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"],
});
try {
  const page = await (await browser.newContext({ viewport: { width: 1280, height: 720 } })).newPage();
  const start = Date.now();
  await page.goto(url);
  await page.waitForFunction(() => window.kinetree && window.kinetree.ready, null, { timeout: 30000 });
  const ready = Date.now() - start;
  if (full) {
    const drawn = await page.evaluate(() => renderer.triangles());
    await page.check("#full-detail");
    await page.waitForFunction((n) => renderer.triangles() !== n, drawn, { timeout: 30000 });
  }
  const triangles = await page.evaluate(() => renderer.triangles());
  await page.waitForTimeout(1000);
  const fps = [];
  for (let i = 0; i < Number(runs); i++) fps.push(await page.evaluate(() => window.kinetree.fps(3000)));
  fps.sort((a, b) => a - b);
  console.log(`${model}: ${triangles} triangles, first picture ${(ready / 1000).toFixed(2)} s, ` +
    `frames per second ${fps.map((x) => x.toFixed(1)).join(" ")} (median ${fps[Math.floor(fps.length / 2)].toFixed(1)})`);
} finally {
  await browser.close();
  server.kill();
}
