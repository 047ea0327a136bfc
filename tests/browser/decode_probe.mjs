// Probe: how long headless Chromium takes to decode and draw one 1280x720 frame.
import puppeteer from "puppeteer-core";
import fs from "node:fs";
const flags = (process.env.FLAGS || "--disable-gpu").split(" ").filter(Boolean);
const browser = await puppeteer.launch({ executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", ...flags],
  defaultViewport: { width: 1280, height: 744 } });
const page = await browser.newPage();
await page.setContent('<canvas id=c width=1280 height=720></canvas><img id=i>');
for (const f of process.argv.slice(2)) {
  const b64 = fs.readFileSync(f).toString("base64");
  const r = await page.evaluate(async (b64, mime) => {
    const bytes = Uint8Array.from(atob(b64), c => c.charCodeAt(0));
    const blob = new Blob([bytes], { type: mime });
    const ctx = document.getElementById("c").getContext("2d");
    const t = { bitmap: [], draw: [], img: [] };
    for (let k = 0; k < 40; k++) {
      const t0 = performance.now();
      const bmp = await createImageBitmap(blob);
      const t1 = performance.now();
      ctx.drawImage(bmp, 0, 0); bmp.close();
      await new Promise(r => requestAnimationFrame(r));
      const t2 = performance.now();
      t.bitmap.push(t1 - t0); t.draw.push(t2 - t1);
      const img = document.getElementById("i"); const u = URL.createObjectURL(blob);
      const t3 = performance.now(); img.src = u; await img.decode(); t.img.push(performance.now() - t3); URL.revokeObjectURL(u);
    }
    const med = a => a.sort((x, y) => x - y)[a.length >> 1].toFixed(2);
    return { bitmap: med(t.bitmap), draw_raf: med(t.draw), img_decode: med(t.img) };
  }, b64, f.endsWith(".png") ? "image/png" : "image/jpeg");
  console.log(f, JSON.stringify(r));
}
await browser.close();
