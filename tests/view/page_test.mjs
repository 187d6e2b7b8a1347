// The viewer page in headless Chromium (playwright-core driving Debian's Chromium, WebGL through
// SwiftShader): it loads with no console error and no request outside the file, the canvas
// draws a non-blank picture, and moving the time slider moves the cable.
// usage: node page_test.mjs PAGE.html   (NODE_PATH: the build's view/web/node_modules)
// Exit 77 (ctest's skip) with a message when no Chromium is installed.
import { existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

const page_file = path.resolve(process.argv[2] || '');
if (!existsSync(page_file)) { console.error(`no page '${page_file}'`); process.exit(1); }
const browsers = ['/usr/bin/chromium-headless-shell', '/usr/bin/chromium', '/usr/bin/chromium-browser'];
const exe = process.env.CABLEPATH_CHROMIUM || browsers.find((b) => existsSync(b));
if (!exe) {
  console.log('SKIPPED: no Chromium (install chromium-headless-shell; scripts/setup does)');
  process.exit(77);
}
const require = createRequire(import.meta.url);
const { chromium } = require('playwright-core');

let failures = 0;
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures++; };

const browser = await chromium.launch({
  executablePath: exe,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--no-first-run'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  const errors = [], outside = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  const url = `file://${page_file}`;
  await page.route('**/*', (route) => {
    const u = route.request().url();
    if (u.startsWith(url) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
    outside.push(u);
    return route.abort();
  });
  await page.goto(`${url}?t=0&view=iso`);
  await page.waitForSelector('body[data-ready="1"]', { timeout: 60000 });
  check(errors.length === 0, `no console error (${errors.join(' | ')})`);
  check(outside.length === 0, `no request outside the file (${outside.join(', ')})`);

  // Non-blank: many pixels unlike the background, and several colours.
  const stats = () => page.evaluate(() => {
    const c = document.querySelector('#view canvas');
    const g = document.createElement('canvas');
    g.width = c.width; g.height = c.height;
    const x = g.getContext('2d');
    x.drawImage(c, 0, 0);
    const d = x.getImageData(0, 0, g.width, g.height).data;
    const bg = [d[0], d[1], d[2]];
    let other = 0;
    const colours = new Set();
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30) other++;
      colours.add((d[i] >> 4) << 8 | (d[i + 1] >> 4) << 4 | (d[i + 2] >> 4));
    }
    return { other: other / (d.length / 4), colours: colours.size, data: Array.from(d.filter((_, i) => i % 97 === 0)) };
  });
  const before = await stats();
  check(before.other > 0.1 && before.colours > 20, `the canvas draws a picture (${(100 * before.other).toFixed(1)} % `
    + `not background, ${before.colours} colours)`);

  // Moving the slider (an input event, as a user's drag) moves the cable.
  const cable = () => page.evaluate(() => window.cablepath.current.subs.map((o) => {
    o.updateWorldMatrix(true, false);
    const p = o.getWorldPosition(o.position.clone());
    return [p.x, p.y, p.z];
  }));
  const p0 = await cable();
  // To the second pose (the pick of a pick-and-place), else a quarter of the motion.
  const t1 = await page.evaluate(() => {
    const c = window.cablepath.current;
    const poses = c.meta.poses || [];  // an empty list reads back as null
    return poses.length > 1 ? poses[1].time_s : 0.25 * c.duration;
  });
  await page.evaluate((t) => {
    const s = document.getElementById('time');
    s.value = t;
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, t1);
  await page.waitForTimeout(300);
  const p1 = await cable();
  let moved = 0;
  for (let i = 0; i < p0.length; ++i) moved = Math.max(moved, Math.hypot(p1[i][0] - p0[i][0], p1[i][1] - p0[i][1], p1[i][2] - p0[i][2]));
  check(p0.length > 0 && moved > 0.01, `the slider moves the cable (${p0.length} sub-segments, up to ${(moved * 1e3).toFixed(0)} mm)`);
  const after = await stats();
  let changed = 0;
  for (let i = 0; i < before.data.length; ++i) changed += before.data[i] !== after.data[i];
  check(changed > 0.01 * before.data.length, `the picture changes with the slider (${changed} of ${before.data.length} samples)`);
  const label = await page.textContent('#time-label');
  check(label.startsWith(t1.toFixed(2)), `the time label follows (${label})`);
  check(errors.length === 0, `still no console error (${errors.join(' | ')})`);
} finally {
  await browser.close();
}
console.log(failures ? `${failures} failed` : 'all passed');
process.exit(failures ? 1 : 0);
