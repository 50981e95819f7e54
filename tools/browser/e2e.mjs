// End-to-end test of `bfuse serve` in a real (headless) chromium: load the page, check that
// the robot and a wall are drawn where they are (pixels read off the canvas, against the
// map's own cells), drive with the keyboard, record, learn, run the learned controller, check
// that the page names the active primitives with their weights and vectors and who drives,
// take over from it with a key and hand back, learn again from the correction; assert that the
// robot moved, that the files exist, that no text overflows its panel at 1280 × 800 or at a
// phone's width, and that the page shows no error; save a screenshot.
//
// Usage: node e2e.mjs URL RECORDINGS_DIR SCREENSHOT.png OFFICE.pgm
// (OFFICE.pgm: the first world's map as `bfuse world export` writes it, the truth the drawn
// pixels are checked against.)
import { chromium } from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const [url, dir, screenshot, mapFile] = process.argv.slice(2);
const patience = { timeout: 60_000 };
const problems = [];
const fail = (why) => { throw new Error(why); };

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.bfuse && window.bfuse.state && window.bfuse.hello && window.bfuse.mapDrawn, null, patience);
  await checkDrawnWhereTheyAre(page);

  // Record while driving with the keyboard: ahead, a little left, a little right, ahead.
  await page.click("#record");
  await page.waitForFunction(() => window.bfuse.state.recording !== null, null, patience);
  await page.keyboard.down("ArrowUp");
  await page.waitForFunction(() => window.bfuse.state.recording >= 20, null, patience);
  for (const key of ["ArrowLeft", "ArrowRight"]) {
    await page.keyboard.down(key);
    const until = await page.evaluate(() => window.bfuse.state.recording + 5);
    await page.waitForFunction((n) => window.bfuse.state.recording >= n, until, patience);
    await page.keyboard.up(key);
  }
  await page.waitForFunction(() => window.bfuse.state.recording >= 60, null, patience);
  await page.keyboard.up("ArrowUp");
  await page.click("#record");
  await page.waitForFunction(() => window.bfuse.recordings.length > 0, null, patience);
  const demo = await page.evaluate(() => window.bfuse.demoPath);
  const moved = Math.hypot(demo.at(-1)[0] - demo[0][0], demo.at(-1)[1] - demo[0][1]);
  if (moved < 1.0) fail(`the robot moved only ${moved.toFixed(2)} m while recording`);

  // Learn (least squares: quick) and watch.
  await page.fill("#types", ""); // all 8 types: the BACs are long words
  await page.selectOption("#estimator", "ls");
  await page.click("#learn");
  await page.waitForFunction(() => window.bfuse.learned !== null, null, patience);
  await page.click("#run");
  await page.waitForFunction(() => window.bfuse.state.mode === "controller" && window.bfuse.runPath.length > 40, null, patience);
  await checkNamesWhatActs(page);
  await checkNothingOverflows(page);
  const run = await page.evaluate(() => window.bfuse.runPath);
  const driven = Math.hypot(run.at(-1)[0] - run[0][0], run.at(-1)[1] - run[0][1]);
  if (driven < 1.0) fail(`the learned controller moved only ${driven.toFixed(2)} m`);

  // Take over with a key: the page says you drive; let go: the controller drives again.
  const says = async (text) => page.waitForFunction((t) => document.getElementById("mode").textContent.startsWith(t), text, patience);
  await page.keyboard.down("ArrowRight");
  await page.waitForFunction(() => window.bfuse.state.driving === "person" && window.bfuse.state.correction > 15, null, patience);
  await says("you drive");
  await page.keyboard.up("ArrowRight");
  await page.waitForFunction(() => window.bfuse.state.driving === "controller", null, patience);
  await says("the learned controller drives");
  const learnedFirst = await page.evaluate(() => window.bfuse.learned);
  await page.click("#again");
  await page.waitForFunction((c) => window.bfuse.learned.controller !== c, learnedFirst.controller, patience);
  const again = await page.evaluate(() => window.bfuse.learned);
  if (again.traces.length !== 2) fail(`learned again from ${again.traces.length} traces: ${again.traces}`);

  const learned = learnedFirst;
  for (const file of [learned.file, learned.controller, again.controller, again.traces[1].split(":")[0]]) {
    if (!fs.existsSync(path.join(dir, file))) fail(`${file} is not in ${dir}`);
  }
  await checkNothingOverflows(page);
  const errors = await page.evaluate(() => window.bfuse.errors);
  problems.push(...errors.map((e) => `shown: ${e}`));
  await page.screenshot({ path: screenshot });
  if (problems.length) fail(problems.join("\n"));
  console.log(`browser e2e: recorded ${demo.length} states (${moved.toFixed(1)} m), learned ${learned.controller}, the controller drove ${driven.toFixed(1)} m, took over and handed back, learned ${again.controller} again; screenshot ${screenshot}`);
} finally {
  await browser.close();
}

