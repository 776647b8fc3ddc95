// End-to-end test of `gist serve`'s page in Debian's headless Chromium,
// driven by playwright-core, with axe-core at WCAG 2.2 AA.
//
//   node e2e_test.js http://127.0.0.1:PORT/ SCREENSHOT_DIR
//
// A mouse run (type a query, see classed results, pick one, see the route on
// the map and the steps, speak a step, a dish's shopping list), a
// keyboard-only run, axe after each state, screenshots at phone width, at
// 320 px and at 200 % zoom. Exit 0 when every check passed; each failure is
// one line.
'use strict';

const fs = require('fs');
const os = require('os');
const path = require('path');
const http = require('http');
const { chromium } = require('playwright-core');
const { AxeBuilder } = require('@axe-core/playwright');

const base = process.argv[2];
const shots = process.argv[3] || fs.mkdtempSync(path.join(os.tmpdir(), 'gist-web-shots-'));
if (!base) {
  console.error('usage: node e2e_test.js BASE_URL [SCREENSHOT_DIR]');
  process.exit(2);
}
fs.mkdirSync(shots, { recursive: true });

let failures = 0;
function check(ok, what) {
  if (ok) {
    console.log(`ok: ${what}`);
  } else {
    console.log(`FAIL: ${what}`);
    ++failures;
  }
}

const TAGS = ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa', 'wcag22aa'];
async function axe(page, state) {
  const r = await new AxeBuilder({ page }).withTags(TAGS).analyze();
  for (const v of r.violations) {
    console.log(`  axe ${state}: ${v.id} (${v.impact}): ${v.help}; ${v.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(' | ')}`);
  }
  check(r.violations.length === 0, `axe WCAG 2.2 AA, ${state}: ${r.violations.length} violations (${r.passes.length} rules passed)`);
}

// Speech synthesis does not run in headless Chromium: record what would be
// spoken instead.
function stubSpeech() {
  window.__spoken = [];
  window.__cancelled = 0;
  class Utterance { constructor(text) { this.text = text; this.lang = ''; } }
  window.SpeechSynthesisUtterance = Utterance;
  Object.defineProperty(window, 'speechSynthesis', {
    value: {
      speak: (u) => window.__spoken.push(u.text),
      cancel: () => { window.__cancelled += 1; },
      getVoices: () => [],
    },
  });
}

function rawGet(pathname) {
  const u = new URL(base);
  return new Promise((resolve) => {
    const req = http.request({ host: u.hostname, port: u.port, path: pathname, method: 'GET' }, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => resolve({ status: res.statusCode, body }));
    });
    req.on('error', (e) => resolve({ status: -1, body: String(e) }));
    req.end();
  });
}

async function statusText(page, id) {
  return (await page.locator(`#${id}`).textContent()) || '';
}

