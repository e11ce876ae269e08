// Picking in the page, in headless Chromium against a live glyphcast-server on a generated
// LAMMPS file whose ids are out of order: a click reports the id the file gives the atom there
// (found by the position the pick reports), a second click the distance between the two as the
// file has it, the picked atoms are highlighted (the canvas changes), and clear drops them. Then
// the type list: hiding the top layer's type leaves none of its colour and shows the layer below.
// Usage: node pick.test.mjs SERVER_EXE OUTPUT_DIR
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fail, start, canvasHash } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node pick.test.mjs SERVER_EXE [OUTPUT_DIR]');

// A 12 x 12 x 2 slab of atoms, radius 0.5, 1.1 apart; ids a permutation (37 k mod 288, + 1).
const atoms = [];
for (let i = 0; i < 12; i++)
  for (let j = 0; j < 12; j++)
    for (let l = 0; l < 2; l++) atoms.push({ id: ((atoms.length * 37) % 288) + 1, type: 1 + l, x: 1.1 * i, y: 1.1 * j, z: 1.1 * l });
const dump = `ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n${atoms.length}\nITEM: BOX BOUNDS pp pp pp\n0 13\n0 13\n0 2\n` +
  `ITEM: ATOMS id type x y z radius c_pe\n${atoms.map((a) => `${a.id} ${a.type} ${a.x.toFixed(3)} ${a.y.toFixed(3)} ${a.z.toFixed(3)} 0.5 ${(-a.id / 100).toFixed(2)}`).join('\n')}\n`;

// The file's atom nearest a reported position, and how far it is.
function fileAtom(position) {
  let best = null, bestD = Infinity;
  for (const a of atoms) {
    const d = Math.hypot(a.x - position[0], a.y - position[1], a.z - position[2]);
    if (d < bestD) [best, bestD] = [a, d];
  }
  return { atom: best, d: bestD };
}

