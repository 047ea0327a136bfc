// slidelink serve in a real browser: Debian's headless Chromium driven by
// puppeteer-core (no browser is downloaded). Opens the printed URL, waits for
// the first frame, drags the timeline (measuring input-to-frame latency at
// 1280x720), changes the end mass in the ImGui panel by mouse and keyboard,
// records and checks the downloaded CSV against `slidelink run` of the saved
// case, measures playback fps while reruns go on, and that an idle server
// with the page open renders nothing.
//
//   node serve.test.mjs SLIDELINK CASE.json ARTIFACTS_DIR
// Prints one JSON line of measurements at the end; exit 0 when every check passed.
import { spawn, execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import puppeteer from "puppeteer-core";

const [bin, casePath, artifacts] = process.argv.slice(2);
if (!bin || !casePath || !artifacts) {
  console.error("usage: node serve.test.mjs SLIDELINK CASE.json ARTIFACTS_DIR");
  process.exit(2);
}
fs.mkdirSync(artifacts, { recursive: true });
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "slidelink-browser-"));
const outDir = path.join(tmp, "out");
const W = 1280, H = 720, BAR = 24;
let failures = 0;
const check = (ok, what) => {
  console.log((ok ? "ok   " : "FAIL ") + what);
  if (!ok) failures++;
};
const sleep = ms => new Promise(r => setTimeout(r, ms));
const quantile = (xs, q) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : NaN;
};
const cpuSeconds = pid => {  // utime + stime of a process [s]
  const f = fs.readFileSync(`/proc/${pid}/stat`, "utf8").split(") ")[1].split(" ");
  return (Number(f[11]) + Number(f[12])) / 100;  // USER_HZ
};

