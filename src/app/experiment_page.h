// The 2AFC experiment page `selective pairs` writes beside its stimuli: one self-contained HTML
// file (no network, no server: it opens from disk, or from any static server), with the
// manifest's pairs inlined so that no file has to be fetched but the images.
//
// Protocol (the paper's section 6): an introduction and a participant id; then per pair, in the
// manifest's order, stimulus 1 full screen for 5 s (a still) or played once (a sequence, at the
// scene's frame rate), a blank 5 s, stimulus 2 the same way, then a pause of 10 s in which the
// observer presses 1 or 2 for the one of higher quality (the next pair waits for an answer and
// for the 10 s). At the end the answers (participant, pair, picked, response_ms) are offered as
// a CSV download, the format `selective analyze` reads. `?time=F` scales every duration by F
// (tests use a small F); `?participant=ID` fills in the id.
#pragma once

namespace sel::app {

// The page with `MANIFEST_JSON` replaced by the manifest object.
inline const char* kExperimentPage = R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>Image quality experiment</title>
<style>
  html, body { margin: 0; height: 100%; background: #000; color: #ddd;
               font-family: sans-serif; }
  #intro, #pause, #done { max-width: 40em; margin: 10vh auto; line-height: 1.5; }
  #stage { position: fixed; inset: 0; display: none; background: #000; }
  #stage img { width: 100%; height: 100%; object-fit: contain; }
  .hidden { display: none; }
  kbd { border: 1px solid #888; border-radius: 3px; padding: 0 0.3em; }
</style>
</head>
<body>
<div id="intro">
  <h1>Which image looks better?</h1>
  <p>You will see <span id="count"></span> pairs of images or short animations, one after the
  other, each filling the screen, with a blank screen between them. After each pair, press
  <kbd>1</kbd> if the first looked better, or <kbd>2</kbd> if the second did. If you cannot tell,
  choose the one you think is better: there is always an answer.</p>
  <p><label>Participant id: <input id="participant" autocomplete="off"></label></p>
  <p>Press <kbd>Enter</kbd> to start.</p>
  <p id="intro-error" style="color:#f66"></p>
</div>
<div id="stage"><img id="image" alt=""></div>
<div id="pause" class="hidden">
  <h1>Which was better?</h1>
  <p>Press <kbd>1</kbd> for the first, <kbd>2</kbd> for the second.</p>
  <p id="progress"></p>
</div>
<div id="done" class="hidden">
  <h1>Thank you</h1>
  <p>Your answers are saved as <a id="download" download="answers.csv">answers.csv</a>
  (click the link if the download did not start).</p>
</div>
<script>
"use strict";
const MANIFEST = MANIFEST_JSON;
const params = new URLSearchParams(location.search);
const scale = Math.max(0, parseFloat(params.get("time") || "1")) || 1;
const SHOW_MS = 5000 * scale, BLANK_MS = 5000 * scale, PAUSE_MS = 10000 * scale;
const $ = (id) => document.getElementById(id);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const answers = [];
let participant = "";
let waitingKey = null;  // resolves with "1" or "2" while the pause accepts an answer

$("count").textContent = MANIFEST.pairs.length;
if (params.get("participant")) $("participant").value = params.get("participant");

// Every image of the experiment, loaded before the first pair.
const cache = new Map();
function load(src) {
  if (!cache.has(src))
    cache.set(src, new Promise((resolve, reject) => {
      const img = new Image();
      img.onload = () => resolve(img);
      img.onerror = () => reject(new Error("cannot load " + src));
      img.src = src;
    }));
  return cache.get(src);
}

function show(which) {
  for (const id of ["intro", "pause", "done"]) $(id).classList.add("hidden");
  $("stage").style.display = which === "stage" ? "block" : "none";
  if (which !== "stage") $(which).classList.remove("hidden");
}

async function present(files, fps) {
  show("stage");
  const img = $("image");
  if (files.length === 1) {
    img.src = files[0];
    img.style.visibility = "visible";
    await sleep(SHOW_MS);
  } else {
    const frame = 1000 / fps * scale;
    for (const f of files) {
      img.src = f;
      img.style.visibility = "visible";
      await sleep(frame);
    }
  }
  img.style.visibility = "hidden";  // the blank screen
}

function csv(v) {
  const s = String(v);
  return /[",\n]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
}

function finish() {
  const lines = ["participant,pair,picked,response_ms"];
  for (const a of answers)
    lines.push([a.participant, a.pair, a.picked, a.response_ms].map(csv).join(","));
  const blob = new Blob([lines.join("\n") + "\n"], { type: "text/csv" });
  const link = $("download");
  link.href = URL.createObjectURL(blob);
  link.download = "answers-" + participant.replace(/[^A-Za-z0-9_-]/g, "_") + ".csv";
  document.title = "Image quality experiment: done";
  show("done");
  link.click();
}

async function run() {
  await Promise.all(MANIFEST.pairs.flatMap((p) => p.first.concat(p.second)).map(load));
  for (let i = 0; i < MANIFEST.pairs.length; ++i) {
    const p = MANIFEST.pairs[i];
    document.title = "Image quality experiment: pair " + (i + 1);
    await present(p.first, p.fps || 24);
    await sleep(BLANK_MS);
    await present(p.second, p.fps || 24);
    show("pause");
    $("progress").textContent = "Pair " + (i + 1) + " of " + MANIFEST.pairs.length + ".";
    const asked = performance.now();
    const pause = sleep(PAUSE_MS);
    const key = await new Promise((resolve) => { waitingKey = resolve; });
    waitingKey = null;
    answers.push({ participant, pair: p.id, picked: key,
                   response_ms: Math.round(performance.now() - asked) });
    await pause;
  }
  finish();
}

document.addEventListener("keydown", (e) => {
  if (!$("intro").classList.contains("hidden") && e.key === "Enter") {
    participant = $("participant").value.trim();
    if (!participant) { $("intro-error").textContent = "Please enter a participant id."; return; }
    if (document.documentElement.requestFullscreen)
      document.documentElement.requestFullscreen().catch(() => {});
    run().catch((err) => { show("intro"); $("intro-error").textContent = err.message; });
    return;
  }
  if (waitingKey && (e.key === "1" || e.key === "2")) waitingKey(e.key);
});
</script>
</body>
</html>
)HTML";

}  // namespace sel::app