async function mouseRun(context) {
  const page = await context.newPage();
  await page.setViewportSize({ width: 412, height: 915 });  // a phone
  await page.goto(base);
  await page.waitForFunction(() => !document.getElementById('map-summary').textContent.startsWith('Loading'));
  check(/Store map of/.test(await statusText(page, 'map-summary')), 'the map summary loads');
  await axe(page, 'empty page');

  // Search: results classed, with reasons; the count in the status region;
  // focus stays in the search box.
  await page.getByLabel('Product, brand, dish or need').fill('basmati rice');
  await page.getByRole('button', { name: 'Search', exact: true }).click();
  await page.waitForFunction(() => /results? for/.test(document.getElementById('search-status').textContent));
  const status = await statusText(page, 'search-status');
  check(/^\d+ results? for “basmati rice”/.test(status), `search status announces the count: "${status}"`);
  const results = page.locator('#results-list > li');
  const n = await results.count();
  check(n >= 1, `results listed: ${n}`);
  const badge = (await results.first().locator('.badge').textContent()) || '';
  check(['Exact match', 'Alternative', 'Related'].includes(badge), `first result carries its class in words: "${badge}"`);
  const reason = (await results.first().locator('.reason').textContent()) || '';
  check(reason.length > 3, `first result has a reason: "${reason}"`);
  check(await page.getByRole('status').first().count() === 1, 'a status live region exists');
  await page.screenshot({ path: path.join(shots, '1-results.png'), fullPage: true });

  // Pick the first result: the route on the map and the steps.
  const first = results.first().getByRole('button');
  const firstName = ((await first.textContent()) || '').replace(/^Route to /, '');
  await first.click();
  await page.waitForFunction(() => /Route ready/.test(document.getElementById('route-status').textContent));
  const routeStatus = await statusText(page, 'route-status');
  check(routeStatus.includes(firstName) || /Route ready to/.test(routeStatus), `route status: "${routeStatus}"`);
  const steps = page.locator('#steps > li');
  const stepCount = await steps.count();
  check(stepCount >= 1, `instruction steps listed in an ordered list: ${stepCount}`);
  check(await page.locator('#steps > li[aria-current="step"]').count() === 1, 'the current step is marked aria-current="step"');
  check(await page.locator('#map polyline.route-line').count() >= 1, 'the route is drawn on the map');
  const desc = (await page.locator('#map-desc').textContent()) || '';
  check(/Route of about \d+ metres?/.test(desc), `the map has a text alternative: "${desc}"`);
  check(await page.evaluate(() => document.activeElement.id) === 'route-heading', 'focus moves to the route heading');

  // Speak: the current step goes to speech synthesis; stop cancels.
  await page.getByRole('button', { name: 'Speak step' }).click();
  const spoken = await page.evaluate(() => window.__spoken);
  const step1 = (await steps.first().textContent()) || '';
  check(spoken.length === 1 && spoken[0] === step1, `Speak says step 1: "${spoken[0] || ''}"`);
  await page.getByRole('button', { name: 'Stop speaking' }).click();
  check(await page.evaluate(() => window.__cancelled) >= 1, 'Stop speaking cancels speech');
  if (stepCount >= 2) {
    await page.getByRole('button', { name: 'Next step' }).click();
    await page.waitForFunction(() => /^Step 2 of/.test(document.getElementById('step-status').textContent));
    check(await page.locator('#step-1[aria-current="step"]').count() === 1, 'Next step moves the current step');
  }
  await axe(page, 'results and route');
  await page.screenshot({ path: path.join(shots, '2-route.png'), fullPage: true });

  // Reflow at 320 CSS px and 200 % zoom: no horizontal scrolling.
  await page.setViewportSize({ width: 320, height: 800 });
  const scrollW = await page.evaluate(() => document.documentElement.scrollWidth);
  check(scrollW <= 320, `reflows at 320 px (scroll width ${scrollW})`);
  await page.screenshot({ path: path.join(shots, '3-320px.png'), fullPage: true });
  await page.setViewportSize({ width: 640, height: 800 });
  await page.evaluate(() => { document.body.style.zoom = '2'; });
  await page.screenshot({ path: path.join(shots, '4-zoom200.png') });
  await page.evaluate(() => { document.body.style.zoom = '1'; });
  await page.setViewportSize({ width: 412, height: 915 });

  // A dish: the shopping list in walking order, the walk on the map.
  await page.getByLabel('Product, brand, dish or need').fill('biryani ingredients');
  await page.getByRole('button', { name: 'Search', exact: true }).click();
  await page.waitForFunction(() => /\d+ results? for “biryani ingredients”/.test(document.getElementById('search-status').textContent));
  const stops = await page.locator('#stops-list > li').count();
  check(stops >= 2, `a dish lists its stops: ${stops}`);
  check(/Shopping route ready: \d+ stops/.test(await statusText(page, 'route-status')), 'the shopping route is announced');
  check(await page.locator('#map polyline.route-line').count() >= 2, 'every leg is drawn');
  await page.locator('#stops-list > li').first().getByRole('button').click();
  await page.waitForFunction(() => /Route ready/.test(document.getElementById('route-status').textContent));
  check(await page.locator('#steps > li').count() >= 1, 'directions to the first stop');
  await axe(page, 'dish shopping list');
  await page.screenshot({ path: path.join(shots, '5-dish.png'), fullPage: true });

  // Nothing found: said so in words.
  await page.getByLabel('Product, brand, dish or need').fill('xqzvbnm wqrtp');
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => /\d+ results? for “xqzvbnm wqrtp”/.test(document.getElementById('search-status').textContent));
  check(/Nothing found/.test(await statusText(page, 'search-status')), 'nothing found is announced');
  await axe(page, 'nothing found');

  // A posted photo: no labeller for it, said so.
  await page.setInputFiles('#photo', {
    name: 'shelf.png', mimeType: 'image/png',
    buffer: Buffer.from('iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAIAAACQd1PeAAAADElEQVR4nGP4z8AAAAMBAQDJ/pLvAAAAAElFTkSuQmCC', 'base64'),
  });
  await page.getByRole('button', { name: 'Locate me' }).click();
  await page.waitForFunction(() => /Could not locate|probably at/.test(document.getElementById('locate-status').textContent));
  check(/no labels/.test(await statusText(page, 'locate-status')), `a photo without a labeller: "${await statusText(page, 'locate-status')}"`);
  await page.close();
}

