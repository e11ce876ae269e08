// The page in headless Chromium against a live glyphcast-server: opens the URL with the
// token, waits for frames, drags the view, and checks that new frames arrive and the canvas
// changes, and that the picture's indicator says "approximate" while dragging (naming the
// codec, and the resolution at the fast preset) and "exact" on the still. Saves a screenshot. Usage: node page.test.mjs SERVER_EXE OUTPUT_DIR
import { join } from 'node:path';
import { fail, start, canvasHash as hashOf } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node page.test.mjs SERVER_EXE [OUTPUT_DIR]');
// The GL path: what the overlay's statistics say while dragging is its culling (the CPU renderer,
// which auto picks on llvmpipe, culls nothing; the other page tests run on it).
const { url, page, close } = await start(serverExe, outputDir, ['--data', 'crack=synthetic:crack?n=30000', '--still-delay', '200', '--renderer', 'gl']);
try {
  await page.goto(url);
  if (page.url().includes('token=')) fail(`the token stayed in the address bar: ${page.url()}`);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0, null, { timeout: 60000 });
  const canvasHash = () => hashOf(page);
  const before = await canvasHash();
  if (before.lit < 1000) fail(`the first frame shows almost nothing (${before.lit} lit pixels)`);
  // The picture's indicator: the still is the reference's picture ("exact"); every text it
  // shows from here on is recorded.
  const fidelity = () => page.evaluate(() => document.getElementById('fidelity').textContent);
  if ((await fidelity()) !== 'exact') fail(`the first still's indicator says "${await fidelity()}", not "exact"`);
  await page.evaluate(() => {
    window.fidelityTexts = [];
    new MutationObserver(() => window.fidelityTexts.push(document.getElementById('fidelity').textContent))
      .observe(document.getElementById('fidelity'), { childList: true, characterData: true, subtree: true });
  });
  const framesBefore = await page.evaluate(() => window.glyphcast.framesReceived);
  const statsBefore = await page.evaluate(() => window.glyphcast.serverStats.length);
  // Drag across the canvas: orbit.
  const drag = async () => {
    const stills = await page.evaluate(() => window.glyphcast.stillsReceived);
    await page.mouse.move(320, 240);
    await page.mouse.down();
    for (let i = 1; i <= 10; i++) await page.mouse.move(320 + i * 15, 240 + i * 3);
    await page.mouse.up();
    await page.waitForFunction((n) => window.glyphcast.stillsReceived > n, stills, { timeout: 60000 });
  };
  await drag();
  await page.waitForFunction((n) => window.glyphcast.framesReceived > n + 1, framesBefore, { timeout: 60000 });
  // While dragging the indicator named the stream's codec; the still that followed cleared it.
  const texts = await page.evaluate(() => window.fidelityTexts);
  if (!texts.some((t) => /^approximate: .*(JPEG|H\.264)/.test(t))) fail(`the indicator never said the drag's frames were approximate: ${JSON.stringify(texts)}`);
  if ((await fidelity()) !== 'exact') fail(`after the still the indicator says "${await fidelity()}": ${JSON.stringify(texts)}`);
  const after = await canvasHash();
  if (after.h === before.h) fail('the canvas did not change after the drag');
  // What the overlay shows for the frames of the drag: culling holds while the camera moves.
  // Measured on this page and set: the paper's culling (no hole fill, no pixel test) showed
  // 85-99.6% of cells while dragging, the default 45-54%; a still frame 45.5%.
  const during = await page.evaluate((n) => window.glyphcast.serverStats.slice(n), statsBefore);
  if (during.length < 2) fail(`only ${during.length} stats messages for the drag's frames`);
  // Under load the server coalesces camera updates into bigger steps (a frame can then show
  // more): the median must stay under 60%, and no frame may show (nearly) every cell, as every
  // moving frame did before the hole fill.
  const cells = during.map((s) => s.cellsVisiblePercent);
  const sorted = [...cells].sort((a, b) => a - b);
  const median = sorted[Math.floor(sorted.length / 2)];
  const shown = `${cells.map((c) => c.toFixed(1)).join(', ')}%`;
  if (median >= 60) fail(`cells visible while dragging: ${shown} (expected a median under 60%)`);
  if (Math.max(...cells) >= 95) fail(`cells visible while dragging: ${shown} (expected every frame under 95%)`);
  console.log(`cells visible while dragging: ${cells.map((c) => c.toFixed(1)).join(', ')}%`);
  // The culling choices sit in the collapsed "advanced" section with the statistics, and any of
  // them draws the same picture: the still without culling equals the culled one.
  if (await page.isVisible('#culling')) fail('the culling choice is not tucked away in "advanced"');
  await page.click('#advanced summary');
  if (!(await page.isVisible('#culling')) || !(await page.isVisible('#cell-test'))) fail('"advanced" does not show the culling choices');
  const pixels = () => page.evaluate(() => { const c = document.getElementById('view'); window.glyphcastBefore = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; });
  await pixels();
  await page.selectOption('#culling', 'none');
  await page.waitForFunction((n) => window.glyphcast.stillsReceived > n, await page.evaluate(() => window.glyphcast.stillsReceived), { timeout: 60000 });
  // Equal-depth ties may pick another sphere of the same colour at a few pixels; nothing else.
  const differing = await page.evaluate(() => {
    const c = document.getElementById('view'), now = c.getContext('2d').getImageData(0, 0, c.width, c.height).data, was = window.glyphcastBefore;
    let n = 0;
    for (let i = 0; i < now.length; i += 4) n += Math.max(Math.abs(now[i] - was[i]), Math.abs(now[i + 1] - was[i + 1]), Math.abs(now[i + 2] - was[i + 2])) > 2 ? 1 : 0;
    return n;
  });
  if (differing > 300) fail(`the still without culling differs from the culled one at ${differing} pixels`);
  // The fast preset renders at half the resolution while moving: the indicator says so, and
  // the still is full size and exact again.
  await page.selectOption('#quality', '60,0.5');
  await page.evaluate(() => { window.fidelityTexts = []; });
  await drag();
  const fast = await page.evaluate(() => window.fidelityTexts);
  if (!fast.some((t) => /^approximate: \d+×\d+, scaled up/.test(t))) fail(`the indicator never named the reduced resolution: ${JSON.stringify(fast)}`);
  if ((await fidelity()) !== 'exact') fail(`after the fast drag's still the indicator says "${await fidelity()}"`);
  const state = await page.evaluate(() => ({ ...window.glyphcast, lastFrame: window.glyphcast.lastFrame }));
  if (state.errors.length) fail(`server errors: ${JSON.stringify(state.errors)}`);
  await page.screenshot({ path: join(outputDir, 'browser-page.png') });
  console.log(`frames ${state.framesReceived}, stills ${state.stillsReceived}, last ${state.lastFrame.width}x${state.lastFrame.height} ${state.lastFrame.codec}; screenshot ${join(outputDir, 'browser-page.png')}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
