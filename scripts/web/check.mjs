// The browser test of the web view (crates/cli/tests/web.rs): Debian's Chromium, driven by
// playwright-core, loads the page of a run served by `hri run --serve --human web`, reads the map and the
// robot's question from the DOM, clicks "yes" and waits for the page to say the answer was taken; then
// it waits WAIT_S more seconds (the run going on) and takes a screenshot.
// Usage: node check.mjs URL SCREENSHOT.png [WAIT_S]. Prints one JSON object; exits 1 on failure.
import { chromium } from "playwright-core";

const [url, shot, wait = "3"] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  // Loopback only: no background connections out of this machine.
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 860 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  const t0 = Date.now();
  await page.goto(url);
  // Loaded: the first state drawn (the clock line says the virtual time).
  await page.waitForFunction(() => /virtual s/.test(document.getElementById("clock").textContent), null,
    { timeout: 10000 });
  const first_state_ms = Date.now() - t0;
  const button = page.locator("#questions .q button", { hasText: "yes" }).first();
  await button.waitFor({ timeout: 60000 });
  const question = await page.locator("#questions .q .text").first().textContent();
  // The map canvas, drawn: its size and how many of its pixels are not blank.
  const map = await page.evaluate(() => {
    const c = document.getElementById("map");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let painted = 0, blue = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] > 0) painted++;
      if (d[i] < 80 && d[i + 1] < 120 && d[i + 2] > 200) blue++;
    }
    return { width: c.width, height: c.height, painted, robotPixels: blue };
  });
  await button.click();
  await page.waitForFunction(() => document.getElementById("reply").textContent.startsWith("you said"), null,
    { timeout: 10000 });
  const reply = await page.locator("#reply").textContent();
  const answered_ms = Date.now() - t0;
  await page.waitForTimeout(Number(wait) * 1000);
  const events = await page.locator("#events li").count();
  await page.screenshot({ path: shot });
  console.log(JSON.stringify({ question, map, reply, events, errors, first_state_ms, answered_ms }));
  if (errors.length) process.exitCode = 1;
} catch (e) {
  console.error(String(e));
  process.exitCode = 1;
} finally {
  await browser.close();
}
