// The served workbench in a real browser: opens the page,
// changes the model and the segment length as a user would, waits for the
// panel's numbers to follow, waits for Rerun's viewer to draw, saves a
// screenshot and prints what the panel showed as JSON on stdout.
//   node tests/browser/workbench.mjs URL SCREENSHOT.png
// Chromium is Debian's (software rendering); flags from docs/design.md §6.
import { chromium } from "playwright-core";

const [url, screenshot] = process.argv.slice(2);
if (!url || !screenshot) {
  console.error("usage: node workbench.mjs URL SCREENSHOT.png");
  process.exit(2);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
         "--disable-quic", "--no-first-run", "--disable-background-networking"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
  const problems = [];
  page.on("pageerror", (e) => problems.push(String(e)));
  await page.goto(url);

  // The panel's numbers as shown: each table's rows of cell texts.
  const tables = () => page.evaluate(() => {
    const rows = (id) => [...document.querySelectorAll(`#${id} tr`)].map(
      (tr) => [...tr.cells].map((c) => c.textContent));
    return {
      generation: Number(document.getElementById("subject_errors").dataset.generation || -1),
      recording_generation: Number(document.getElementById("recording_errors").dataset.generation || -1),
      busy: !document.getElementById("busy").hidden,
      recording: rows("recording_errors"),
      subject: rows("subject_errors"),
      title: document.getElementById("recording_title").textContent,
    };
  });
  const settled = async (generation) => {
    await page.waitForFunction((g) => {
      const s = document.getElementById("subject_errors").dataset.generation;
      return Number(s) >= g && document.getElementById("busy").hidden;
    }, generation, { timeout: 120000 });
    return tables();
  };

  const before = await settled(1);
  await page.check("input[name=model][value=affine]");
  const afterModel = await settled(before.generation + 1);
  await page.$eval("#segment_s", (el) => {
    el.value = "1";
    el.dispatchEvent(new Event("input"));
    el.dispatchEvent(new Event("change"));
  });
  const after = await settled(afterModel.generation + 1);
  const state = await page.evaluate(() => fetch("/api/state").then((r) => r.json()));

  // Rerun's viewer: its canvas in the frame, then time to draw the stream.
  const viewer = page.frameLocator("#viewer");
  await viewer.locator("canvas").first().waitFor({ state: "attached", timeout: 120000 });
  await page.waitForTimeout(15000);
  await page.screenshot({ path: screenshot });
  console.log(JSON.stringify({ before, afterModel, after, state, problems }));
} finally {
  await browser.close();
}
