// Shading in the page, in headless Chromium against a live glyphcast-server on a generated
// LAMMPS block of touching atoms: with ambient occlusion on stills (the page's default) the
// crevices between atoms are darker than with plain shading (the mean brightness and the pixels
// that darken are measured), and the still equals glyphcast-render --ao of the same view state.
// Usage: node shade.test.mjs SERVER_EXE OUTPUT_DIR
import { execFileSync } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fail, start, pngDiff, pngUrl, canvasUrl } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node shade.test.mjs SERVER_EXE [OUTPUT_DIR]');

// 10 x 10 x 10 atoms of radius 0.55, 1.1 apart: neighbours touch.
const lines = [];
for (let i = 0; i < 10; i++)
  for (let j = 0; j < 10; j++)
    for (let l = 0; l < 10; l++) lines.push(`${lines.length + 1} 1 ${(1.1 * i).toFixed(3)} ${(1.1 * j).toFixed(3)} ${(1.1 * l).toFixed(3)} 0.55`);
const dump = `ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n${lines.length}\nITEM: BOX BOUNDS pp pp pp\n0 11\n0 11\n0 11\nITEM: ATOMS id type x y z radius\n${lines.join('\n')}\n`;

let dataFile = '';
const { url, page, close, work } = await start(serverExe, outputDir, (w) => {
  dataFile = join(w, 'block.lammpstrj');
  writeFileSync(dataFile, dump);
  return ['--data', `block=${dataFile}`, '--still-delay', '200'];
});
// The canvas's mean luma and its pixels' lumas.
const lumas = () => page.evaluate(() => {
  const c = document.getElementById('view'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  const l = new Float32Array(d.length / 4);
  let sum = 0;
  for (let i = 0; i < l.length; i++) sum += (l[i] = 0.299 * d[4 * i] + 0.587 * d[4 * i + 1] + 0.114 * d[4 * i + 2]);
  return { mean: sum / l.length, l: Array.from(l) };
});
const nextStill = async () => {
  const n = await page.evaluate(() => window.glyphcast.stillsReceived);
  await page.waitForFunction((k) => window.glyphcast.stillsReceived > k && window.glyphcast.lastFrame.still, n, { timeout: 30000 });
};
try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0 && window.glyphcast.lastFrame.still, null, { timeout: 60000 });
  const view = await page.evaluate(() => window.glyphcast.view());
  if (view.ambientOcclusion !== 'stills') fail(`the page's default shading is ${view.ambientOcclusion}, not AO on stills`);
  const occluded = await lumas();
  const shown = await canvasUrl(page);
  const reference = join(work, 'reference.png');
  execFileSync(join(dirname(serverExe), 'glyphcast-render'), ['--data', dataFile, '--camera', JSON.stringify(view.camera), '--size', `${view.width}x${view.height}`,
    '--ao', '--out', reference], { stdio: 'ignore' });
  const compared = await pngDiff(page, shown, pngUrl(readFileSync(reference)));
  if (compared.size || compared.differing > compared.pixels / 1000) fail(`the AO still against glyphcast-render --ao: ${JSON.stringify(compared)}`);
  await page.screenshot({ path: join(outputDir, 'browser-shade.png') });

  await page.selectOption('#ao', 'off');
  await nextStill();
  await page.waitForFunction(() => location.hash.includes('ao=off'), null, { timeout: 10000 }).catch(() => fail(`the address does not name the shading: ${page.url()}`));
  let plain = await lumas();
  for (let i = 0; i < 20 && plain.mean <= occluded.mean * 1.01; i++) {
    await nextStill();
    plain = await lumas();
  }
  let darker = 0, lit = 0;
  for (let i = 0; i < plain.l.length; i++) {
    if (plain.l[i] > 40) lit += 1;
    if (occluded.l[i] < plain.l[i] - 8) darker += 1;
  }
  if (!(occluded.mean < plain.mean * 0.97)) fail(`mean luma ${occluded.mean.toFixed(2)} with AO, ${plain.mean.toFixed(2)} plain: AO does not darken`);
  if (darker < lit / 10) fail(`${darker} of ${lit} lit pixels darker by more than 8 with AO`);
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`shade: mean luma ${occluded.mean.toFixed(2)} with AO, ${plain.mean.toFixed(2)} plain; ${darker} of ${lit} lit pixels darker by > 8; against glyphcast-render --ao ${JSON.stringify(compared)}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