// --- the server: exactly one line on stdout
// SERVE_ARGS="--frames png" measures the other codec (docs/serve.md).
const extra = (process.env.SERVE_ARGS || "").split(" ").filter(Boolean);
const server = spawn(bin, ["serve", casePath, "--out", outDir, ...extra], { stdio: ["ignore", "pipe", "pipe"] });
let stdout = "", stderr = "";
server.stdout.on("data", d => (stdout += d));
server.stderr.on("data", d => (stderr += d));
const exited = new Promise(r => server.on("exit", (code, sig) => r({ code, sig })));
for (let i = 0; i < 200 && !stdout.includes("\n"); i++) await sleep(50);
const m = /^serving http:\/\/127\.0\.0\.1:(\d+)\/\?token=([0-9a-f]{32})\n$/.exec(stdout);
check(m !== null, `one line 'serving http://127.0.0.1:PORT/?token=<32 hex>' (got ${JSON.stringify(stdout)})`);
if (!m) {
  server.kill("SIGTERM");
  console.error(stderr);
  process.exit(1);
}
const base = `http://127.0.0.1:${m[1]}/`, token = m[2];
const api = (p, opt = {}) => fetch(base + p, { ...opt, headers: { Authorization: "token " + token } });
let viewId = "";  // the first page's view (its layout, its frames)
const status = async (view = viewId) => (await api("status?view=" + view)).json();

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  userDataDir: path.join(tmp, "profile"),
  // Root in CI; the rest keeps Chromium off the (closed) network.
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage"],
  defaultViewport: { width: W, height: H + BAR },
});
const results = {};
let page;
try {
  page = await browser.newPage();
  page.on("pageerror", e => check(false, "page error: " + e.message));
  const t0 = Date.now();
  await page.goto(base + "?token=" + token + (process.env.SERVE_DRAW ? "&draw=" + process.env.SERVE_DRAW : "") +
                  (process.env.SERVE_AHEAD ? "&ahead=" + process.env.SERVE_AHEAD : "") +
                  (process.env.SERVE_QUERY ? "&" + process.env.SERVE_QUERY : ""));
  await page.waitForFunction(() => window.slidelink.frames > 0 && window.slidelink.status && window.slidelink.status.layout &&
                                   window.slidelink.status.layout.time, { timeout: 30000 });
  results.first_frame_ms = Date.now() - t0;
  viewId = await page.evaluate(() => window.slidelink.view);
  check(true, `first frame after ${results.first_frame_ms} ms`);
  check(!(await page.url()).includes("token"), "the token left the address bar (kept in the cookie)");
  const size = await page.evaluate(() => [document.getElementById("screen").naturalWidth || document.getElementById("screen").width,
                                             document.getElementById("screen").naturalHeight || document.getElementById("screen").height]);
  check(size[0] === W && size[1] === H, `frame at the page's size ${W}x${H} (got ${size})`);
  await page.screenshot({ path: path.join(artifacts, "serve_first_frame.png") });
  const S = () => page.evaluate(() => ({ ...window.slidelink, sentAt: window.slidelink.sentAt.size, latencies: window.slidelink.latencies.length }));
  const layout = async name => (await status()).layout[name];
  const centre = r => [(r[0] + r[2]) / 2, (r[1] + r[3]) / 2];
  const acked = () => page.waitForFunction(() => window.slidelink.sentAt.size === 0, { timeout: 10000 });

  // --- drag the timeline: the frame and the reported time change
  const time = await layout("time");
  const y = centre(time)[1];
  const x0 = time[0] + 6, x1 = time[2] - 6;
  const before = await S();
  await page.mouse.move(x0, y);
  await page.mouse.down();
  await acked();
  await page.evaluate(() => (window.slidelink.latencies = []));
  const log0 = await page.evaluate(() => window.slidelink.frameLog.length);
  results.load_before = os.loadavg()[0];
  // Back and forth over the slider, one move at a time (each a new time, so a new frame).
  const steps = 200;
  for (let i = 1; i <= steps; i++) {
    const u = (i % 50) / 50, f = Math.floor(i / 50) % 2 ? 1 - u : u;
    await page.mouse.move(x0 + (x1 - x0) * (0.05 + 0.9 * f), y);
    await acked();
  }
  await page.mouse.move(x0 + (x1 - x0) * 0.6, y);
  await acked();
  await page.mouse.up();
  await acked();
  const lat = await page.evaluate(() => window.slidelink.latencies);
  const dragLog = await page.evaluate(n => window.slidelink.frameLog.slice(n), log0);
  results.load_after = os.loadavg()[0];
  results.drag_frames = { render_ms: +quantile(dragLog.map(f => f.render), 0.5).toFixed(2),
                          encode_ms: +quantile(dragLog.map(f => f.encode), 0.5).toFixed(2),
                          browser_decode_draw_ms: +quantile(dragLog.map(f => f.decode), 0.5).toFixed(2),
                          kb: +quantile(dragLog.map(f => f.bytes / 1024), 0.5).toFixed(1) };
  // The median of each hop (docs/serve.md): event -> POST -> server took it -> render thread awake ->
  // rasterised -> encoded -> answered -> page has the headers -> the body -> on the canvas.
  const hops = ["post", "recv", "wake", "drawn", "encoded", "sent", "head", "body", "shown"];
  results.hops_ms = {};
  hops.forEach((h, i) => {
    const d = dragLog.map(f => f.trace && f.trace[i + 1] - f.trace[i]).filter(v => Number.isFinite(v));
    results.hops_ms[h] = +quantile(d, 0.5).toFixed(2);
    results.hops_p99_ms = results.hops_p99_ms || {};
    results.hops_p99_ms[h] = +quantile(d, 0.99).toFixed(2);
  });
  console.log("     hops (medians, ms): " + JSON.stringify(results.hops_ms));
  const after = await S();
  results.latency_ms = { samples: lat.length, median: +quantile(lat, 0.5).toFixed(1), p99: +quantile(lat, 0.99).toFixed(1),
                         max: +Math.max(...lat).toFixed(1) };
  check(after.time > before.time + 0.5, `dragging the timeline moves the time shown (${before.time} -> ${after.time} s)`);
  check(after.seq > before.seq + steps / 2, `and sends new frames (${after.seq - before.seq})`);
  check(lat.length >= steps / 2, `latency samples: ${lat.length}`);
  // The drag's frames come as changed tiles (serve/codec.hpp) unless SERVE_ARGS turns them off, and the
  // canvas they build is the server's frame (compared with it whole: JPEG's loss, no tile out of place).
  const tiled = dragLog.filter(f => f.tiles).length;
  results.drag_frames.tiled = tiled;
  if (!/--deltas off/.test(process.env.SERVE_ARGS || "")) check(tiled >= dragLog.length - 2, `frames as changed tiles: ${tiled} of ${dragLog.length}`);
  await sleep(300);
  const same = await page.evaluate(async () => {
    const S = window.slidelink, st = await (await fetch("status?view=" + S.view, { cache: "no-store" })).json();
    const r = await fetch("frame?view=" + S.view + "&after=" + (st.frame - 1), { cache: "no-store" });  // whole: no tiles=1
    const bmp = await createImageBitmap(await r.blob());
    const c = new OffscreenCanvas(bmp.width, bmp.height), x = c.getContext("2d");
    x.drawImage(bmp, 0, 0);
    const a = x.getImageData(0, 0, bmp.width, bmp.height).data;
    const s = document.getElementById("screen"), b = s.getContext("2d").getImageData(0, 0, s.width, s.height).data;
    let sum = 0, far = 0;
    for (let i = 0; i < a.length; i += 4) {
      const d = Math.max(Math.abs(a[i] - b[i]), Math.abs(a[i + 1] - b[i + 1]), Math.abs(a[i + 2] - b[i + 2]));
      sum += d; if (d > 64) far++;
    }
    return { seq: S.seq, frame: st.frame, shown: +r.headers.get("X-Seq"), mean: sum / (a.length / 4), far: far / (a.length / 4) };
  });
  check(same.shown === same.seq && same.mean < 3 && same.far < 0.002,
        `the canvas is the server's frame ${same.shown} (page ${same.seq}): mean difference ${same.mean.toFixed(2)}, ${(100 * same.far).toFixed(3)}% of pixels far off`);
  {  // a second page of another size gets frames of its size; the first keeps its own (issue 33: one size for all)
    const size = p => p.evaluate(() => [document.getElementById("screen").width, document.getElementById("screen").height]);
    const p2 = await browser.newPage();
    await p2.setViewport({ width: 900, height: 600 + BAR });
    await p2.goto(base + "?token=" + token);
    await p2.waitForFunction(() => window.slidelink.frames > 0, { timeout: 30000 });
    const view2 = await p2.evaluate(() => window.slidelink.view);
    check((await size(p2)).join("x") === "900x600", `a second page at 900x600 gets 900x600 frames (${(await size(p2)).join("x")})`);
    // A client asking for 100000x100000 for itself (clamped to 1920x1080) changes no page's view.
    await api("events", { method: "POST", body: JSON.stringify({ seq: 1, view: "probe", size: [100000, 100000] }) });
    // Time moved in the second page: both pages show it, each at its own size.
    const f1 = (await S()).frames;
    let l2 = (await status(view2)).layout;
    for (let i = 0; i < 50 && !l2.time; i++) await sleep(50), (l2 = (await status(view2)).layout);
    await p2.mouse.click(l2.time[0] + 0.3 * (l2.time[2] - l2.time[0]), centre(l2.time)[1]);
    await page.bringToFront();  // a background tab's page is throttled by Chromium: the first is looked at again
    await page.waitForFunction(n => window.slidelink.frames > n, { timeout: 10000 }, f1);
    check((await size(page)).join("x") === `${W}x${H}` && (await status()).view.join("x") === `${W}x${H}`,
          `the first page's new frames stay ${W}x${H} (${(await size(page)).join("x")})`);
    await p2.close();
    const f2 = (await S()).frames;
    await page.mouse.move(...centre(time));
    await page.mouse.move(centre(time)[0] + 40, centre(time)[1]);
    await page.waitForFunction(n => window.slidelink.frames > n, { timeout: 10000 }, f2).catch(() => {});
    check((await size(page)).join("x") === `${W}x${H}`, `and after the second page closed (${(await size(page)).join("x")})`);
  }
  // The targets (median < 30 ms, p99 < 80 ms) are reported, not asserted: a shared 2-core runner
  // misses them by load alone. Asserted: a regression guard, 3x and more above what this code measures
  // at load 10 (docs/serve.md), against gross regressions (a frame path that stalls, a render every move twice).
  check(results.latency_ms.median < 100 && results.latency_ms.p99 < 500,
        `input to frame within the regression guard (median ${results.latency_ms.median} < 100 ms, p99 ${results.latency_ms.p99} < 500 ms)`);
  console.log(`     input to frame at ${W}x${H}: median ${results.latency_ms.median} ms, p99 ${results.latency_ms.p99} ms ` +
              `(server render ${results.drag_frames.render_ms} + encode ${results.drag_frames.encode_ms} ms, browser ` +
              `${results.drag_frames.browser_decode_draw_ms} ms, ${results.drag_frames.kb} KB; load ${results.load_before.toFixed(1)})`);
  await page.screenshot({ path: path.join(artifacts, "serve_scrubbed.png") });

  // --- the mouse wheel scrolls the panel, once "solver" is open and it is taller than the view
  const waitLayout = async (pred, what) => {
    for (let i = 0; i < 100; i++) { const l = (await status()).layout; if (pred(l)) return l; await sleep(50); }
    throw new Error("the panel's layout did not change: " + what);
  };
  // Record is in the panel's footer (issue 33): it stays put and in the frame whatever opens above it.
  const inFrame = r => r && r[1] >= 0 && r[3] <= H && r[0] >= 0 && r[2] <= W;
  const rec0 = await layout("record"), rr0 = await layout("rerun");
  await page.mouse.click(...centre(await layout("solver")));
  await acked();
  const opened = await waitLayout(l => l.rerun[1] > rr0[1] + 20, "solver opened");
  check(inFrame(opened.record) && Math.abs(opened.record[1] - rec0[1]) < 1,
        `the solver tree open, Record stays in the frame (y ${opened.record[1].toFixed(0)}..${opened.record[3].toFixed(0)} of ${H})`);
  const seqWheel = (await S()).seq;
  await page.mouse.move(...centre(opened.solver));
  await page.mouse.wheel({ deltaY: 300 });
  await acked();
  const scrolled = await waitLayout(l => l.rerun[1] < opened.rerun[1] - 20, "scrolled by the wheel");
  check(scrolled.rerun[1] < opened.rerun[1] - 20 && (await S()).seq > seqWheel,
        `the wheel scrolls the panel (Rerun from y ${opened.rerun[1].toFixed(0)} to ${scrolled.rerun[1].toFixed(0)} px, a new frame)`);
  await page.mouse.wheel({ deltaY: -300 });
  await acked();
  const back = await waitLayout(l => Math.abs(l.rerun[1] - opened.rerun[1]) < 1, "scrolled back");
  await page.mouse.click(...centre(back.solver));  // closed again: the panel as it was
  await acked();
  await waitLayout(l => Math.abs(l.rerun[1] - rr0[1]) < 1, "solver closed");

  // --- change the end mass in the panel by mouse and keyboard: a rerun, a different trace
  const st0 = await status();
  const em = st0.layout.end_mass;
  await page.mouse.click(em[0] + 30, centre(em)[1]);  // the text field: ImGui selects its text
  await page.keyboard.type("2");
  await acked();
  // Enter to the new run's first frame on the page, against the run's own time (the target: + 60 ms at n = 4).
  await page.evaluate(() => { window.slidelink.enterAt = performance.now(); window.slidelink.newRunAt = 0;
                              const r0 = window.slidelink.run;
                              window.slidelink.watchRun = setInterval(() => { if (window.slidelink.run !== r0 && !window.slidelink.newRunAt) {
                                const f = window.slidelink.frameLog[window.slidelink.frameLog.length - 1];
                                window.slidelink.newRunAt = f.at; window.slidelink.newRunFrame = f; } }, 1); });
  await page.keyboard.press("Enter");
  await page.waitForFunction(run => window.slidelink.status && window.slidelink.status.shown &&
                                    window.slidelink.status.shown.run > run, { timeout: 60000 }, st0.shown.run);
  await page.waitForFunction(() => window.slidelink.newRunAt > 0, { timeout: 10000 });
  const st1 = await status();
  {
    const [ms, f] = await page.evaluate(() => { clearInterval(window.slidelink.watchRun);
                                                return [window.slidelink.newRunAt - window.slidelink.enterAt, window.slidelink.newRunFrame]; });
    // Where it went: Enter's press to the POST, the server's stamps (taken, awake, drawn, encoded, sent), the page's.
    const hop = f.trace.map(v => +(v - (f.trace[0] || 0)).toFixed(1));
    results.rerun_frame = { render_ms: f.render, encode_ms: f.encode, kb: +(f.bytes / 1024).toFixed(1), tiles: f.tiles,
                            trace_since_event_ms: hop };
    results.rerun_latency = { enter_to_first_frame_ms: +ms.toFixed(1), run_ms: +st1.shown.wall_ms.toFixed(1),
                              over_run_ms: +(ms - st1.shown.wall_ms).toFixed(1), target_over_run_ms: 60 };
    console.log(`     Enter to the new run's first frame: ${ms.toFixed(1)} ms for a ${st1.shown.wall_ms.toFixed(1)} ms run ` +
                `(+${(ms - st1.shown.wall_ms).toFixed(1)} ms; target +60); its frame ${JSON.stringify(results.rerun_frame)}`);
  }
  check(st1.shown.end_mass === 2, `the end mass typed in the panel reran the case (end mass ${st1.shown.end_mass} kg)`);
  check(st1.shown.tip_peak_mm !== st0.shown.tip_peak_mm && st1.shown.tip_end_mm !== st0.shown.tip_end_mm,
        `the tip deflection trace changed (peak ${st0.shown.tip_peak_mm.toFixed(3)} -> ${st1.shown.tip_peak_mm.toFixed(3)} mm)`);
  await page.waitForFunction(run => +window.slidelink.run === run, { timeout: 10000 }, st1.shown.run);
  await page.screenshot({ path: path.join(artifacts, "serve_end_mass_2kg.png") });

  // --- an invalid value: the loader's message, no crash, the old run stays
  await page.mouse.click(em[0] + 30, centre(em)[1]);
  await page.keyboard.type("-1");
  await page.keyboard.press("Enter");
  let st2 = await status();
  for (let i = 0; i < 200 && !/end_mass/.test(st2.error); i++) await sleep(100), (st2 = await status());
  check(/beam\.end_mass/.test(st2.error) && st2.shown.run === st1.shown.run,
        `an invalid end mass shows the loader's message (${st2.error}) and keeps run ${st1.shown.run}`);
  await page.screenshot({ path: path.join(artifacts, "serve_invalid_value.png") });
  {  // the error showing and the solver tree open: Record still in the frame (it fell below the fold, issue 33)
    const l0 = await waitLayout(l => l.error, "the error laid out");  // a status can predate the layout's frame
    await page.mouse.click(...centre(l0.solver));
    await acked();
    const l = await waitLayout(l => l.error && l.rerun[1] > l0.rerun[1] + 20, "solver opened under the error");
    check(inFrame(l.record), `an error showing and the solver open: Record in the ${W}x${H} frame (y ${l.record[1].toFixed(0)}..${l.record[3].toFixed(0)})`);
    await page.screenshot({ path: path.join(artifacts, "serve_error_solver_open.png") });
    await page.mouse.click(...centre(l.solver));
    await acked();
    await waitLayout(l2 => Math.abs(l2.rerun[1] - l0.rerun[1]) < 1, "solver closed");
  }
  {  // a number beyond a double is refused as typed, not committed as its last finite prefix (1e+99)
    const now = await status(), runs = now.runs, emNow = now.layout.end_mass;  // the error line moved it down
    await page.mouse.click(emNow[0] + 30, centre(emNow)[1]);
    await page.keyboard.type("1e999");
    await page.keyboard.press("Enter");
    let s3 = await status();
    for (let i = 0; i < 100 && !/beyond a double/.test(s3.input_error || ""); i++) await sleep(50), (s3 = await status());
    check(/^beam\.end_mass: the number typed is beyond a double/.test(s3.input_error || ""), `1e999 typed is refused (${s3.input_error})`);
    await sleep(300);
    s3 = await status();
    check(s3.runs === runs && s3.draft.beam.end_mass === now.draft.beam.end_mass,
          `and not run, the value before it kept (runs ${runs} -> ${s3.runs}, end mass ${s3.draft.beam.end_mass})`);
  }
  {
    const e = (await status()).layout.end_mass;
    await page.mouse.click(e[0] + 30, centre(e)[1]);
  }
  await page.keyboard.type("2");
  await page.keyboard.press("Enter");
  await sleep(300);

  // --- record from the page, download, and compare with `slidelink run` of the saved case
  const rec = await layout("record");
  await page.mouse.click(...centre(rec));
  await page.waitForFunction(() => window.slidelink.records >= 1, { timeout: 120000 });
  const dl = path.join(tmp, "downloads");
  fs.mkdirSync(dl);
  const cdp = await page.createCDPSession();
  await cdp.send("Browser.setDownloadBehavior", { behavior: "allow", downloadPath: dl });
  await page.waitForSelector("#downloads a");
  const links = await page.$$eval("#downloads a", as => as.map(a => a.download));
  check(links.length === 3, `three downloads offered: ${links.join(", ")}`);
  for (const name of links) {
    await page.click(`#downloads a[download="${name}"]`);
  }
  // Done when each file is there, not empty, no .crdownload is left and the sizes hold still (a loaded machine
  // showed a file of 0 bytes at first).
  const sizes = () => links.map(n => (fs.existsSync(path.join(dl, n)) ? fs.statSync(path.join(dl, n)).size : 0)).join(",");
  for (let i = 0, last = ""; i < 200; i++) {
    const now = sizes();
    if (now === last && !now.split(",").includes("0") && !fs.readdirSync(dl).some(f => f.endsWith(".crdownload"))) break;
    last = now;
    await sleep(100);
  }
  const [csvName, mp4Name, jsonName] = links;
  check(links.every(n => fs.existsSync(path.join(dl, n))), "the browser downloaded all three");
  const csv = fs.readFileSync(path.join(dl, csvName));
  const saved = path.join(dl, jsonName);
  const rerunCsv = path.join(tmp, "rerun.csv");
  execFileSync(bin, ["run", saved, "--csv", rerunCsv, "-q"]);
  check(Buffer.compare(csv, fs.readFileSync(rerunCsv)) === 0,
        `the downloaded CSV (${csv.length} bytes) equals 'slidelink run' of the saved case, byte for byte`);
  check(JSON.parse(fs.readFileSync(saved, "utf8")).beam.end_mass === 2, "the saved case has the edited end mass");
  {
    const d = JSON.parse(fs.readFileSync(saved, "utf8")).description;
    check(/^Edited: beam\.end_mass 0 -> 2/.test(d), `the saved case says how it was edited: ${d}`);
  }
  {  // a second recording: the newest's links first in the bar, inside the window (issue 33)
    await page.mouse.click(...centre(await layout("record")));
    await page.waitForFunction(() => window.slidelink.records >= 2, { timeout: 120000 });
    await page.waitForFunction(() => document.querySelectorAll("#downloads a").length >= 6, { timeout: 10000 });
    const r = await page.evaluate(() => {
      const a = document.querySelector("#downloads a[href*='kind=mp4']"), b = a.getBoundingClientRect();
      return { name: a.download, x0: b.left, x1: b.right, y0: b.top, y1: b.bottom, w: innerWidth, h: innerHeight,
               all: document.getElementById("all").textContent };
    });
    const st = await status(), newest = st.records[st.records.length - 1].files.mp4;
    check(r.name === newest && r.x0 >= 0 && r.x1 <= r.w && r.y0 >= 0 && r.y1 <= r.h,
          `the newest recording's link (${r.name}) is in the window (x ${r.x0.toFixed(0)}..${r.x1.toFixed(0)} of ${r.w}), ${r.all}`);
    const l = await layout("record");
    check(inFrame(l) && inFrame((await status()).layout.records), "Record and the recordings' names in the frame after two recordings");
    await page.screenshot({ path: path.join(artifacts, "serve_two_recordings.png") });
  }
  check(Buffer.compare(csv, fs.readFileSync(path.join(outDir, csvName))) === 0, `the same CSV is in --out (${csvName})`);
  const mp4 = fs.readFileSync(path.join(dl, mp4Name));
  check(mp4.length > 10000 && mp4.subarray(4, 8).toString() === "ftyp", `an MP4 (${mp4.length} bytes)`);
  {  // playable: Chromium's own demuxer and decoder take it to its end (render/mp4_file.cpp writes the container)
    const video = await browser.newPage();
    await video.setContent("<video id=v muted playsinline></video>");
    const r = await video.evaluate(async b64 => {
      const v = document.getElementById("v");
      v.src = URL.createObjectURL(new Blob([Uint8Array.from(atob(b64), c => c.charCodeAt(0))], { type: "video/mp4" }));
      const ev = await new Promise(res => { v.onloadeddata = () => res("loaded"); v.onerror = () => res("error: " + (v.error && v.error.message));
                                            setTimeout(() => res("timeout"), 10000); });
      if (ev !== "loaded") return { ev };
      v.playbackRate = 8;
      await v.play();
      await new Promise(res => { v.onended = res; setTimeout(res, 15000); });
      return { ev, w: v.videoWidth, h: v.videoHeight, duration: v.duration, ended: v.ended, frames: v.getVideoPlaybackQuality().totalVideoFrames };
    }, mp4.toString("base64"));
    await video.close();
    check(r.ev === "loaded" && r.ended && r.w > 0 && r.h > 0 && r.duration > 0 && r.frames > 1,
          `Chromium plays the MP4 to its end (${JSON.stringify(r)})`);
  }

  // --- playback fps while reruns of n = 4 run back to back
  const play = await layout("play");
  await page.mouse.click(...centre(play));
  await sleep(500);
  const runs0 = (await status()).runs;
  const w0 = await page.evaluate(() => ({ at: performance.now(), n: window.slidelink.frameLog.length }));
  const deadline = Date.now() + 2500;
  let busy = 0;
  while (Date.now() < deadline) {  // keep the run thread busy: a new rerun as soon as one ends
    const r = (await status()).runs;
    await api("rerun", { method: "POST" });
    while ((await status()).runs === r && Date.now() < deadline + 5000) await sleep(20);
    busy++;
  }
  const log = await page.evaluate(n => window.slidelink.frameLog.slice(n), w0.n);
  const span = (log[log.length - 1].at - log[0].at) / 1000;
  const distinct = log.filter((f, i) => i === 0 || f.t !== log[i - 1].t).length;
  const runs1 = (await status()).runs;
  results.playback = { fps: +(distinct / span).toFixed(1), frames: log.length, reruns: runs1 - runs0,
                       mean_frame_kb: +(log.reduce((a, f) => a + f.bytes, 0) / log.length / 1024).toFixed(1),
                       decode_ms_median: +quantile(log.map(f => f.decode), 0.5).toFixed(2),
                       render_ms_median: +quantile(log.map(f => f.render), 0.5).toFixed(2), load: os.loadavg()[0] };
  check(runs1 - runs0 >= 5, `reruns finished while playing: ${runs1 - runs0}`);
  check(results.playback.fps >= 8, `playback within the regression guard (${results.playback.fps} >= 8 fps; the target, 30, is reported)`);
  console.log(`     playback ${results.playback.fps} fps at ${W}x${H} during ${runs1 - runs0} reruns`);
  await page.screenshot({ path: path.join(artifacts, "serve_playing.png") });
  await page.mouse.click(...centre(play));  // pause

  // --- idle with the page open: nothing rendered, little CPU
  await sleep(1000);
  const c0 = (await status()).counters, cpu0 = cpuSeconds(server.pid), wall0 = Date.now();
  await sleep(2500);
  const c1 = (await status()).counters, cpu1 = cpuSeconds(server.pid), wall1 = Date.now();
  results.idle = { renders: c1.renders - c0.renders, encodes: c1.encodes - c0.encodes,
                   cpu_percent: +((100 * (cpu1 - cpu0)) / ((wall1 - wall0) / 1000)).toFixed(2) };
  check(results.idle.renders === 0 && results.idle.encodes === 0, `idle for 2.5 s with the page open: ${results.idle.renders} renders`);
  check(results.idle.cpu_percent < 1.0, `idle CPU ${results.idle.cpu_percent}% of a core`);
  {  // a server that stops: the page says so over the last frame (a small grey line did, issue 33)
    server.kill("SIGTERM");
    const shown = await page.waitForFunction(() => window.slidelink.dead === true &&
      getComputedStyle(document.getElementById("dead")).display !== "none", { timeout: 8000 }).then(() => true, () => false);
    check(shown, "a stopped server: the page covers the last frame with 'not answering'");
    await page.screenshot({ path: path.join(artifacts, "serve_server_gone.png") });
  }
  await page.close();
} catch (e) {
  check(false, "exception: " + (e.stack || e));
  if (page) await page.screenshot({ path: path.join(artifacts, "serve_failure.png") }).catch(() => {});
  console.log("     status at the failure: " + JSON.stringify(await status().catch(() => ({}))).slice(0, 600));
  if (page) console.log("     page: " + JSON.stringify(await page.evaluate(() => ({ postErrors: window.slidelink.postErrors,
    rejected: window.slidelink.rejected, pending: window.slidelink.sentAt.size, inputSeq: window.slidelink.inputSeq,
    ack: window.slidelink.ack })).catch(() => ({}))));
} finally {
  await browser.close();
}

server.kill("SIGTERM");
const ex = await exited;
check(ex.code === 0, `SIGTERM: exit 0 (got ${ex.code} ${ex.sig || ""})`);
check(stdout.split("\n").length === 2, "nothing more on stdout than the one line");
const left = fs.existsSync(outDir) ? fs.readdirSync(outDir).filter(f => !/^[A-Za-z0-9_-]+-\d{3}\.(csv|mp4|json)$/.test(f)) : [];
check(left.length === 0, `no temporary file left in --out (${left.join(", ")})`);
if (failures) console.error(stderr);
console.log(JSON.stringify({ browser_test: failures ? "failed" : "passed", ...results }));
fs.writeFileSync(path.join(artifacts, "serve_browser.json"), JSON.stringify(results, null, 2) + "\n");
fs.rmSync(tmp, { recursive: true, force: true });
process.exit(failures ? 1 : 0);