const { url, page, close } = await start(serverExe, outputDir, (work) => {
  const file = join(work, 'slab.lammpstrj');
  writeFileSync(file, dump);
  return ['--data', `slab=${file}`, '--still-delay', '200'];
});
const picks = () => page.evaluate(() => window.glyphcast.picks());
try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0, null, { timeout: 60000 });
  const before = await canvasHash(page);
  const box = await page.locator('#view').boundingBox();
  const clickAt = async (fx, fy) => page.mouse.click(box.x + fx * box.width, box.y + fy * box.height);

  await clickAt(0.5, 0.5);
  await page.waitForFunction(() => window.glyphcast.picks().picks.length === 1, null, { timeout: 30000 });
  let p = await picks();
  const a = p.picks[0];
  const fa = fileAtom(a.position);
  if (fa.d > 1e-3) fail(`the pick's position ${a.position} is ${fa.d} from the nearest atom of the file`);
  if (a.idKind !== 'id' || a.id !== fa.atom.id) fail(`picked id ${a.id} (${a.idKind}); the file's atom there has id ${fa.atom.id}`);
  if (!(await page.isVisible('#pick'))) fail('the pick panel is not shown');
  const panel = await page.locator('#pick [data-field="id"]').first().textContent();
  if (!panel.includes(String(fa.atom.id))) fail(`the panel says "${panel}" (expected id ${fa.atom.id})`);

  // The highlight: a frame with the picked atom tinted and ringed arrives (a still of the state
  // before may come first).
  const until = async (test, what) => {
    for (const end = Date.now() + 30000; Date.now() < end; await page.waitForTimeout(100)) if (await test()) return true;
    fail(what);
    return false;
  };
  await until(async () => (await canvasHash(page)).h !== before.h, 'the highlight did not change the picture');

  // A second atom: the distance between the two, as the file has it.
  await clickAt(0.62, 0.45);
  await page.waitForFunction(() => window.glyphcast.picks().picks.length === 2, null, { timeout: 30000 });
  p = await picks();
  const fb = fileAtom(p.picks[1].position);
  if (p.picks[1].id !== fb.atom.id) fail(`second pick: id ${p.picks[1].id}, the file's atom there has ${fb.atom.id}`);
  const want = Math.hypot(fa.atom.x - fb.atom.x, fa.atom.y - fb.atom.y, fa.atom.z - fb.atom.z);
  if (fa.atom.id === fb.atom.id || Math.abs(p.distance - want) > 1e-3) fail(`distance ${p.distance} between ids ${fa.atom.id} and ${fb.atom.id}, the file's is ${want}`);
  await page.waitForFunction((h) => window.glyphcast.stillsReceived > h, await page.evaluate(() => window.glyphcast.stillsReceived), { timeout: 30000 });
  await page.screenshot({ path: join(outputDir, 'browser-pick.png') });

  // A drag is not a pick; a click on the background is a miss; clear drops the picks.
  await page.mouse.move(box.x + 100, box.y + 100);
  await page.mouse.down();
  for (let i = 1; i <= 6; i++) await page.mouse.move(box.x + 100 + i * 10, box.y + 100);
  await page.mouse.up();
  await page.waitForTimeout(300);
  if ((await picks()).picks.length !== 2 || (await picks()).picks[1].id !== fb.atom.id) fail('a drag changed the picks');
  await page.click('#pick-clear');
  if ((await picks()).picks.length !== 0) fail('clear left picks');
  await clickAt(0.5, 0.985); // below the slab, clear of the panels
  await page.waitForFunction(() => window.glyphcast.picks().lastHit === false, null, { timeout: 30000 });
  // Hide type 2 (the upper layer, orange): none of its colour is left; type 1 (blue) shows more.
  const colours = () => page.evaluate(() => {
    const c = document.getElementById('view'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let orange = 0, blue = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i] > 150 && d[i + 1] > 70 && d[i + 1] < 170 && d[i + 2] < 90) orange += 1;
      if (d[i + 2] > 110 && d[i] < 110) blue += 1;
    }
    return { orange, blue };
  });
  const both = await colours();
  const typeNames = await page.locator('#type-list input[type="checkbox"]').evaluateAll((bs) => bs.map((b) => b.dataset.type));
  if (JSON.stringify(typeNames) !== JSON.stringify(['type 1', 'type 2'])) fail(`type list ${JSON.stringify(typeNames)}`);
  await page.uncheck('#type-list input[type="checkbox"][data-type="type 2"]');
  await until(async () => (await colours()).orange < both.orange / 100, 'hiding type 2 left its colour');
  await page.waitForFunction(() => window.glyphcast.lastFrame.still, null, { timeout: 30000 });
  const lower = await colours();
  if (both.orange < 1000 || lower.orange > both.orange / 100 || lower.blue < both.blue * 1.5)
    fail(`with type 2 hidden: ${JSON.stringify(lower)} against ${JSON.stringify(both)} (orange gone, blue more)`);
  await page.waitForFunction(() => decodeURIComponent(new URLSearchParams(location.hash.slice(1)).get('hide') || '') === 'type 2', null, { timeout: 5000 })
    .catch(() => fail(`the address does not name the hidden type: ${page.url()}`));
  await page.check('#type-list input[type="checkbox"][data-type="type 2"]');
  // Type 2 recoloured green through its picker: the orange goes, green comes; then every radius
  // at half: the spheres cover less of the picture.
  await until(async () => (await colours()).orange > both.orange / 2, 'type 2 did not come back');
  await page.locator('#type-list input[type="color"][data-type="type 2"]').evaluate((e) => { e.value = '#20e040'; e.dispatchEvent(new Event('input', { bubbles: true })); });
  const green = () => page.evaluate(() => {
    const c = document.getElementById('view'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) n += d[i + 1] > 120 && d[i] < 100 && d[i + 2] < 100 ? 1 : 0;
    return n;
  });
  await until(async () => (await green()) > both.orange / 2 && (await colours()).orange < both.orange / 100, 'the picked colour did not reach the picture');
  const covered = async () => (await canvasHash(page)).lit;
  const full = await covered();
  await page.locator('#radius-scale').evaluate((e) => { e.value = String(Math.round(100 * Math.log10(0.5))); e.dispatchEvent(new Event('input', { bubbles: true })); });
  await until(async () => (await covered()) < full * 0.6, 'half the radius did not shrink the spheres');
  const look = await page.evaluate(() => window.glyphcast.view().look);
  if (look?.radiusScale !== 0.5 || look.styles?.[0]?.colour !== '#20e040') fail(`the page's look ${JSON.stringify(look)}`);
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`type 2 hidden: ${JSON.stringify(lower)} against ${JSON.stringify(both)}; picked ids ${fa.atom.id} and ${fb.atom.id}, distance ${p.distance.toFixed(4)}, round trip ${p.lastMs?.toFixed(0)} ms; screenshot ${join(outputDir, 'browser-pick.png')}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