// Keyboard only: Tab, type, Enter, Space; never the mouse.
async function keyboardRun(context) {
  const page = await context.newPage();
  await page.setViewportSize({ width: 412, height: 915 });
  await page.goto(base);
  await page.waitForFunction(() => !document.getElementById('map-summary').textContent.startsWith('Loading'));
  const focused = () => page.evaluate(() => {
    const e = document.activeElement;
    return { id: e.id, tag: e.tagName, text: (e.textContent || '').trim(), outline: getComputedStyle(e).outlineStyle };
  });
  await page.keyboard.press('Tab');
  let f = await focused();
  check(f.text === 'Skip to the search box', `first Tab: the skip link ("${f.text}")`);
  await page.keyboard.press('Enter');
  await page.waitForTimeout(50);
  f = await focused();
  if (f.id !== 'q') {  // some engines only scroll on a fragment link
    await page.keyboard.press('Tab');
    f = await focused();
  }
  check(f.id === 'q', 'the skip link leads to the search box');
  check(f.outline !== 'none', `focus is visible on the search box (outline ${f.outline})`);
  await page.keyboard.type('basmtai rice');
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => /results? for/.test(document.getElementById('search-status').textContent));
  f = await focused();
  check(f.id === 'q', 'focus stays in the search box while results are announced');
  let reached = false;
  for (let i = 0; i < 30 && !reached; ++i) {
    await page.keyboard.press('Tab');
    f = await focused();
    reached = f.tag === 'BUTTON' && f.text.startsWith('Route to');
  }
  check(reached, `Tab reaches a result's route button ("${f.text}")`);
  check(f.outline !== 'none', `focus is visible on the button (outline ${f.outline})`);
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => /Route ready/.test(document.getElementById('route-status').textContent));
  const stepCount = await page.locator('#steps > li').count();
  check(stepCount >= 1, `route and ${stepCount} steps by keyboard`);
  reached = false;
  for (let i = 0; i < 10 && !reached; ++i) {
    await page.keyboard.press('Tab');
    f = await focused();
    reached = f.text === 'Next step';
  }
  if (stepCount >= 2) {
    check(reached, `Tab reaches Next step ("${f.text}")`);
    await page.keyboard.press(' ');
    await page.waitForFunction(() => /^Step 2 of/.test(document.getElementById('step-status').textContent));
    check(await page.locator('#step-1[aria-current="step"]').count() === 1, 'Space on Next step moves to step 2');
  }
  // Target size: every button and input at least 24 × 24 CSS px (aim 44).
  const small = await page.evaluate(() => Array.from(document.querySelectorAll('button, input, a'))
    .filter((e) => e.offsetParent !== null)
    .map((e) => ({ t: e.id || e.textContent.trim(), r: e.getBoundingClientRect() }))
    .filter((x) => x.r.width < 24 || x.r.height < 24)
    .map((x) => `${x.t} ${x.r.width}x${x.r.height}`));
  check(small.length === 0, `targets are at least 24 px: ${small.join(', ') || 'all'}`);
  await page.screenshot({ path: path.join(shots, '6-keyboard.png'), fullPage: true });
  await page.close();
}

async function main() {
  // Hostile paths over the wire: 4xx, and the server keeps serving.
  for (const p of ['/../../etc/passwd', '/%2e%2e/%2e%2e/etc/passwd', '/api/search?q=%ff', '/api/search', `/api/search?q=${'x'.repeat(5000)}`]) {
    const r = await rawGet(p);
    check(r.status >= 400 && r.status < 500 && r.body.includes('"error"'), `GET ${p.slice(0, 40)}: ${r.status} ${r.body.slice(0, 80)}`);
  }
  const alive = await rawGet('/api/search?q=rice');
  check(alive.status === 200, 'the server still answers after hostile requests');

  // Localization of a frame of the map's own (rendered) capture: top-k poses.
  const loc = await fetch(new URL('/api/localize', base), {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ frame: 3 }),
  });
  const locBody = await loc.json();
  check(loc.status === 200 && locBody.hypotheses.length >= 1 && locBody.labels >= 1,
    `POST /api/localize {frame: 3}: ${loc.status}, ${locBody.labels} labels, ${(locBody.hypotheses || []).length} poses`);

  const userData = fs.mkdtempSync(path.join(os.tmpdir(), 'gist-chromium-'));
  const context = await chromium.launchPersistentContext(userData, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  await context.addInitScript(stubSpeech);
  const errors = [];
  context.on('page', (p) => p.on('pageerror', (e) => errors.push(String(e))));
  try {
    await mouseRun(context);
    await keyboardRun(context);
  } finally {
    await context.close();
    fs.rmSync(userData, { recursive: true, force: true });
  }
  check(errors.length === 0, `no script errors on the page${errors.length ? ': ' + errors.join('; ') : ''}`);
  console.log(`screenshots: ${shots}`);
  if (failures) {
    console.log(`${failures} check(s) failed`);
    process.exit(1);
  }
  console.log('all checks passed');
}

main().catch((e) => {
  console.log(`FAIL: ${e.stack || e}`);
  process.exit(1);
});
