// Drives Debian's chromium with playwright-core for the web tests (no
// browser download).  Reads a script of steps as JSON on stdin and prints
// {"results": [...], "requests": [...], "errors": [...]} on stdout:
//
//   {"goto": URL}                      open a page (file:// URLs)
//   {"eval": "js expression"}          its value is pushed to results
//   {"waitFor": "js expression", "timeoutMs": N}   poll until truthy
//   {"press": "Space"}                 a real key press (CDP input events)
//   {"screenshot": PATH, "selector": CSS}          PNG of an element
//   {"screenshot": PATH, "page": true}              PNG of the viewport
//   {"init": "js source"}              run before every page's own scripts (a fake clock)
//
// The network is off (the context is offline) and every http(s) request is
// aborted and reported in "requests", so a page that needs the network fails.
// With "confine": a file:// URL prefix, every file:// request outside it is
// reported in "outside".
import { chromium } from "playwright-core";

const input = await new Promise((resolve) => {
  let text = "";
  process.stdin.setEncoding("utf8");
  process.stdin.on("data", (chunk) => (text += chunk));
  process.stdin.on("end", () => resolve(text));
});
const job = JSON.parse(input);

const browser = await chromium.launch({
  executablePath: job.executable || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--no-first-run", "--disable-sync"],
});
const out = { results: [], requests: [], errors: [] };
try {
  const context = await browser.newContext({
    viewport: job.viewport || { width: 800, height: 600 },
    deviceScaleFactor: 1,
    offline: true,
  });
  await context.route(/^(https?|wss?):/, (route) => {
    out.requests.push(route.request().url());
    return route.abort();
  });
  // {"site": "file:///.../site/"}: every request the pages make is recorded in
  // "loaded", and any not under the site's folder in "requests" (and refused
  // where the browser lets it be routed).
  if (job.site) {
    out.loaded = [];
    context.on("request", (request) => {
      const url = request.url();
      out.loaded.push(url);
      if (!url.startsWith(job.site) && !/^(https?|wss?):/.test(url)) out.requests.push(url);
    });
    await context.route((url) => !url.href.startsWith(job.site), (route) => {
      return route.abort();
    });
  }
  const page = await context.newPage();
  if (job.confine) {
    // Every file the page asks for outside this folder (file:// is not routed: recorded).
    out.outside = [];
    page.on("request", (r) => {
      const url = r.url();
      if (url.startsWith("file:") && !url.startsWith(job.confine)) out.outside.push(url);
    });
  }
  page.on("pageerror", (e) => out.errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") out.errors.push(m.text()); });
  for (const step of job.steps) {
    out.step = step;
    if (step.init) {
      await context.addInitScript(step.init);
    } else if (step.goto) {
      // A new document even when only the fragment differs.
      await page.goto("about:blank");
      await page.goto(step.goto);
    } else if (step.eval) {
      out.results.push(await page.evaluate(step.eval));
    } else if (step.waitFor) {
      await page.waitForFunction(step.waitFor, null, { timeout: step.timeoutMs || 60000, polling: 20 });
    } else if (step.press) {
      await page.keyboard.press(step.press);
    } else if (step.screenshot) {
      if (step.page) await page.screenshot({ path: step.screenshot });
      else await page.locator(step.selector || "canvas").screenshot({ path: step.screenshot });
    } else {
      throw new Error("unknown step " + JSON.stringify(step));
    }
  }
} catch (e) {
  // Which step failed, and what the page said before it.
  out.failed = String(e && e.stack || e);
  process.exitCode = 1;
} finally {
  await browser.close();
}
process.stdout.write(JSON.stringify(out));
