// Probe: input-to-frame latency of slidelink serve without a browser (Node's
// fetch as the page): a timeline drag, one move at a time, the frame request
// already open when the move is posted. Separates the server's share from
// the browser's in docs/serve.md.   node server_latency_probe.mjs SLIDELINK CASE [steps] [serve args...]
import { spawn } from "node:child_process";
const [bin, kase, stepsArg, ...extra] = process.argv.slice(2);
const steps = +(stepsArg || 200);
const srv = spawn(bin, ["serve", kase, "--out", "/tmp/slidelink_probe_out", ...extra], { stdio: ["ignore", "pipe", "inherit"] });
const line = await new Promise(r => srv.stdout.once("data", d => r(String(d))));
const [, port, token] = /:(\d+)\/\?token=([0-9a-f]+)/.exec(line);
const base = `http://127.0.0.1:${port}/`, H = { Authorization: "token " + token };
let seq = 0, frame = 0, ack = 0;
const post = ev => fetch(base + "events", { method: "POST", headers: H, body: JSON.stringify({ seq: ++seq, size: [1280, 720], ev }) });
// TILES=1: ask for the changed tiles, as the page does (serve/codec.hpp); else whole frames.
const tiles = process.env.TILES === "1" ? "&tiles=1" : "";
const next = () => fetch(base + `frame?after=${frame}&ack=${ack}${tiles}`, { headers: H }).then(async r => {
  const body = await r.arrayBuffer(); ack = +r.headers.get("X-Input");
  if (r.status === 200) frame = +r.headers.get("X-Seq");
  return { status: r.status, cost: r.headers.get("X-Cost-Ms"), bytes: body.byteLength };
});
await post([]); await next();
let st = await (await fetch(base + "status", { headers: H })).json();
while (!st.layout || !st.layout.time) { await next(); st = await (await fetch(base + "status", { headers: H })).json(); }
const [x0, y0, x1, y1] = st.layout.time, y = (y0 + y1) / 2;
let p = next(); await post([["m", x0 + 5, y], ["b", 0, 1, 0]]); await p;
while ((await Promise.race([next(), new Promise(r => setTimeout(() => r(null), 300))])) !== null);
const lat = [], costs = [];
for (let i = 1; i <= steps; i++) {
  const u = (i % 50) / 50, f = Math.floor(i / 50) % 2 ? 1 - u : u;
  p = next();
  const t0 = performance.now();
  await post([["m", x0 + 5 + (x1 - x0 - 10) * (0.05 + 0.9 * f), y]]);
  let r = await p;
  while (r.status !== 200) r = await next();
  lat.push(performance.now() - t0); costs.push(r.cost);
}
const q = (a, k) => [...a].sort((x, y) => x - y)[Math.min(a.length - 1, Math.floor(k * a.length))];
const rs = costs.map(c => +c.split("/")[0]), es = costs.map(c => +c.split("/")[1]);
console.log(JSON.stringify({ steps, median_ms: +q(lat, 0.5).toFixed(2), p99_ms: +q(lat, 0.99).toFixed(2),
  render_ms: +q(rs, 0.5).toFixed(2), encode_ms: +q(es, 0.5).toFixed(2) }));
srv.kill("SIGTERM");
