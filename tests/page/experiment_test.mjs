// The experiment page in a real headless browser (Debian's chromium through playwright-core):
// `selective pairs` makes a still pair and a sequence pair; the page, at a tenth of the
// protocol's timings, must show the stimuli in the manifest's order on the protocol's schedule,
// take the key presses the test makes, and download a CSV that `selective analyze` reads with
// the same answers.
//
// How the timing is checked without a wall-clock upper bound (which a loaded machine, e.g.
// `ctest -j2`, can always exceed): an init script records, in one log and in the order they
// happen, every change of what is on screen (a MutationObserver with old values, so that no
// intermediate state is lost), every timer the page's own code asks for (setTimeout, with its
// delay), the firing of each, and each key the page's handler receives. Every firing and key
// press opens a "task" tag that stays on for the microtasks that follow it in the same task.
// From that log the test checks exactly:
//   - the screens, in order: per pair each stimulus of the first (each frame of a sequence its
//     own screen: a frame skipped or shown twice changes the list), a blank, each of the
//     second, a pause; no other screen that the page put a timer on;
//   - what the page scheduled for each screen: the sum of the delays it asked for equals the
//     protocol's (5 s per still, 1/fps per frame, 5 s blank, 10 s pause, all x scale);
//   - that each screen lasted exactly its schedule: it ended only after its timers fired, and in
//     the very task in which the last of them fired (the pause: in the task of the later of its
//     timer and the answer key), so the page added no wait of its own. This is the upper bound:
//     how late a timer fires is the browser's and the load's, and is not checked;
// and, in the page's clock, only lower bounds, which hold under any load. A screen's start is
// stamped before the page's timer is armed (the log is flushed as setTimeout is called) and its
// end after the timer fired, so a renderer descheduled anywhere only lengthens what is measured
// (stamping in the observer's callback instead, as this test once did, once measured a 500 ms
// still at 412 ms with two busy loops beside two runs); chromium runs a DOM timer no sooner
// than its delay truncated to whole ms (WebIDL long), so each screen is up at least that, less
// 0.5 ms for performance.now()'s coarsening (100 us without cross-origin isolation).
// The only wall-clock limits are the waits for the pauses and the download (20 s each, for a
// pair scheduled at 2.5 s): they catch a hung page, not a slow one.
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
const scale = 0.1;  // 5 s -> 500 ms; a sequence's frame at 24 fps -> 4.17 ms (setTimeout: 4)
// The test needs both kinds: a still pair and a sequence pair of more than one frame.
if (!manifest.pairs.some((p) => p.first.length === 1 && p.second.length === 1) ||
    !manifest.pairs.some((p) => p.first.length > 1 && p.second.length > 1))
  fail("the manifest lacks a still pair or a sequence pair: " + JSON.stringify(manifest.pairs));

// Runs in the page before its own script. Nothing here changes what the page does: the
// wrappers pass every call through and only note it.
function instrument() {
  const log = (window.__log = []);
  const realSetTimeout = window.setTimeout.bind(window);
  const realMicrotask = window.queueMicrotask.bind(window);
  // The page's own calls, not playwright's (its scripts are not experiment.html).
  const fromPage = () => /experiment\.html/.test(new Error().stack);
  let task = 0, tasks = 0;
  // Tags what follows, until the microtasks of this task have run (100 hops: the page's await
  // chains are a few deep). The next task always starts untagged.
  const begin = () => {
    const id = ++tasks;
    task = id;
    let hops = 0;
    const hop = () => {
      if (++hops < 100) realMicrotask(hop);
      else if (task === id) task = 0;
    };
    realMicrotask(hop);
    return id;
  };
  let observer = null;
  const record = (records) => {
    const t = performance.now();
    records.forEach((r, i) => {
      const next = records.slice(i + 1).find((n) => n.target === r.target &&
                                                     n.attributeName === r.attributeName);
      log.push({ k: "dom", el: r.target.id, attr: r.attributeName, t, task,
                 value: next ? next.oldValue : r.target.getAttribute(r.attributeName) });
    });
  };
  const flush = () => { if (observer) record(observer.takeRecords()); };
  const note = (e) => {
    flush();
    e.t = performance.now();
    e.task = task;
    log.push(e);
  };
  let timers = 0;
  window.setTimeout = function (fn, ms, ...rest) {
    if (!fromPage() || typeof fn !== "function") return realSetTimeout(fn, ms, ...rest);
    const id = ++timers;
    note({ k: "timer", id, ms: Number(ms) });
    return realSetTimeout(() => {
      flush();
      begin();
      note({ k: "fired", id });
      fn(...rest);
    }, ms);
  };
  // Another clock would be a schedule this test does not read: noted, and the test fails.
  for (const name of ["setInterval", "requestAnimationFrame", "requestIdleCallback"]) {
    const real = window[name];
    if (real)
      window[name] = function (...args) {
        if (fromPage()) note({ k: "clock", name });
        return real.apply(window, args);
      };
  }
  const realAdd = EventTarget.prototype.addEventListener;
  EventTarget.prototype.addEventListener = function (type, listener, options) {
    if (this === document && type === "keydown" && typeof listener === "function" &&
        fromPage()) {
      const inner = listener;
      listener = function (e) {
        flush();
        begin();
        note({ k: "key", key: e.key });
        return inner.call(this, e);
      };
    }
    return realAdd.call(this, type, listener, options);
  };
  document.addEventListener("DOMContentLoaded", () => {
    const watched = { image: ["src", "style"], stage: ["style"], intro: ["class"],
                      pause: ["class"], done: ["class"] };
    observer = new MutationObserver(record);
    for (const [id, attributes] of Object.entries(watched)) {
      const el = document.getElementById(id);
      if (!el) continue;  // the analysis says what is missing
      for (const a of attributes)
        log.push({ k: "dom", el: id, attr: a, value: el.getAttribute(a), t: performance.now(),
                   task: 0 });
      observer.observe(el, { attributes: true, attributeOldValue: true,
                             attributeFilter: attributes });
    }
  });
}

