// The browser hand in a real headless Chromium: serve replays a simulated take, the page
// connects over the WebSocket, receives frames, and draws the hand (pixels are counted).
// Usage: node viewer.test.mjs FINGERTRACK TAKE[,LEFT_TAKE] SCREENSHOT.png HTTP_PORT NATNET_PORT
// (two takes: a right and a left hand, tracked side by side)
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, '../../web/package.json'));
const { chromium } = require('playwright-core');

const [bin, take, shot, httpPort, natnetPort] = process.argv.slice(2);
const results = [];
function check(name, ok, detail = '') {
  results.push(ok);
  console.log(`${ok ? 'ok' : 'FAILED'}: ${name}${detail ? ' — ' + detail : ''}`);
}

const takes = take.split(',');
const serve = spawn(bin, ['serve', '--replay', ...takes, ...(takes.length > 1 ? ['--hands', 'right,left'] : []), '--http', httpPort, '--command-port', natnetPort, '--data-port', String(Number(natnetPort) + 1),
  '--duration', '90', '--quiet'], { stdio: ['ignore', 'pipe', 'inherit'] });
let out = '';
const url = await new Promise((resolve, reject) => {
  const t = setTimeout(() => reject(new Error('serve did not start: ' + out)), 30000);
  serve.stdout.on('data', (d) => {
    out += d;
    const m = out.match(/browser hand at (http:\/\/\S+)/);
    if (m) { clearTimeout(t); resolve(m[1]); }
  });
  serve.on('exit', (c) => reject(new Error(`serve exited (${c}): ${out}`)));
});

