import { chromium } from "playwright-core";
const webgpu = process.argv[3] === "webgpu";
const args = ["--no-sandbox","--disable-quic","--no-first-run","--disable-background-networking","--disable-component-update","--disable-sync","--enable-unsafe-swiftshader"];
if (webgpu) args.push("--enable-unsafe-webgpu","--enable-features=Vulkan","--use-angle=swiftshader","--use-vulkan=swiftshader");
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args });
const page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
page.on("console", (m) => console.log("console:", m.text()));
page.on("pageerror", (e) => console.log("pageerror:", e.message));
await page.goto("http://127.0.0.1:4173/");
await page.waitForSelector("body[data-ready='1']", { timeout: 60000 });
await page.waitForTimeout(800);
const steps = process.env.STEPS ? JSON.parse(process.env.STEPS) : [];
for (const s of steps) {
  if (s.click) await page.click(s.click);
  if (s.key) await page.keyboard.press(s.key);
  if (s.drag) {
    const box = await page.locator("#stage").boundingBox();
    const [x0, y0, x1, y1] = s.drag;
    await page.mouse.move(box.x + x0, box.y + y0);
    await page.mouse.down();
    for (let k = 1; k <= 10; k++) await page.mouse.move(box.x + x0 + (x1 - x0) * k / 10, box.y + y0 + (y1 - y0) * k / 10);
    if (s.shotDuring) await page.screenshot({ path: s.shotDuring });
    await page.mouse.up();
  }
  await page.waitForTimeout(300);
}
await page.screenshot({ path: process.argv[2] });
console.log("status:", await page.locator("#status").textContent());
console.log("hint:", await page.locator("#hint").textContent());
console.log("message:", await page.locator("#message").textContent());
await browser.close();
