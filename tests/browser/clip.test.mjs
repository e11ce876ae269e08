// Clipping in the page, in headless Chromium against a live glyphcast-server on a generated
// LAMMPS slab of atoms: a slab along x on the page's sliders hides every atom outside it (the
// canvas equals glyphcast-render's picture of the same view state with the same clip, and holds
// far fewer lit pixels), a plane placed from the view and cut open changes the picture again, and
// the address names the clip: another tab opened on it shows the same still.
// Usage: node clip.test.mjs SERVER_EXE OUTPUT_DIR
import { execFileSync } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fail, start, canvasHash, pngDiff, pngUrl, canvasUrl } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node clip.test.mjs SERVER_EXE [OUTPUT_DIR]');

// 20 x 12 x 3 atoms, 1.1 apart, radius 0.6 (neighbours overlap, so a cut shows caps).
const lines = [];
for (let i = 0; i < 20; i++)
  for (let j = 0; j < 12; j++)
    for (let l = 0; l < 3; l++) lines.push(`${lines.length + 1} ${1 + (l % 2)} ${(1.1 * i).toFixed(3)} ${(1.1 * j).toFixed(3)} ${(1.1 * l).toFixed(3)} 0.6`);
const dump = `ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n${lines.length}\nITEM: BOX BOUNDS pp pp pp\n0 22\n0 13.2\n0 3.3\nITEM: ATOMS id type x y z radius\n${lines.join('\n')}\n`;

let dataFile = '';
const { url, page, close, work, browser } = await start(serverExe, outputDir, (w) => {
  dataFile = join(w, 'slab.lammpstrj');
  writeFileSync(dataFile, dump);
  return ['--data', `slab=${dataFile}`, '--still-delay', '200'];
});
const stills = () => page.evaluate(() => window.glyphcast.stillsReceived);
// A still that came after `what` was asked for (stills of the state before may be in flight).
const settledStill = async (changed) => {
  for (const end = Date.now() + 30000; Date.now() < end; await page.waitForTimeout(100)) {
    const n = await stills();
    await page.waitForFunction((k) => window.glyphcast.stillsReceived > k && window.glyphcast.lastFrame.still, n, { timeout: 30000 });
    if (await changed()) return;
  }
  fail('no still with the change arrived');
};
const slide = (id, value) => page.locator(id).evaluate((e, v) => { e.value = String(v); e.dispatchEvent(new Event('input', { bubbles: true })); }, value);
try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0 && window.glyphcast.lastFrame.still, null, { timeout: 60000 });
  const whole = await canvasHash(page);

  // A slab over the first 30% of x: the atoms beyond it are gone.
  await page.click('#clip summary');
  await page.check('#clip-slab');
  await slide('#clip-lo', 0);
  await slide('#clip-hi', 300);
  await page.waitForFunction(() => window.glyphcast.clip()?.slab?.range[1] < 7, null, { timeout: 5000 });
  await settledStill(async () => (await canvasHash(page)).lit < whole.lit * 0.6);
  const slabbed = await canvasHash(page);
  const view = await page.evaluate(() => window.glyphcast.view());
  if (view.clip.slab.axis !== 'x' || !(view.clip.slab.range[0] <= 0) || view.clip.cap) fail(`the page's clip ${JSON.stringify(view.clip)}`);
  const reference = join(work, 'reference.png');
  execFileSync(join(dirname(serverExe), 'glyphcast-render'), ['--data', dataFile, '--camera', JSON.stringify(view.camera), '--size', `${view.width}x${view.height}`,
    '--clip', JSON.stringify(view.clip), ...(view.ambientOcclusion !== 'off' ? ['--ao'] : []), '--out', reference], { stdio: 'ignore' });
  const compared = await pngDiff(page, await canvasUrl(page), pngUrl(readFileSync(reference)));
  if (compared.size) fail(`the canvas is ${compared.size} (glyphcast-render's)`);
  else if (compared.differing > compared.pixels / 1000) fail(`with the slab, ${compared.differing} of ${compared.pixels} pixels differ from glyphcast-render's`);
  // The atoms kept are 6 of 20 columns: the picture keeps about that share of its lit pixels.
  if (!(slabbed.lit < whole.lit * 0.5 && slabbed.lit > whole.lit * 0.15)) fail(`lit pixels ${slabbed.lit} with the slab, ${whole.lit} without`);

  // A plane from the view, cut open: the front half of what the slab keeps goes, caps show.
  await page.selectOption('#clip-mode', 'cap');
  await page.click('#clip-place');
  await settledStill(async () => (await page.evaluate(() => window.glyphcast.clip()?.plane !== undefined)) && (await canvasHash(page)).h !== slabbed.h);
  await page.screenshot({ path: join(outputDir, 'browser-clip.png') });
  await page.waitForFunction(() => location.hash.includes('slab=x') && location.hash.includes('plane=') && location.hash.includes('cap=1'), null, { timeout: 10000 })
    .catch(() => fail(`the address does not name the clip: ${page.url()}`));
  const shown = await canvasUrl(page);
  const other = await browser.newPage();
  await other.goto(page.url());
  await other.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0 && window.glyphcast.lastFrame.still, null, { timeout: 60000 });
  const again = await pngDiff(other, await canvasUrl(other), shown);
  if (again.size || again.differing !== 0) fail(`the reopened link's still: ${JSON.stringify(again)}`);
  const clipBack = await other.evaluate(() => window.glyphcast.clip());
  if (JSON.stringify(clipBack) !== JSON.stringify(await page.evaluate(() => window.glyphcast.clip()))) fail(`the reopened clip ${JSON.stringify(clipBack)}`);
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`clip: lit pixels ${whole.lit} whole, ${slabbed.lit} with the slab; against glyphcast-render ${JSON.stringify(compared)}; reopened ${JSON.stringify(again)}; screenshot ${join(outputDir, 'browser-clip.png')}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