let browser, replay, second;
try {
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--disable-dev-shm-usage', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
  });
  const page = await browser.newPage({ viewport: { width: 1200, height: 800 } });
  // Software WebGL on two cores busy with other tests (ctest -j2) keeps the page's main thread
  // from a click for longer than Playwright's default 30 s: the clean-clone run of 2026-12-24's
  // seventh session timed out clicking #play (the test alone: 29 s in all). The test's own
  // timeout (300 s, CMake) still bounds it.
  page.setDefaultTimeout(120000);
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.__ft && window.__ft.frames > 60 && window.__ft.status, null, { timeout: 30000 });
  const s = await page.evaluate(() => ({ frames: window.__ft.frames, joints: window.__ft.hello.joints.length, bones: window.__ft.hello.bones.length,
    framesIn: window.__ft.status.frames_in, conn: document.getElementById('conn').textContent, hands: document.querySelectorAll('.hand').length }));
  check('page connected', s.conn === 'connected', s.conn);
  check('frames received over the WebSocket', s.frames > 60, `${s.frames} frames shown, serve read ${s.framesIn}`);
  check('abstract hand: 20 joints and the bones', s.joints === 20 && s.bones >= 15, `${s.joints} joints, ${s.bones} bones`);
  check('status panel shows every hand', s.hands === takes.length, `${s.hands} hands`);
  await page.waitForTimeout(500);
  // Pixels of the 3-D view of a kind: 'hand' (neither background nor grid: whatever draws the
  // hand) or 'skin' (skin-coloured: hue 10-40°, saturated).
  const viewPixels = (kind) => page.evaluate((kind) => {
    const c = document.querySelector('#view canvas');
    const k = document.createElement('canvas');
    k.width = c.width; k.height = c.height;
    const g = k.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, k.width, k.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      const r = d[i], gg = d[i + 1], b = d[i + 2];
      const sat = Math.max(r, gg, b) - Math.min(r, gg, b);
      if (kind === 'hand' ? sat > 40 || Math.max(r, gg, b) > 150 : r > gg && gg > b && r - b > 40 && r > 90) n++;
    }
    return n;
  }, kind);
  const drawn = await viewPixels('hand');
  check('the hand is drawn', drawn > 500, `${drawn} hand pixels`);
  // The skinned hand (the default view): built, shown, and its bones on the frame's joints.
  const skin = await page.evaluate(() => {
    const st = window.__ft, f = st.lastFrame;
    return st.hands.map((H, k) => {
      if (!H.skin) return { built: false };
      const J = f.hands[k].joints;
      let worst = 0;
      for (let fi = 0; fi < 5; fi++)
        for (let s = 0; s < 3; s++) {
          const b = H.skin.bones[3 * fi + s].position, p = J[4 * fi + s];
          worst = Math.max(worst, Math.hypot(b.x - p[0], b.y - p[1], b.z - p[2]));
        }
      return { built: true, visible: H.skin.mesh.visible, vertices: H.skin.mesh.geometry.attributes.position.count, worst,
               spheres: H.joints.filter((m) => m.visible).length, side: H.side };
    });
  });
  for (const h of skin) {
    check(`skinned ${h.side} hand built and shown`, h.built && h.visible && h.vertices > 1000, JSON.stringify(h));
    check(`skinned ${h.side} hand's bones on the joints`, h.built && h.worst < 1e-6, `${h.worst} m`);
    check(`spheres hidden in the mesh view (${h.side})`, h.spheres === 0, `${h.spheres} shown`);
  }
  const meshPixels = await viewPixels('skin');
  check('the hand mesh is drawn', meshPixels > 500, `${meshPixels} skin-coloured pixels`);
  await page.screenshot({ path: shot });
  // Switched to the spheres and cylinders: the mesh goes, the spheres come.
  await page.selectOption('#viewmode', 'skeleton');
  await page.waitForTimeout(300);
  const sk = await page.evaluate(() => window.__ft.hands.map((H) => ({ mesh: H.skin && H.skin.mesh.visible, spheres: H.joints.filter((m) => m.visible).length })));
  check('skeleton view: spheres shown, mesh hidden', sk.every((h) => !h.mesh && h.spheres === 20), JSON.stringify(sk));
  // The canvas shows the new view from its next rendered frame: under load (ctest -j2) that can
  // come later than the 300 ms above, so look again for up to 5 s before calling it a failure.
  let skelPixels = await viewPixels('skin');
  for (let i = 0; i < 20 && skelPixels >= meshPixels / 4; ++i) {
    await page.waitForTimeout(250);
    skelPixels = await viewPixels('skin');
  }
  check('skeleton view draws no skin', skelPixels < meshPixels / 4, `${skelPixels} skin-coloured pixels (mesh view ${meshPixels})`);
  await page.screenshot({ path: shot.replace(/\.png$/, '-skeleton.png') });
  await page.selectOption('#viewmode', 'mesh');
  // The timeline under the scrubber: confidence colours for the frames so far.
  const tlPixels = await page.evaluate(() => {
    const c = document.getElementById('timeline');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 60) n++;
    return { n, w: c.width, h: c.height };
  });
  check('timeline of confidences drawn', tlPixels.n > tlPixels.w * 5, JSON.stringify(tlPixels));
  check('no page errors', errors.length === 0, errors.join('; '));
  // Scrubbing back through the history shows an older frame.
  await page.click('#play');
  await page.evaluate(() => { const p = document.getElementById('pos'); p.value = '5'; p.dispatchEvent(new Event('input')); });
  const when = await page.textContent('#when');
  check('scrubber moves back in time', /^frame \d+/.test(when), when);

  // A NatNet server on the lab network names itself: the status panel shows the name as text,
  // it never runs as the page's HTML (a replay standing in for it, named with markup).
  await page.close();  // its WebGL view would keep the two cores busy
  const hostile = '<img src=x onerror="window.__xss=1">Motive';
  const np = 25620, hp = 25622;
  replay = spawn(bin, ['replay', takes[0], '--loop', '--app-name', hostile, '--command-port', String(np), '--data-port', String(np + 1), '--duration', '60'],
    { stdio: ['ignore', 'pipe', 'inherit'] });
  await new Promise((resolve, reject) => {
    let r = '';
    const t = setTimeout(() => reject(new Error('replay did not start: ' + r)), 30000);
    replay.stdout.on('data', (d) => { r += d; if (r.includes('replay: ')) { clearTimeout(t); resolve(); } });
  });
  second = spawn(bin, ['serve', '--natnet', '127.0.0.1', '--command-port', String(np), '--data-port', String(np + 1), '--http', String(hp), '--duration', '60', '--quiet'],
    { stdio: ['ignore', 'pipe', 'inherit'] });
  const url2 = await new Promise((resolve, reject) => {
    let o = '';
    const t = setTimeout(() => reject(new Error('the second serve did not start: ' + o)), 30000);
    second.stdout.on('data', (d) => { o += d; const m = o.match(/browser hand at (http:\/\/\S+)/); if (m) { clearTimeout(t); resolve(m[1]); } });
  });
  const page2 = await browser.newPage();
  await page2.goto(url2);
  await page2.waitForFunction(() => window.__ft && window.__ft.status && window.__ft.status.server, null, { timeout: 30000 });
  await page2.waitForTimeout(300);
  const h = await page2.evaluate(() => ({ xss: window.__xss, imgs: document.querySelectorAll('#stats img').length,
    text: document.getElementById('stats').textContent, app: window.__ft.status.server.app }));
  check('a server name with markup is shown as text, never run', h.xss === undefined && h.imgs === 0 && h.text.includes('<img src=x'), JSON.stringify(h));
} catch (e) {
  check('viewer ran', false, String(e));
} finally {
  if (browser) await browser.close();
  serve.kill('SIGINT');
  if (second) second.kill('SIGINT');
  if (replay) replay.kill('SIGINT');
}
const failed = results.filter((x) => !x).length;
console.log(`${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
