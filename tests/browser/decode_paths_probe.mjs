// Probe: ways headless Chromium can put a 1280x720 frame on a canvas, from a page on 127.0.0.1 (a secure
// context, for WebCodecs): createImageBitmap of the JPEG (with and without its options), WebCodecs ImageDecoder,
// raw RGBA by putImageData, raw RGBA through DecompressionStream; and whether VideoDecoder takes H.264.
//   node decode_paths_probe.mjs FRAME.jpg FRAME.png   (medians of 30, ms; docs/serve.md)
import puppeteer from "puppeteer-core";
import fs from "node:fs";
const browser = await puppeteer.launch({ executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage"],
  defaultViewport: { width: 1280, height: 744 } });
import http from "node:http";
const hs = http.createServer((q, a) => { a.setHeader("Content-Type", "text/html"); a.end("<canvas id=c width=1280 height=720></canvas>"); });
await new Promise(r => hs.listen(0, "127.0.0.1", r));
const page = await browser.newPage();
await page.goto("http://127.0.0.1:" + hs.address().port + "/");
const jpg = fs.readFileSync(process.argv[2]).toString("base64"), png = fs.readFileSync(process.argv[3]).toString("base64");
const r = await page.evaluate(async (jpg, png) => {
  const bytes = b64 => Uint8Array.from(atob(b64), c => c.charCodeAt(0));
  const J = bytes(jpg), P = bytes(png);
  const ctx = document.getElementById("c").getContext("2d");
  const raf = () => new Promise(r => requestAnimationFrame(r));
  const bm = await createImageBitmap(new Blob([P], { type: "image/png" }));
  ctx.drawImage(bm, 0, 0);
  const raw = ctx.getImageData(0, 0, 1280, 720);
  // deflate-raw of the RGBA
  const cs = new Blob([raw.data]).stream().pipeThrough(new CompressionStream("deflate-raw"));
  const Z = new Uint8Array(await new Response(cs).arrayBuffer());
  const out = { hasImageDecoder: typeof ImageDecoder, hasVideoDecoder: typeof VideoDecoder, zbytes: Z.length };
  const T = {};
  const time = async (name, f) => { T[name] = []; for (let k = 0; k < 30; k++) { const t0 = performance.now(); await f(); T[name].push(performance.now() - t0); } };
  await time("bitmap_blob", async () => { const b = await createImageBitmap(new Blob([J], { type: "image/jpeg" })); ctx.drawImage(b, 0, 0); b.close(); });
  await time("bitmap_blob_opts", async () => { const b = await createImageBitmap(new Blob([J], { type: "image/jpeg" }), { colorSpaceConversion: "none", premultiplyAlpha: "none", imageOrientation: "none" }); ctx.drawImage(b, 0, 0); b.close(); });
  if (typeof ImageDecoder !== "undefined") await time("imagedecoder", async () => { const d = new ImageDecoder({ data: J, type: "image/jpeg", colorSpaceConversion: "none" }); const { image } = await d.decode(); ctx.drawImage(image, 0, 0); image.close(); d.close(); });
  await time("putimage_raw", async () => { const id = new ImageData(new Uint8ClampedArray(raw.data), 1280, 720); ctx.putImageData(id, 0, 0); });
  await time("inflate_put", async () => { const ab = await new Response(new Blob([Z]).stream().pipeThrough(new DecompressionStream("deflate-raw"))).arrayBuffer(); ctx.putImageData(new ImageData(new Uint8ClampedArray(ab), 1280, 720), 0, 0); });
  await time("raf", raf);
  out.secure = isSecureContext;
  if (typeof VideoDecoder !== "undefined") out.h264 = await VideoDecoder.isConfigSupported({ codec: "avc1.42001f", codedWidth: 1280, codedHeight: 720, hardwareAcceleration: "prefer-software" }).then(s => s.supported, e => String(e));
  await time("bitmap_imagedata", async () => { const b = await createImageBitmap(new ImageData(new Uint8ClampedArray(raw.data), 1280, 720)); ctx.drawImage(b, 0, 0); b.close(); });
  const med = a => +a.sort((x, y) => x - y)[a.length >> 1].toFixed(2);
  for (const k in T) out[k] = med(T[k]);
  return out;
}, jpg, png);
console.log(JSON.stringify(r));
await browser.close(); hs.close();