// What is on screen after each change of the watched attributes.
function screens(log) {
  const st = { image: {}, stage: {}, intro: {}, pause: {}, done: {} };
  const up = (id) => !/\bhidden\b/.test(st[id].class || "");
  const screen = () => {
    if (up("done")) return "done";
    if (up("pause")) return "pause";
    if (up("intro")) return "intro";
    if (!/display:\s*block/.test(st.stage.style || "")) return "none";
    const hidden = /visibility:\s*(hidden|collapse)/.test(st.image.style || "");
    return !hidden && st.image.src ? "stimulus " + st.image.src : "blank";
  };
  const out = [];
  let current = null;
  log.forEach((e, index) => {
    if (e.k === "dom") {
      st[e.el][e.attr] = e.value;
      const now = screen();
      // A frame set again while it is up is shown twice: a new screen.
      const again = e.el === "image" && e.attr === "src" && now.startsWith("stimulus ");
      if (current && now === current.label && !again) return;
      if (current) current.end = { index, t: e.t, task: e.task };
      current = { label: now, t: e.t, index, events: [] };
      out.push(current);
    } else if (current) current.events.push({ ...e, index });
  });
  return out;
}

const browser = await chromium.launch({ executablePath: "/usr/bin/chromium",
                                        args: ["--no-sandbox", "--allow-file-access-from-files"] });
try {
  const page = await browser.newPage({ acceptDownloads: true });
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.addInitScript(instrument);
  await page.goto("file://" + path.join(dir, "experiment.html") +
                  `?time=${scale}&participant=tester`);
  await page.keyboard.press("Enter");
  const picks = [];
  // These timeouts only catch a page that hangs (see the top).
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

  // The screens, in order. Screens the page put no timer on are the steps between (the intro,
  // the stage shown before its image is set, the end); a missing blank or pause still fails,
  // as the expected list has it and the page's list does not. A timer belongs to the screen
  // that was up when the page asked for it.
  const log = await page.evaluate(() => window.__log);
  for (const e of log.filter((e) => e.k === "clock"))
    fail(`the page called ${e.name}: this test reads a schedule of setTimeout only`);
  const all = screens(log);
  const timed = all.filter((s) => s.label.startsWith("stimulus ") ||
                                  s.events.some((e) => e.k === "timer"));
  const want = [];  // [label, what, protocol's ms]
  for (const p of manifest.pairs) {
    const fps = p.fps || 24;
    const stimulus = (list, n) => list.forEach((src, k) => want.push(
      ["stimulus " + src, `${p.id}: stimulus ${n}, ` + (list.length === 1 ? "the still " + src
        : `frame ${k + 1} of ${list.length} (${src})`),
       list.length === 1 ? 5000 * scale : 1000 / fps * scale]));
    stimulus(p.first, 1);
    want.push(["blank", `${p.id}: the blank`, 5000 * scale]);
    stimulus(p.second, 2);
    want.push(["pause", `${p.id}: the pause`, 10000 * scale]);
  }
  const labels = timed.map((s) => s.label), wanted = want.map((w) => w[0]);
  if (JSON.stringify(labels) !== JSON.stringify(wanted))
    fail("the screens were\n  " + labels.join("\n  ") + "\nthe protocol's are\n  " +
         wanted.join("\n  "));
  else
    timed.forEach((s, i) => {
      const [label, what, ms] = want[i];
      if (!s.end) return fail(`${what} never ended`);
      const timers = s.events.filter((e) => e.k === "timer");
      const scheduled = timers.reduce((sum, e) => sum + e.ms, 0);
      // Exact up to the order of floating-point operations (the page and the test compute the
      // same products); a nanosecond is far below any real mistake.
      if (Math.abs(scheduled - ms) > 1e-6)
        fail(`${what}: the page scheduled ` + (timers.length ? timers.map((e) => e.ms)
             .join(" + ") + " ms" : "no timer") + `, the protocol says ${ms} ms`);
      const fired = timers.map((timer) => log.findIndex((e) => e.k === "fired" &&
                                                                e.id === timer.id));
      if (fired.some((f) => f < 0 || f > s.end.index))
        fail(`${what} ended before its timers fired`);
      // What ended the screen: the last of its timers to fire, or for the pause the later of
      // its timer and the answer (the page waits for both).
      let last = Math.max(...fired);
      if (label === "pause") {
        const key = s.events.find((e) => e.k === "key" && (e.key === "1" || e.key === "2"));
        if (!key) fail(`${what} ended without an answer`);
        else last = Math.max(last, key.index);
      }
      if (last >= 0 && last <= s.end.index && log[last].task !== s.end.task)
        fail(`${what} did not end in the task of its last ${label === "pause" ? "timer or key"
             : "timer"} (${log[last].k} at ${log[last].t.toFixed(1)} ms; ended ` +
             `${s.end.t.toFixed(1)} ms): the page waited on something else`);
      // The clock's only safe side: never early (see the top). Catches a screen cut short by
      // anything but its timer, which the checks above would also name.
      const took = s.end.t - s.t, floor = Math.floor(ms) - 0.5;
      if (!(took >= floor))
        fail(`${what}: up ${took.toFixed(2)} ms, under the protocol's ${ms} ms`);
    });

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