// The map's cells as `bfuse world export` writes them (a P5 PGM, top row first) with its
// YAML beside it: occupied(x, y) in world metres.
function readMap(pgm) {
  const bytes = fs.readFileSync(pgm);
  const header = bytes.subarray(0, 64).toString("latin1").split(/\s+/);
  const [width, height] = [Number(header[1]), Number(header[2])];
  const data = bytes.subarray(bytes.length - width * height);
  const yaml = fs.readFileSync(pgm.replace(/\.pgm$/, ".yaml"), "utf8");
  const resolution = Number(/resolution: *([0-9.]+)/.exec(yaml)[1]);
  const origin = /origin: *\[([^\]]*)\]/.exec(yaml)[1].split(",").map(Number);
  const occupied = (x, y) => {
    const [i, j] = [Math.floor((x - origin[0]) / resolution), Math.floor((y - origin[1]) / resolution)];
    return data[(height - 1 - j) * width + i] < 100;
  };
  return { resolution, origin, occupied };
}

// Where a world point must be drawn, computed here rather than asked of the page: the map
// (hello's size and origin) fitted to the canvas, centred, north up, one scale in x and y.
async function expectedView(page) {
  const [hello, box] = await page.evaluate(() => [window.bfuse.hello, [document.getElementById("map").width, document.getElementById("map").height]]);
  const [W, H] = hello.size, [ox, oy] = hello.origin;
  const scale = Math.min(box[0] / W, box[1] / H);
  const left = (box[0] - W * scale) / 2, top = (box[1] - H * scale) / 2;
  return {
    scale,
    px: ([x, y]) => [left + (x - ox) * scale, top + (oy + H - y) * scale],
    world: ([u, v]) => [ox + (u - left) / scale, oy + H - (v - top) / scale],
  };
}

// The robot drawn at its pose and a wall where the map has it, each within one cell.
async function checkDrawnWhereTheyAre(page) {
  const map = readMap(mapFile);
  const state = await page.evaluate(() => window.bfuse.state);
  const [x, y, theta] = state.pose;
  // The office's first named start, mid-corridor, facing west.
  if (Math.hypot(x - 14, y) > 1e-6 || Math.abs(Math.abs(theta) - Math.PI) > 1e-3) fail(`not at the known start: ${state.pose}`);
  const v = await expectedView(page);
  const tolerance = map.resolution + 1 / v.scale;
  const pixels = await page.evaluate(() => {
    const c = document.getElementById("map");
    return { width: c.width, data: Array.from(c.getContext("2d").getImageData(0, 0, c.width, c.height).data) };
  });
  const rgb = (u, v) => { const i = 4 * (Math.round(v) * pixels.width + Math.round(u)); return pixels.data.slice(i, i + 3); };
  // The robot's disc: the centre of its pixels (the robot's own colour) near where it must be.
  const [ex, ey] = v.px([x, y]), reach = v.scale;
  let [sum, su, sv] = [0, 0, 0];
  for (let pv = Math.floor(ey - reach); pv <= ey + reach; pv++) {
    for (let pu = Math.floor(ex - reach); pu <= ex + reach; pu++) {
      const [r, g, b] = rgb(pu, pv);
      if (r === 0x94 && g === 0x67 && b === 0xbd) { sum++; su += pu + 0.5; sv += pv + 0.5; }
    }
  }
  if (sum < 10) fail(`no robot drawn within a metre of where it is (${x}, ${y}): ${sum} pixels`);
  const [dx, dy] = v.world([su / sum, sv / sum]);
  const off = Math.hypot(dx - x, dy - y);
  if (off > tolerance) fail(`the robot is drawn ${off.toFixed(3)} m from its pose (${x}, ${y}); at most ${tolerance.toFixed(3)}`);
  // The corridor's north wall 3.5 m behind the robot (no ray or arrow there): the first dark
  // pixel going north, against the first occupied cell of the map.
  const wx = x + 3.5;
  let wall = null;
  for (let cy = y; cy < y + 5; cy += map.resolution / 4) if (map.occupied(wx, cy)) { wall = cy; break; }
  if (wall === null) fail(`the map has no wall north of (${wx}, ${y})`);
  const [wu] = v.px([wx, y]);
  let drawn = null;
  for (let pv = Math.round(v.px([wx, y])[1]); pv > v.px([wx, y + 5])[1]; pv--) {
    const [r, g, b] = rgb(wu, pv);
    if (r < 100 && g < 100 && b < 100) { drawn = v.world([wu, pv + 0.5])[1]; break; }
  }
  if (drawn === null) fail(`no wall drawn north of (${wx}, ${y})`);
  if (Math.abs(drawn - wall) > tolerance) fail(`the wall at y = ${wall.toFixed(2)} m is drawn at y = ${drawn.toFixed(2)} m; at most ${tolerance.toFixed(3)} off`);
  const [fr, fg, fb] = rgb(...v.px([wx, y + 1]));
  if (Math.min(fr, fg, fb) < 200) fail(`the free corridor at (${wx}, ${y + 1}) is drawn (${fr}, ${fg}, ${fb}), not light`);
  console.log(`browser e2e: robot drawn ${off.toFixed(3)} m from its pose, the wall ${Math.abs(drawn - wall).toFixed(3)} m from where the map has it (one cell: ${map.resolution} m)`);
}

