// End-to-end test of `bfuse serve` in a real (headless) chromium: load the page, drive with
// the keyboard, record, learn, run the learned controller, take over from it with a key and
// hand back, learn again from the correction; assert that the robot moved, that the page says
// who drives, that the files exist and that the page shows no error; save a screenshot.
//
// Usage: node e2e.mjs URL RECORDINGS_DIR SCREENSHOT.png
import { chromium } from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const [url, dir, screenshot] = process.argv.slice(2);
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
  const page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.bfuse && window.bfuse.state && window.bfuse.hello, null, patience);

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
  await page.fill("#types", "ROF,AOS,AO");
  await page.selectOption("#estimator", "ls");
  await page.click("#learn");
  await page.waitForFunction(() => window.bfuse.learned !== null, null, patience);
  await page.click("#run");
  await page.waitForFunction(() => window.bfuse.state.mode === "controller" && window.bfuse.runPath.length > 40, null, patience);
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
  const errors = await page.evaluate(() => window.bfuse.errors);
  problems.push(...errors.map((e) => `shown: ${e}`));
  await page.screenshot({ path: screenshot });
  if (problems.length) fail(problems.join("\n"));
  console.log(`browser e2e: recorded ${demo.length} states (${moved.toFixed(1)} m), learned ${learned.controller}, the controller drove ${driven.toFixed(1)} m, took over and handed back, learned ${again.controller} again; screenshot ${screenshot}`);
} finally {
  await browser.close();
}
