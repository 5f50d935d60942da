// The browser test of the web view (crates/cli/tests/web.rs): Debian's Chromium, driven by
// playwright-core, loads the page of a run served by `hri run --serve --human web`, shows the robot the
// target ("show it", then "yes" to the image of what it learned), reads the map and the robot's question
// from the DOM, clicks "yes" and waits for the page to say the answer was taken; then it waits WAIT_S
// more seconds (the run going on) and takes a screenshot (and one of the showing: SCREENSHOT-teaching.png).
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
  // The showing: "show it"; then "is this the ...?" with the image of what the robot learned: "yes".
  await page.locator('#questions .q[data-subject="teach: show"] button').first().click({ timeout: 60000 });
  const confirm = page.locator('#questions .q[data-subject="teach: confirm"]').first();
  await confirm.waitFor({ timeout: 60000 });
  await page.waitForFunction(() => {
    const i = document.querySelector("#questions img.taught");
    return i && i.complete && i.naturalWidth > 0;
  }, null, { timeout: 10000 });
  const teaching = {
    question: await confirm.locator(".text").textContent(),
    imageWidth: await page.evaluate(() => document.querySelector("#questions img.taught").naturalWidth),
  };
  await page.screenshot({ path: shot.replace(/\.png$/, "") + "-teaching.png" });
  await confirm.locator("button", { hasText: "yes" }).click();
  // The robot's own question.
  const robots = page.locator('#questions .q:not([data-subject^="teach:"])').first();
  const button = robots.locator("button", { hasText: "yes" });
  await button.waitFor({ timeout: 60000 });
  const question = await robots.locator(".text").textContent();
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
  console.log(JSON.stringify({ teaching, question, map, reply, events, errors, first_state_ms, answered_ms }));
  if (errors.length) process.exitCode = 1;
} catch (e) {
  console.error(String(e));
  process.exitCode = 1;
} finally {
  await browser.close();
}
