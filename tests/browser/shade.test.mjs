// Shading in the page, in headless Chromium against a live glyphcast-server on a generated
// LAMMPS block of touching atoms: with ambient occlusion on stills (the page's default) the
// crevices between atoms are darker than with plain shading (the mean brightness and the pixels
// that darken are measured), and the still equals glyphcast-render --ao of the same view state;
// the cell outline comes over the picture; the axes triad turns with the camera.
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
  // The cell outline: the box's edges come over the picture in the outline's grey-blue.
  await page.check('#outline');
  await nextStill();
  await page.waitForFunction(() => location.hash.includes('outline=1'), null, { timeout: 10000 }).catch(() => fail('the address does not name the outline'));
  const outlined = await page.evaluate(() => {
    const c = document.getElementById('view'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) n += Math.abs(d[i] - 217) <= 3 && Math.abs(d[i + 1] - 222) <= 3 && Math.abs(d[i + 2] - 230) <= 3 ? 1 : 0;
    return n;
  });
  if (outlined < 300) fail(`${outlined} pixels in the outline's colour with the cell outline on`);
  // The axes triad turns with the camera: x points right from the front, not after a quarter turn.
  const triad = async () => page.evaluate(() => window.glyphcast.triad());
  const first = await triad();
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + box.width * 0.6, box.y + box.height * 0.5);
  await page.mouse.down();
  for (let i = 1; i <= 6; i++) await page.mouse.move(box.x + box.width * 0.6 + i * 20, box.y + box.height * 0.5);
  await page.mouse.up();
  const turned = await triad();
  if (Math.abs(turned.x[0] - first.x[0]) < 0.05) fail(`the triad did not turn: ${JSON.stringify(first)} then ${JSON.stringify(turned)}`);
  const triadColours = await page.evaluate(() => {
    const c = document.getElementById('triad'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let red = 0, green = 0, blue = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] < 100) continue;
      red += d[i] > 200 && d[i + 1] < 120 ? 1 : 0;
      green += d[i + 1] > 180 && d[i] < 120 ? 1 : 0;
      blue += d[i + 2] > 200 && d[i] < 120 && d[i + 1] < 160 ? 1 : 0;
    }
    return { red, green, blue };
  });
  if (!(triadColours.red > 5 && triadColours.green > 5 && triadColours.blue > 5)) fail(`the triad's axes: ${JSON.stringify(triadColours)}`);
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`shade: outline ${outlined} pixels, triad ${JSON.stringify(triadColours)}; mean luma ${occluded.mean.toFixed(2)} with AO, ${plain.mean.toFixed(2)} plain; ${darker} of ${lit} lit pixels darker by > 8; against glyphcast-render --ao ${JSON.stringify(compared)}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
