// The video stream in the page, in headless Chromium against a live glyphcast-server: the page
// offers H.264 when WebCodecs decodes it, the server streams it (a key frame, then deltas as
// the camera turns), and the picture the page decodes equals glyphcast-render's lossless image
// of the same view within the codec's error (PSNR); a page without WebCodecs gets JPEG.
// Usage: node video.test.mjs SERVER_EXE OUTPUT_DIR
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fail, start, pngDiff, pngUrl, canvasUrl } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node video.test.mjs SERVER_EXE [OUTPUT_DIR]');

const spec = 'synthetic:crack?n=20000';
// No still for a minute: the canvas keeps the last video picture.
const { url, browser, page, close, work } = await start(serverExe, outputDir, ['--data', `crack=${spec}`, '--still-delay', '60000']);

// Frames stop coming (the camera is still and no still is due).
const settled = async (p) => {
  let last = -1;
  for (let i = 0; i < 50; i++) {
    const n = await p.evaluate(() => window.glyphcast.framesReceived);
    if (n === last) return;
    last = n;
    await p.waitForTimeout(300);
  }
  fail('frames kept coming with the camera still');
};

try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.framesReceived > 0, null, { timeout: 60000 });
  if (!(await page.evaluate(() => window.glyphcast.videoSupported))) throw new Error("this Chromium's WebCodecs does not decode H.264 (VideoDecoder.isConfigSupported)");
  // Turn the camera: a drag across the canvas, several frames.
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(box.x + box.width / 2 + 8 * i, box.y + box.height / 2 + 2 * i);
    await page.waitForTimeout(60);
  }
  await page.mouse.up();
  await settled(page);
  const s = await page.evaluate(() => ({ video: window.glyphcast.videoFrames, keys: window.glyphcast.keyFrames, errors: window.glyphcast.videoErrors,
    codecs: window.glyphcast.codecs, last: window.glyphcast.lastFrame }));
  if (s.last.codec !== 'h264') fail(`the last frame is ${s.last.codec}, not h264: ${JSON.stringify(s)}`);
  if (s.video < 3) fail(`${s.video} video frames decoded for a turning camera`);
  if (s.keys !== 1) fail(`${s.keys} key frames for one stream (one expected: the first)`);
  if (s.errors) fail(`${s.errors} video frames did not decode`);
  if (s.codecs.jpeg) fail(`${s.codecs.jpeg} JPEG frames in a video stream`);

  const view = await page.evaluate(() => window.glyphcast.view());
  const shown = await canvasUrl(page);
  const reference = join(work, 'reference.png');
  execFileSync(join(dirname(serverExe), 'glyphcast-render'), ['--data', spec, '--camera', JSON.stringify(view.camera), '--size', `${view.width}x${view.height}`,
    '--out', reference], { stdio: 'ignore' });
  const e = await pngDiff(page, shown, pngUrl(readFileSync(reference)));
  // The server's own decode of this stream measures ~36 dB (tests/service/VideoTest.cpp > 30).
  if (e.size || !(e.psnr > 30)) fail(`the decoded video picture against glyphcast-render's lossless image: ${JSON.stringify(e)}`);
  if (!(e.lit > e.pixels / 20)) fail(`the picture shows almost nothing (${e.lit} of ${e.pixels} lit): a test that proves nothing`);
  console.log(`video picture against the lossless image: ${e.psnr.toFixed(1)} dB over ${e.pixels} pixels; ${s.video} frames, ${s.keys} key`);
  await page.screenshot({ path: join(outputDir, 'browser-video.png') });

  // A page without WebCodecs: JPEG, and nothing broken.
  const old = await browser.newPage();
  old.on('pageerror', (err) => fail(`page error without WebCodecs: ${err.message}`));
  await old.addInitScript(() => {
    delete window.VideoDecoder;
    delete window.EncodedVideoChunk;
  });
  await old.goto(url);
  await old.waitForFunction(() => window.glyphcast && window.glyphcast.framesReceived > 0, null, { timeout: 60000 });
  const b = await old.locator('#view').boundingBox();
  await old.mouse.move(b.x + b.width / 2, b.y + b.height / 2);
  await old.mouse.down();
  for (let i = 1; i <= 5; i++) {
    await old.mouse.move(b.x + b.width / 2 - 8 * i, b.y + b.height / 2);
    await old.waitForTimeout(60);
  }
  await old.mouse.up();
  await settled(old);
  const o = await old.evaluate(() => ({ supported: window.glyphcast.videoSupported, codecs: window.glyphcast.codecs }));
  if (o.supported) fail('a page without VideoDecoder thinks it decodes video');
  if (o.codecs.h264) fail(`${o.codecs.h264} video frames sent to a page that cannot decode them`);
  if (!(o.codecs.jpeg >= 2)) fail(`a page without WebCodecs got ${JSON.stringify(o.codecs)}, not JPEG`);
  await old.close();
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
