// Colour in the page, in headless Chromium against a live glyphcast-server on a generated LAMMPS
// slab whose c_pe runs along x: choosing the column changes the picture and shows the legend with
// the column's name and the timestep's range; another map changes the picture and the legend's
// colours; a typed range reaches the legend; the server read the column once and nothing more.
// Usage: node colour.test.mjs SERVER_EXE OUTPUT_DIR
import { execFileSync } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fail, start, canvasHash, pngDiff, pngUrl, canvasUrl } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node colour.test.mjs SERVER_EXE [OUTPUT_DIR]');

const lines = [];
for (let i = 0; i < 16; i++)
  for (let j = 0; j < 16; j++)
    for (let l = 0; l < 2; l++) lines.push(`${lines.length + 1} ${1 + l} ${(1.1 * i).toFixed(3)} ${(1.1 * j).toFixed(3)} ${(1.1 * l).toFixed(3)} 0.5 ${(-3 + 0.2 * i).toFixed(2)}`);
const dump = `ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n${lines.length}\nITEM: BOX BOUNDS pp pp pp\n0 18\n0 18\n0 2\nITEM: ATOMS id type x y z radius c_pe\n${lines.join('\n')}\n`;

let dataFile = '';
const { url, page, close, work, browser } = await start(serverExe, outputDir, (w) => {
  const file = join(w, 'slab.lammpstrj');
  dataFile = file;
  writeFileSync(file, dump);
  return ['--data', `slab=${file}`, '--still-delay', '200'];
});
const colour = () => page.evaluate(() => window.glyphcast.colour());
const stills = () => page.evaluate(() => window.glyphcast.stillsReceived);
const nextStill = async () => page.waitForFunction((n) => window.glyphcast.stillsReceived > n, await stills(), { timeout: 30000 });
const cacheLoads = async () => {
  const u = new URL(url);
  const r = await fetch(`${u.origin}/api/stats`, { headers: { Authorization: `Bearer ${u.searchParams.get('token')}` } });
  return (await r.json()).cache.loads;
};
// The legend bar's colour at a fraction of its width.
const legendAt = (f) => page.evaluate((x) => {
  const c = document.getElementById('legend-bar');
  return Array.from(c.getContext('2d').getImageData(Math.min(c.width - 1, Math.floor(x * c.width)), 6, 1, 1).data.slice(0, 3));
}, f);
try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0, null, { timeout: 60000 });
  const typed = await canvasHash(page);
  if ((await colour()).legendVisible) fail('a legend for type colours');
  const options = await page.locator('#colour-by option').evaluateAll((os) => os.map((o) => o.value));
  if (JSON.stringify(options) !== JSON.stringify(['', 'id', 'c_pe'])) fail(`colour choices ${JSON.stringify(options)} (expected type, id and c_pe)`);
  const loadsBefore = await cacheLoads();

  await page.selectOption('#colour-by', 'c_pe');
  await page.waitForFunction(() => window.glyphcast.colour().shown?.column === 'c_pe', null, { timeout: 30000 });
  await nextStill();
  let c = await colour();
  if (!c.legendVisible) fail('no legend for c_pe');
  if (c.shown.map !== 'viridis' || c.shown.range[0] !== -3 || Math.abs(c.shown.range[1] - 0) > 1e-6)
    fail(`legend colouring ${JSON.stringify(c.shown)} (expected viridis over the timestep's [-3, 0])`);
  const legendText = await page.locator('#legend').innerText();
  if (!legendText.includes('c_pe') || !legendText.includes('-3') || !legendText.includes('-1.5')) fail(`legend says "${legendText}"`);
  const byColumn = await canvasHash(page);
  if (byColumn.h === typed.h) fail('colouring by c_pe did not change the picture');
  const viridisLeft = await legendAt(0);
  if (Math.abs(viridisLeft[0] - 68) > 6 || Math.abs(viridisLeft[2] - 85) > 8) fail(`legend starts ${viridisLeft}, viridis starts about 68,1,84`);

  await page.selectOption('#colour-map', 'coolwarm');
  await page.waitForFunction(() => window.glyphcast.colour().shown?.map === 'coolwarm', null, { timeout: 30000 });
  await nextStill();
  const coolwarm = await canvasHash(page);
  if (coolwarm.h === byColumn.h) fail('another map did not change the picture');
  const left = await legendAt(0), right = await legendAt(0.999);
  if (Math.abs(left[0] - 59) > 6 || Math.abs(left[2] - 192) > 6 || Math.abs(right[0] - 180) > 6 || Math.abs(right[2] - 38) > 6)
    fail(`coolwarm legend runs ${left} to ${right} (expected about 59,76,192 to 180,4,38)`);

  await page.uncheck('#colour-auto');
  await page.fill('#colour-lo', '-2');
  await page.fill('#colour-hi', '-1');
  await page.locator('#colour-hi').dispatchEvent('change');
  await page.waitForFunction(() => { const s = window.glyphcast.colour().shown; return s && s.range[0] === -2 && s.range[1] === -1; }, null, { timeout: 30000 });
  await nextStill();
  if ((await canvasHash(page)).h === coolwarm.h) fail('a typed range did not change the picture');
  const loads = (await cacheLoads()) - loadsBefore;
  if (loads !== 1) fail(`the server loaded ${loads} times for a column, a map and a range (expected 1: the column)`);
  // Save the picture: the download equals glyphcast-render's picture of the same view state.
  await page.screenshot({ path: join(outputDir, 'browser-colour.png') });
  const view = await page.evaluate(() => window.glyphcast.view());
  const [download] = await Promise.all([page.waitForEvent('download', { timeout: 60000 }), page.click('#save-still')]);
  const saved = join(work, 'saved.png');
  await download.saveAs(saved);
  if (!download.suggestedFilename().endsWith(`${view.width}x${view.height}.png`)) fail(`saved as ${download.suggestedFilename()}`);
  const reference = join(work, 'reference.png');
  execFileSync(join(dirname(serverExe), 'glyphcast-render'), ['--data', dataFile, '--camera', JSON.stringify(view.camera), '--size', `${view.width}x${view.height}`,
    '--colour-by', view.colourBy, '--colour-map', view.colourMap, '--colour-range', view.colourRange.join(','), ...(view.ambientOcclusion !== 'off' ? ['--ao'] : []), '--out', reference], { stdio: 'ignore' });
  const compared = await pngDiff(page, pngUrl(readFileSync(saved)), pngUrl(readFileSync(reference)));
  if (compared.size) fail(`saved picture ${compared.size} (glyphcast-render's)`);
  else if (compared.lit < compared.pixels / 20 || compared.differing > compared.pixels / 1000)
    fail(`saved picture: ${compared.differing} of ${compared.pixels} pixels differ from glyphcast-render's (${compared.lit} lit)`);
  // The address now names the view: another tab opened on it shows the same still.
  await page.waitForFunction(() => location.hash.includes('colour=c_pe') && location.hash.includes('range='), null, { timeout: 10000 });
  const link = page.url();
  if (link.includes('token')) fail(`the shared address holds the token: ${link}`);
  const shown = await canvasUrl(page);
  const other = await browser.newPage();
  await other.goto(link);
  // The link's settings go out with the session's first settings: its first still shows them.
  await other.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0 && window.glyphcast.lastFrame.still &&
    window.glyphcast.colour().shown?.map === 'coolwarm', null, { timeout: 60000 });
  const again = await pngDiff(other, await canvasUrl(other), shown);
  const reopened = again.size ? -1 : again.differing;
  if (reopened !== 0) fail(`the reopened link's still differs at ${reopened} pixels`);
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`colour: ${JSON.stringify((await colour()).shown)}, ${loads} load; saved picture against glyphcast-render: ${JSON.stringify(compared)}; screenshot ${join(outputDir, 'browser-colour.png')}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
