// Bookmarks in the page, in headless Chromium against a live glyphcast-server on a synthetic
// crystal: two views saved by name are listed, and still listed after a reload (the server keeps
// them); clicking one shows its view again (the same camera, the same still, pixel for pixel);
// a movie through the bookmarks renders; deleting one leaves the other.
// Usage: node bookmarks.test.mjs SERVER_EXE OUTPUT_DIR
import { fail, start, pngDiff, canvasUrl } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node bookmarks.test.mjs SERVER_EXE [OUTPUT_DIR]');

const { url, page, close } = await start(serverExe, outputDir, ['--data', 'crystal=synthetic:fcc?n=4000', '--still-delay', '200']);
const names = () => page.evaluate(() => window.glyphcast.bookmarks().map((b) => b.name));
const still = async () => {
  const n = await page.evaluate(() => window.glyphcast.stillsReceived);
  await page.waitForFunction((k) => window.glyphcast.stillsReceived > k && window.glyphcast.lastFrame.still, n, { timeout: 30000 });
};
const loaded = () => page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0 && window.glyphcast.lastFrame.still, null, { timeout: 60000 });
try {
  await page.goto(url);
  await loaded();
  await page.click('#bookmarks summary');
  await page.fill('#bm-name', 'whole');
  await page.click('#bm-add');
  await page.waitForFunction(() => window.glyphcast.bookmarks().length === 1, null, { timeout: 10000 });
  const saved = { camera: await page.evaluate(() => window.glyphcast.view().camera), picture: await canvasUrl(page) };
  // Another view: dragged round, saved as "turned".
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + box.width * 0.7, box.y + box.height * 0.5);
  await page.mouse.down();
  for (let i = 1; i <= 8; i++) await page.mouse.move(box.x + box.width * 0.7 + i * 12, box.y + box.height * 0.5);
  await page.mouse.up();
  await still();
  await page.fill('#bm-name', 'turned');
  await page.click('#bm-add');
  await page.waitForFunction(() => window.glyphcast.bookmarks().length === 2, null, { timeout: 10000 });

  await page.reload();
  await loaded();
  await page.waitForFunction(() => window.glyphcast.bookmarks().length === 2, null, { timeout: 10000 }).catch(() => {});
  if (JSON.stringify(await names()) !== JSON.stringify(['whole', 'turned'])) fail(`after a reload the bookmarks are ${JSON.stringify(await names())}`);
  await page.click('#bookmarks summary');
  await page.click('#bm-list button.go[data-name="turned"]');
  await still();
  await page.click('#bm-list button.go[data-name="whole"]');
  await page.waitForFunction((c) => JSON.stringify(window.glyphcast.view().camera) === c, JSON.stringify(saved.camera), { timeout: 10000 })
    .catch(async () => fail(`the bookmark did not bring its camera back: ${JSON.stringify(await page.evaluate(() => window.glyphcast.view().camera))}, saved ${JSON.stringify(saved.camera)}; bookmarks ${JSON.stringify(await page.evaluate(() => window.glyphcast.bookmarks()))}`));
  let again = null;
  for (let i = 0; i < 20; i++) {
    await still();
    again = await pngDiff(page, await canvasUrl(page), saved.picture);
    if (!again.size && again.differing === 0) break;
  }
  if (again.size || again.differing !== 0) fail(`the bookmark's still against the one saved: ${JSON.stringify(again)}`);

  // A movie through the two bookmarks: 1 s at 12 fps is 13 frames (both ends).
  await page.click('#movie summary');
  await page.selectOption('#movie-path', 'bookmarks');
  await page.fill('#movie-seconds', '1');
  await page.selectOption('#movie-fps', '12');
  await page.click('#movie-start');
  await page.waitForFunction(() => ['done', 'failed', 'cancelled'].includes(window.glyphcast.movie()?.state) ||
    document.getElementById('movie-status').textContent.includes('without MP4'), null, { timeout: 120000 })
    .catch(async () => fail(`the movie did not end: ${await page.textContent('#movie-status')} ${JSON.stringify(await page.evaluate(() => window.glyphcast.movie()))}`));
  const job = await page.evaluate(() => window.glyphcast.movie());
  const noMp4 = (await page.textContent('#movie-status')).includes('without MP4');  // a build without libavcodec
  if (!noMp4 && (job?.state !== 'done' || job.frames !== 13)) fail(`the movie through the bookmarks: ${JSON.stringify(job)}`);

  await page.click('#bm-list button[aria-label="delete turned"]');
  await page.waitForFunction(() => window.glyphcast.bookmarks().length === 1, null, { timeout: 10000 }).catch(() => fail(`after deleting: ${JSON.stringify(names())}`));
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`bookmarks: ${JSON.stringify(await names())} left; shown again: ${JSON.stringify(again)}; movie through them ${noMp4 ? 'not made (no MP4 in this build)' : `${job.frames} frames`}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
