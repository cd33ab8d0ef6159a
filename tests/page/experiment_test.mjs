// The experiment page in a real headless browser (Debian's chromium through playwright-core):
// `selective pairs` makes a still pair and a sequence pair; the page, at a tenth of the
// protocol's timings, must show the stimuli in the manifest's order for the protocol's
// durations, take the key presses the test makes, and download a CSV that `selective analyze`
// reads with the same answers.
//
//   node tests/page/experiment_test.mjs SELECTIVE_BINARY SCENES_DIR
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { chromium } from "playwright-core";

const [selective, scenes] = process.argv.slice(2);
if (!selective || !scenes) throw new Error("usage: experiment_test.mjs SELECTIVE SCENES_DIR");
const dir = fs.mkdtempSync(path.join(os.tmpdir(), "sel-page-"));
const fail = (message) => {
  console.error("FAILED: " + message);
  process.exitCode = 1;
};

execFileSync(selective, ["pairs", path.join(scenes, "cornell.json"),
                         path.join(scenes, "test_room.json"), "--out", dir, "--width", "48",
                         "--height", "48", "--frames", "0-2", "--quiet"]);
const manifest = JSON.parse(fs.readFileSync(path.join(dir, "manifest.json"), "utf8"));
const scale = 0.1;  // 5 s -> 500 ms; a sequence's frame at 24 fps -> 4.2 ms

const browser = await chromium.launch({ executablePath: "/usr/bin/chromium",
                                        args: ["--no-sandbox", "--allow-file-access-from-files"] });
try {
  const page = await browser.newPage({ acceptDownloads: true });
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  // Every change of the stage's image, and of its visibility, with the page's clock.
  await page.addInitScript(() => {
    window.__shown = [];
    const watch = () => {
      const img = document.getElementById("image");
      if (!img) return setTimeout(watch, 5);
      new MutationObserver(() => {
        window.__shown.push({ src: img.getAttribute("src"), visible: img.style.visibility,
                              t: performance.now() });
      }).observe(img, { attributes: true, attributeFilter: ["src", "style"] });
    };
    watch();
  });
  await page.goto("file://" + path.join(dir, "experiment.html") +
                  `?time=${scale}&participant=tester`);
  await page.keyboard.press("Enter");
  const picks = [];
  for (let i = 0; i < manifest.pairs.length; ++i) {
    await page.waitForFunction((n) => {
      const pause = document.getElementById("pause");
      return !pause.classList.contains("hidden") &&
             document.getElementById("progress").textContent.startsWith("Pair " + n + " ");
    }, i + 1, { timeout: 20000 });
    const key = i % 2 === 0 ? "1" : "2";
    picks.push(key);
    await page.keyboard.press(key);
  }
  const download = await page.waitForEvent("download", { timeout: 20000 });
  const answers = path.join(dir, "answers.csv");
  await download.saveAs(answers);
  if (errors.length) fail("page errors: " + errors.join("; "));

  // The order and the durations.
  const shown = await page.evaluate(() => window.__shown);
  const starts = [];
  for (const e of shown)
    if (e.visible === "visible" && (!starts.length || starts[starts.length - 1].src !== e.src ||
                                    starts[starts.length - 1].hidden))
      starts.push({ src: e.src, t: e.t });
    else if (e.visible === "hidden" && starts.length) starts[starts.length - 1].hidden = e.t;
  const expected = manifest.pairs.flatMap((p) => p.first.concat(p.second));
  const order = starts.map((s) => s.src);
  if (JSON.stringify(order) !== JSON.stringify(expected))
    fail("shown " + JSON.stringify(order) + ", manifest " + JSON.stringify(expected));
  // A still stays up 5 s x scale, a sequence's frame 1/fps x scale; 5 s x scale of blank
  // between the two of a pair and at least 10 s x scale of pause before the next pair. Timers
  // never fire early; the observer's clock is coarse at a few milliseconds, which matters only
  // for the 4 ms frames.
  const span = (src) => {
    const i = starts.findIndex((x) => x.src === src);
    if (i < 0) return null;
    const s = starts[i];
    return { t: s.t, end: s.hidden !== undefined ? s.hidden : starts[i + 1] ? starts[i + 1].t : NaN };
  };
  const within = (what, took, want, low) => {
    if (!(took >= want * low - 2 && took <= want + 250))
      fail(`${what}: ${took.toFixed(1)} ms, the protocol says ${want.toFixed(1)} ms`);
  };
  let previous_end = null;
  for (const p of manifest.pairs) {
    for (const list of [p.first, p.second]) {
      const still = list.length === 1;
      for (const src of list) {
        const s = span(src);
        if (s && !Number.isNaN(s.end))
          within(src + " shown", s.end - s.t, still ? 5000 * scale : 1000 / p.fps * scale,
                 still ? 0.98 : 0.5);
      }
    }
    const a = span(p.first[p.first.length - 1]), b = span(p.second[0]);
    if (a && b) within(p.id + " blank", b.t - a.end, 5000 * scale, 0.98);
    const first = span(p.first[0]);
    if (previous_end !== null && first && first.t - previous_end < 10000 * scale * 0.98)
      fail(`${p.id} started ${(first.t - previous_end).toFixed(1)} ms after the last pair`);
    const last = span(p.second[p.second.length - 1]);
    previous_end = last ? last.end : null;
  }

  // The CSV, and what `selective analyze` makes of it.
  const csv = fs.readFileSync(answers, "utf8").trim().split("\n");
  if (csv[0] !== "participant,pair,picked,response_ms") fail("header " + csv[0]);
  for (let i = 0; i < manifest.pairs.length; ++i) {
    const [who, pair, picked] = csv[i + 1].split(",");
    if (who !== "tester" || pair !== manifest.pairs[i].id || picked !== picks[i])
      fail("answer " + csv[i + 1] + ", expected tester," + manifest.pairs[i].id + "," + picks[i]);
  }
  const report = execFileSync(selective, ["analyze", answers, "--manifest",
                                          path.join(dir, "manifest.json")]).toString();
  if (!report.includes(`${manifest.pairs.length} answers from 1 participants`))
    fail("analyze says: " + report);
  for (let i = 0; i < manifest.pairs.length; ++i) {
    const hit = Number(picks[i]) === manifest.pairs[i].reference ? 1 : 0;
    if (!report.includes(`| ${manifest.pairs[i].id} | ${manifest.pairs[i].scene} | 1 | ${hit} |`))
      fail(`analyze's row for ${manifest.pairs[i].id}: ` + report);
  }
} finally {
  await browser.close();
  fs.rmSync(dir, { recursive: true, force: true });
}
if (!process.exitCode) console.log("experiment page: the protocol ran and analyze read the answers");