// While the learned controller drives, the page says so, and lists every active primitive
// with its weight in force and its vector, and where the weights came from.
async function checkNamesWhatActs(page) {
  await page.waitForFunction(() => window.bfuse.state.driving === "controller" && window.bfuse.state.fusion, null, patience);
  const [state, mode, fusion, unused, acting] = await page.evaluate(() => [
    window.bfuse.state, document.getElementById("mode").textContent,
    document.getElementById("fusion").textContent, document.getElementById("unused").textContent,
    [...document.getElementById("acting").tBodies[0].rows].map((row) => [...row.cells].map((cell) => cell.textContent))]);
  if (!mode.startsWith("the learned controller drives")) fail(`the page says "${mode}" while the controller drives`);
  const wanted = { own: "Fused with the weights learned", fallback: "Fallback:", untrained: "Untrained:" }[state.fusion.weights_from];
  if (!fusion.startsWith(wanted)) fail(`weights from ${state.fusion.weights_from}, the page says "${fusion}"`);
  const active = state.primitives.filter((p) => p.active);
  if (!active.some((p) => p.weight !== null)) fail(`no active primitive has a weight: ${JSON.stringify(active)}`);
  for (const p of active) {
    if (p.weight === null) {
      if (!unused.includes(p.name)) fail(`${p.name}, active but not weighed, is not named: "${unused}"`);
      continue;
    }
    const row = acting.find(([name]) => name === p.name);
    const vector = `(${p.vector[0].toFixed(2)}, ${p.vector[1].toFixed(2)})`;
    if (!row || row[1] !== p.weight.toFixed(2) || !row[2].includes(vector)) fail(`${p.name} (weight ${p.weight.toFixed(2)}, vector ${vector}) is not listed: ${JSON.stringify(acting)}`);
  }
}

// No text wider than its box, at 1280 × 800 and at a phone's width.
async function checkNothingOverflows(page) {
  for (const viewport of [{ width: 1280, height: 800 }, { width: 390, height: 844 }]) {
    await page.setViewportSize(viewport);
    await page.evaluate(() => new Promise((done) => requestAnimationFrame(() => done())));
    const over = await page.evaluate(() => {
      const found = [], page = document.documentElement, panel = document.getElementById("panel").getBoundingClientRect();
      if (page.scrollWidth > page.clientWidth + 1) found.push(`the page is ${page.scrollWidth} px wide in ${page.clientWidth}`);
      for (const el of document.querySelectorAll("#panel, #panel *")) {
        const box = el.getBoundingClientRect();
        if (box.width === 0) continue;
        const name = el.id ? `#${el.id}` : el.tagName.toLowerCase();
        if (el.clientWidth > 0 && el.scrollWidth > el.clientWidth + 1) found.push(`${name}: ${el.scrollWidth} px of text in ${el.clientWidth}`);
        if (box.right > panel.right + 1 || box.left < panel.left - 1) found.push(`${name} sticks out of the panel`);
      }
      return found;
    });
    if (over.length) fail(`at ${viewport.width} × ${viewport.height}: ${over.join("; ")}`);
  }
  await page.setViewportSize({ width: 1280, height: 800 });
}
