#include "serve/page.hpp"

namespace slidelink::serve {

// A request for a frame is always open (GET frame?after=SEQ: the server
// answers when a newer one exists); input goes in batches, one POST in
// flight at a time, moves coalesced. window.slidelink exposes the counters
// the browser test reads (latencies: input event to the frame that shows it).
const char* const kPageHtml = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>slidelink serve</title>
<style>
html, body { margin: 0; height: 100%; background: #16191f; color: #c8ccd4; font: 13px sans-serif; overflow: hidden; }
#view { outline: none; overflow: hidden; }
#screen { display: block; width: 100%; height: 100%; pointer-events: none; user-select: none; }
#bar { position: fixed; left: 0; right: 0; bottom: 0; height: 24px; line-height: 24px; padding: 0 8px;
       background: #1e222a; white-space: nowrap; overflow: hidden; display: flex; gap: 14px; }
#bar a { color: #4fd1c5; margin-left: 6px; }
#info { color: #8a909c; flex: none; }
/* Newest recording first: the oldest are the ones cut at the right edge, and "all" lists them. */
#downloads { flex: 1 1 auto; overflow: hidden; }
#downloads .rec { margin-right: 14px; }
#all { flex: none; color: #4fd1c5; background: none; border: 0; font: inherit; cursor: pointer; display: none; }
#list { position: fixed; right: 0; bottom: 24px; max-height: 50vh; overflow: auto; background: #1e222a; padding: 6px 10px;
        display: none; line-height: 20px; }
#list a { color: #4fd1c5; margin-left: 6px; }
#dead { position: fixed; left: 0; right: 0; top: 0; bottom: 24px; display: none; align-items: center; justify-content: center;
        background: rgba(10, 12, 16, 0.72); color: #ff8a80; font: bold 20px sans-serif; text-align: center; pointer-events: none; }
#bar.dead { background: #5c1d1d; }
#bar.dead #info { color: #ffd0cc; }
</style></head>
<body><div id="view" tabindex="0"><canvas id="screen"></canvas></div>
<div id="dead"></div>
<div id="list"></div>
<div id="bar"><span id="info">connecting</span><span id="downloads"></span><button id="all"></button></div>
<script>
"use strict";
const BAR = 24, MAXW = 1920, MAXH = 1080;
const cv = document.getElementById("view");  // takes the input
const screen = document.getElementById("screen");  // the newest frame
// No alpha: the frames are opaque, and the compositor need not blend them.
const ctx = screen.getContext("2d", { alpha: false });
const info = document.getElementById("info"), downloads = document.getElementById("downloads");
const all = document.getElementById("all"), list = document.getElementById("list"), dead = document.getElementById("dead");
const bar = document.getElementById("bar");
all.addEventListener("click", () => { list.style.display = list.style.display === "block" ? "none" : "block"; });
// A server that does not answer: said over the picture, which is only the last frame it sent.
function connection(ok, why) {
  S.dead = !ok;
  bar.classList.toggle("dead", !ok);
  dead.style.display = ok ? "none" : "flex";
  screen.style.filter = ok ? "" : "grayscale(1) brightness(0.6)";
  if (!ok) {
    dead.textContent = "slidelink serve is not answering (" + why + "): the picture is its last frame, not live. Retrying...";
    info.textContent = "disconnected, retrying";
  }
}
const S = window.slidelink = { seq: 0, ack: -1, inputSeq: 0, sentAt: new Map(), latencies: [], unchanged: 0,
                               frames: 0, time: NaN, run: 0, records: 0, status: null, frameLog: [], failed: "",
                               postErrors: 0, rejected: 0 };
const AHEAD_PARAM = new URLSearchParams(location.search).get("ahead");
// This page's view: frames of its own size, its own widgets (serve/session.cpp).
const VIEW = S.view = Array.from(crypto.getRandomValues(new Uint8Array(8)), b => b.toString(16).padStart(2, "0")).join("");
history.replaceState(null, "", location.pathname);  // the token lives in the cookie from here on

let queue = [], inflight = false, sizeSent = "";
function viewSize() {
  return [Math.max(64, Math.min(MAXW, innerWidth | 0)), Math.max(64, Math.min(MAXH, (innerHeight - BAR) | 0))];
}
function layout() {
  const [w, h] = viewSize();
  cv.style.width = w + "px"; cv.style.height = h + "px";
  flush();
}
function push(ev, stamp) {
  const last = queue[queue.length - 1];
  if (ev[0] === "m" && last && last[0] === "m") queue[queue.length - 1] = ev;  // moves coalesce
  else queue.push(ev);
  S.inputSeq++;
  S.sentAt.set(S.inputSeq, stamp === undefined ? performance.now() : stamp);
  flush();
}
async function flush() {
  const [w, h] = viewSize(), size = w + "x" + h;
  if (inflight || (!queue.length && size === sizeSent)) return;
  const body = { seq: S.inputSeq, view: VIEW, ev: queue };
  if (size !== sizeSent) body.size = [w, h];
  queue = []; sizeSent = size; inflight = true;
  S.postAt = [body.seq, performance.now()];
  try {
    const r = await fetch("events", { method: "POST", body: JSON.stringify(body), headers: { "Content-Type": "application/json" } });
    if (r.status === 403) fail("the server refused the token (reload with the URL it printed)");
    else if (r.status !== 204) S.rejected++;
  } catch (e) {  // not delivered (a kept-alive connection the server had closed): sent again, not lost
    S.postErrors++; queue = body.ev.concat(queue); sizeSent = ""; await sleep(50);
  }
  inflight = false;
  if (queue.length || viewSize().join("x") !== sizeSent) flush();
}
const sleep = ms => new Promise(r => setTimeout(r, ms));
function fail(msg) { S.failed = msg; info.textContent = msg; }

// Frame pixels of a mouse event (the view shows the frame at its own size when it fits).
function pos(e) {
  const r = cv.getBoundingClientRect();
  const fw = screen.width || r.width, fh = screen.height || r.height;
  return [(e.clientX - r.left) * fw / r.width, (e.clientY - r.top) * fh / r.height];
}
function mods(e) { return (e.ctrlKey ? 1 : 0) | (e.shiftKey ? 2 : 0) | (e.altKey ? 4 : 0) | (e.metaKey ? 8 : 0); }
// pointerrawupdate (a secure context's, as 127.0.0.1's) comes as the move happens; mousemove waits
// for the next animation frame (Chromium aligns it to rAF: 12 ms of the latency, docs/serve.md).
if ("onpointerrawupdate" in window) cv.addEventListener("pointerrawupdate", e => push(["m", ...pos(e)], e.timeStamp));
else cv.addEventListener("mousemove", e => push(["m", ...pos(e)], e.timeStamp));
cv.addEventListener("mouseleave", e => push(["m", -1, -1], e.timeStamp));
cv.addEventListener("mousedown", e => { cv.focus(); push(["m", ...pos(e)], e.timeStamp); push(["b", e.button, 1, mods(e)], e.timeStamp); e.preventDefault(); });
window.addEventListener("mouseup", e => push(["b", e.button, 0, mods(e)], e.timeStamp));
cv.addEventListener("contextmenu", e => e.preventDefault());
cv.addEventListener("wheel", e => {
  const k = e.deltaMode === 1 ? 1 / 3 : e.deltaMode === 2 ? 3 : 1 / 100;  // ImGui: one unit is about 5 lines
  push(["w", -e.deltaX * k, -e.deltaY * k], e.timeStamp); e.preventDefault();
}, { passive: false });
const NAMED = new Set(["Tab", "ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", "PageUp", "PageDown", "Home", "End",
                       "Insert", "Delete", "Backspace", "Enter", "Escape", " "]);
const SHORTCUT = new Set(["a", "c", "v", "x", "y", "z"]);
function keyEvent(e, down) {
  const k = e.key.length === 1 ? e.key.toLowerCase() : e.key;
  const named = NAMED.has(e.key), shortcut = SHORTCUT.has(k) && (e.ctrlKey || e.metaKey);
  if (named || shortcut || (!down && SHORTCUT.has(k))) {
    if (down && e.repeat) push(["k", e.key, 0, mods(e)], e.timeStamp);  // a held key repeats: release, press
    push(["k", e.key, down ? 1 : 0, mods(e)], e.timeStamp);
  } else if (["Control", "Shift", "Alt", "Meta"].includes(e.key)) {
    push(["k", e.key, down ? 1 : 0, mods(e)], e.timeStamp);  // modifiers only
  }
  if (down && e.key.length === 1 && !e.ctrlKey && !e.metaKey) push(["t", e.key.codePointAt(0)], e.timeStamp);
  if (named || shortcut) e.preventDefault();
}
window.addEventListener("keydown", e => keyEvent(e, true));
window.addEventListener("keyup", e => keyEvent(e, false));
window.addEventListener("resize", layout);

async function refreshStatus() {
  try {
    const r = await fetch("status?view=" + VIEW, { cache: "no-store" });
    if (r.status !== 200) return;
    S.status = await r.json();
    // One group per recording, newest first, in the bar; every one in the list "all" opens.
    const group = rec => {
      const g = document.createElement("span");
      g.className = "rec"; g.textContent = rec.name;
      for (const kind of ["csv", "mp4", "json"]) {
        const a = document.createElement("a");
        a.href = "download?id=" + rec.id + "&kind=" + kind; a.download = rec.files[kind]; a.textContent = kind;
        a.title = rec.files[kind] + " (also in " + rec.dir + ")";
        g.appendChild(a);
      }
      return g;
    };
    const recs = [...S.status.records].reverse();
    downloads.replaceChildren(...recs.map(group));
    list.replaceChildren(...recs.map(rec => { const d = document.createElement("div"); d.appendChild(group(rec)); return d; }));
    all.textContent = "all " + recs.length + " recordings";
    all.style.display = recs.length > 1 ? "inline" : "none";
  } catch (e) {}
}

// ?ahead=1: ask for the next frame before this one is shown; the same latency
// and no more fps in alternated runs (docs/serve.md), so off by default.
const AHEAD = AHEAD_PARAM === "1";
// A whole frame (JPEG or PNG) onto the canvas.
async function showWhole(blob) {
  const bmp = await createImageBitmap(blob).catch(() => null);
  if (!bmp) return false;
  if (screen.width !== bmp.width || screen.height !== bmp.height) { screen.width = bmp.width; screen.height = bmp.height; }
  ctx.drawImage(bmp, 0, 0);
  bmp.close();
  return true;
}
// The changed tiles of a frame (serve/codec.hpp: "SLT1", u32 width, height,
// count, count x u16 x, y, w, h, then their RGBA rows), over the frame before.
function showTiles(ab) {
  const dv = new DataView(ab);
  if (ab.byteLength < 16 || dv.getUint32(0) !== 0x534c5431) return false;
  const w = dv.getUint32(4, true), h = dv.getUint32(8, true), n = dv.getUint32(12, true);
  if (screen.width !== w || screen.height !== h || ab.byteLength < 16 + 8 * n) return false;
  let off = 16 + 8 * n;
  for (let i = 0; i < n; i++) {
    const o = 16 + 8 * i, x = dv.getUint16(o, true), y = dv.getUint16(o + 2, true);
    const tw = dv.getUint16(o + 4, true), th = dv.getUint16(o + 6, true), len = tw * th * 4;
    if (!tw || !th || off + len > ab.byteLength) return false;
    ctx.putImageData(new ImageData(new Uint8ClampedArray(ab, off, len), tw, th), x, y);
    off += len;
  }
  return true;
}

// The frame request by XMLHttpRequest (the whole body at its load event) or,
// with ?xhr=0, by fetch (headers first, then the body read: a hop more, docs/serve.md).
const XHR = new URLSearchParams(location.search).get("xhr") !== "0";
function poll() {
  const url = "frame?tiles=1&view=" + VIEW + "&after=" + S.seq + (S.ack >= 0 ? "&ack=" + S.ack : "");
  if (!XHR) return fetch(url, { cache: "no-store" }).then(r => r, () => null);
  return new Promise(resolve => {
    const x = new XMLHttpRequest();
    x.open("GET", url);
    x.responseType = "arraybuffer";
    x.onload = () => resolve({ status: x.status, headers: { get: n => x.getResponseHeader(n) },
                               arrayBuffer: async () => x.response,
                               blob: async () => new Blob([x.response], { type: x.getResponseHeader("Content-Type") || "" }) });
    x.onerror = x.onabort = x.ontimeout = () => resolve(null);
    x.send();
  });
}
async function frames() {
  let pending = poll();
  for (;;) {
    const r = await pending;
    const head = performance.now();
    if (!r) { connection(false, "no answer"); await sleep(1000); pending = poll(); continue; }
    if (S.dead) connection(true);
    if (r.status === 403) return fail("the server refused the token (reload with the URL it printed)");
    const input = +r.headers.get("X-Input");
    const now0 = performance.now();
    if (r.status === 204) {  // input taken that changed nothing on screen
      for (const s of [...S.sentAt.keys()]) if (s <= input) { S.sentAt.delete(s); S.unchanged++; }
      S.ack = input;
      pending = poll();
      continue;
    }
    if (r.status !== 200) {
      if (r.status >= 500 || r.status === 0) connection(false, "status " + r.status);
      await sleep(500); pending = poll(); continue;
    }
    const tiles = r.headers.get("Content-Type") === "application/x-slidelink-tiles";
    let body;
    try { body = await (tiles ? r.arrayBuffer() : r.blob()); } catch (e) { pending = poll(); continue; }
    const bodyAt = performance.now();
    const seq = +r.headers.get("X-Seq");
    S.seq = Math.max(S.seq, seq); S.ack = input;
    if (AHEAD) pending = poll();
    const shown = tiles ? showTiles(body) : await showWhole(body);
    if (!shown) S.seq = 0;  // not on screen: the next frame comes whole
    if (!AHEAD) pending = poll();
    if (!shown) continue;
    const now = performance.now();
    S.frames++;
    S.time = +r.headers.get("X-Time");
    cv.style.cursor = r.headers.get("X-Cursor") || "default";
    const cost = (r.headers.get("X-Cost-Ms") || "0/0").split("/").map(Number);
    // Where the latency went (docs/serve.md): the page's stamps and the server's (X-Trace), ms since timeOrigin.
    const tr = (r.headers.get("X-Trace") || "").split(",").map(v => +v / 1e3 - performance.timeOrigin);
    const ev = S.sentAt.get(input), post = S.postAt && S.postAt[0] === input ? S.postAt[1] : NaN;
    S.frameLog.push({ at: now, t: S.time, bytes: +r.headers.get("X-Bytes"), raw: tiles ? body.byteLength : body.size, tiles, decode: now - now0, render: cost[0], encode: cost[1],
                      trace: [ev, post, ...tr, head, bodyAt, now] });
    if (S.frameLog.length > 2000) S.frameLog.splice(0, 1000);
    for (const s of [...S.sentAt.keys()]) if (s <= input) { S.latencies.push(now - S.sentAt.get(s)); S.sentAt.delete(s); }
    const run = +r.headers.get("X-Run"), recs = +r.headers.get("X-Records");
    if (run !== S.run || recs !== S.records || !S.status) { S.run = run; S.records = recs; refreshStatus(); }
    info.textContent = "t = " + S.time.toFixed(3) + " s, run " + run + ", frame " + seq;
  }
}
layout();
frames();
</script></body></html>
)HTML";

}  // namespace slidelink::serve
