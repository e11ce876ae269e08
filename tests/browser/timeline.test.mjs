// The page's timeline in headless Chromium against a live glyphcast-server on a generated
// LAMMPS trajectory the test keeps writing: the slider and play change the picture and the
// step shown, and "follow latest" shows a timestep appended to the file while it is served.
// Usage: node timeline.test.mjs SERVER_EXE OUTPUT_DIR
import { appendFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fail, start, canvasHash } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node timeline.test.mjs SERVER_EXE [OUTPUT_DIR]');

// A slab of atoms that slides +1.5 in x and tilts a little every timestep (step numbers 0, 50, ...).
function timestep(k) {
  const n = 24, lines = [];
  for (let i = 0; i < n; i++)
    for (let j = 0; j < n; j++)
      for (let l = 0; l < 4; l++) lines.push(`${lines.length + 1} ${1 + (l % 2)} ${(i + 1.5 * k).toFixed(3)} ${(j + 0.2 * k * l).toFixed(3)} ${l}`);
  return `ITEM: TIMESTEP\n${50 * k}\nITEM: NUMBER OF ATOMS\n${lines.length}\nITEM: BOX BOUNDS pp pp pp\n0 40\n0 40\n-2 6\nITEM: ATOMS id type x y z\n${lines.join('\n')}\n`;
}

let dump = '';
const { url, page, close } = await start(serverExe, outputDir, (work) => {
  dump = join(work, 'run.lammpstrj');
  writeFileSync(dump, timestep(0) + timestep(1) + timestep(2));
  return ['--data', `run=${dump}`, '--still-delay', '200', '--poll-ms', '100'];
});
const timeline = () => page.evaluate(() => window.glyphcast.timeline());
try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0, null, { timeout: 60000 });
  let t = await timeline();
  if (t.count !== 3 || !t.label.startsWith('step 0 ')) fail(`timeline before: ${JSON.stringify(t)} (expected 3 timesteps, "step 0")`);
  if (!(await page.isVisible('#tl-follow'))) fail('a file that can grow offers "follow latest"');
  const first = await canvasHash(page);

  // The slider to the last timestep: its frame comes, the label says its step.
  await page.locator('#tl-slider').fill('2');
  await page.waitForFunction(() => window.glyphcast.timeline().shown === 2, null, { timeout: 30000 });
  t = await timeline();
  if (!t.label.startsWith('step 100 ')) fail(`the label after the slider: "${t.label}" (expected "step 100 (3/3)")`);
  const last = await canvasHash(page);
  if (last.h === first.h) fail('the picture did not change with the timestep');

  // Play: the steps shown go round (loop), then pause holds one.
  const seen = new Set();
  await page.click('#tl-play');
  const until = Date.now() + 30000;
  while (seen.size < 3 && Date.now() < until) {
    seen.add((await timeline()).shown);
    await page.waitForTimeout(20);
  }
  if (seen.size < 3) fail(`playing showed timesteps ${[...seen]} (expected all 3)`);
  await page.click('#tl-play');
  t = await timeline();
  if (t.playing) fail('pause did not stop playback');

  // Follow latest, then the simulation writes another timestep: the page shows it.
  await page.check('#tl-follow');
  appendFileSync(dump, timestep(3));
  await page.waitForFunction(() => { const s = window.glyphcast.timeline(); return s.count === 4 && s.shown === 3; }, null, { timeout: 30000 });
  t = await timeline();
  if (!t.label.startsWith('step 150 (4/4)')) fail(`after the append: "${t.label}" (expected "step 150 (4/4)")`);
  const appended = await canvasHash(page);
  if (appended.h === last.h) fail('the appended timestep did not change the picture');
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  await page.screenshot({ path: join(outputDir, 'browser-timeline.png') });
  console.log(`timeline: ${JSON.stringify(t)}; screenshot ${join(outputDir, 'browser-timeline.png')}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
