// A movie from the page, in headless Chromium against a live glyphcast-server on a synthetic
// crystal: the movie panel starts a job (a whole orbit of the view, 1 s at 12 fps), its progress
// bar runs, and once it is done the MP4 it links to decodes, with the browser's own H.264
// decoder (WebCodecs, fed by a small MP4 reader below), to the job's frame count, at its size.
// Usage: node movie.test.mjs SERVER_EXE OUTPUT_DIR
import { join } from 'node:path';
import { fail, start } from './harness.mjs';

const [serverExe, outputDir = '.'] = process.argv.slice(2);
if (!serverExe) throw new Error('usage: node movie.test.mjs SERVER_EXE [OUTPUT_DIR]');

const { url, page, close } = await start(serverExe, outputDir, ['--data', 'crystal=synthetic:fcc?n=4000', '--still-delay', '200']);

// In the page: the MP4 at `href` demuxed (moov > trak > mdia > minf > stbl: the avcC, sample
// sizes, chunk offsets and samples per chunk, sync samples) and every sample decoded.
const decodeMp4 = (href) => page.evaluate(async (link) => {
  const buf = new Uint8Array(await (await fetch(link, { credentials: 'same-origin' })).arrayBuffer());
  const dv = new DataView(buf.buffer);
  const u32 = (o) => dv.getUint32(o);
  const type = (o) => String.fromCharCode(buf[o], buf[o + 1], buf[o + 2], buf[o + 3]);
  const children = (start, end) => {
    const out = {};
    for (let o = start; o + 8 <= end;) {
      let size = u32(o), head = 8;
      if (size === 1) [size, head] = [Number(dv.getBigUint64(o + 8)), 16];
      if (size < head) break;
      out[type(o + 4)] = { start: o + head, end: o + size };
      o += size;
    }
    return out;
  };
  const top = children(0, buf.length);
  const inside = (box, name) => children(box.start, box.end)[name];
  const stblBox = inside(inside(inside(inside(top.moov, 'trak'), 'mdia'), 'minf'), 'stbl');
  const boxOf = (name) => inside(stblBox, name);
  // stsd: one avc1 entry (78 bytes of sample entry after its header), holding avcC.
  const stsd = boxOf('stsd'), avc1 = stsd.start + 8;
  const width = dv.getUint16(avc1 + 8 + 24), height = dv.getUint16(avc1 + 8 + 26);
  const avcC = children(avc1 + 8 + 78, u32(avc1) + avc1).avcC;
  const description = buf.slice(avcC.start, avcC.end);
  const hex = (b) => b.toString(16).padStart(2, '0');
  const codec = `avc1.${hex(description[1])}${hex(description[2])}${hex(description[3])}`;
  const stsz = boxOf('stsz'), fixed = u32(stsz.start + 4), count = u32(stsz.start + 8);
  const sizes = Array.from({ length: count }, (_, i) => (fixed ? fixed : u32(stsz.start + 12 + 4 * i)));
  const co = boxOf('stco') || boxOf('co64'), chunks = u32(co.start + 4);
  const offsets = Array.from({ length: chunks }, (_, i) => (boxOf('stco') ? u32(co.start + 8 + 4 * i) : Number(dv.getBigUint64(co.start + 8 + 8 * i))));
  const stsc = boxOf('stsc'), runs = u32(stsc.start + 4);
  const perChunk = [];
  for (let r = 0; r < runs; r++) {
    const first = u32(stsc.start + 8 + 12 * r), n = u32(stsc.start + 12 + 12 * r);
    const next = r + 1 < runs ? u32(stsc.start + 8 + 12 * (r + 1)) : chunks + 1;
    for (let c = first; c < next; c++) perChunk[c - 1] = n;
  }
  const stss = boxOf('stss'), sync = new Set();
  if (stss) for (let i = 0; i < u32(stss.start + 4); i++) sync.add(u32(stss.start + 8 + 4 * i) - 1);
  const config = { codec, description, codedWidth: width, codedHeight: height };
  const support = await VideoDecoder.isConfigSupported(config);
  if (!support.supported) return { error: `this Chromium does not decode ${codec}` };
  let decoded = 0, errors = [];
  const decoder = new VideoDecoder({ output: (f) => { decoded += 1; f.close(); }, error: (e) => errors.push(String(e)) });
  decoder.configure(config);
  let sample = 0;
  for (let c = 0; c < chunks; c++) {
    let at = offsets[c];
    for (let k = 0; k < perChunk[c]; k++, sample++) {
      decoder.decode(new EncodedVideoChunk({ type: !stss || sync.has(sample) ? 'key' : 'delta', timestamp: sample, data: buf.subarray(at, at + sizes[sample]) }));
      at += sizes[sample];
    }
  }
  await decoder.flush();
  return { codec, width, height, samples: count, decoded, errors, bytes: buf.length };
}, href);

try {
  await page.goto(url);
  await page.waitForFunction(() => window.glyphcast && window.glyphcast.stillsReceived > 0, null, { timeout: 60000 });
  await page.click('#movie summary');
  await page.fill('#movie-seconds', '1');
  await page.selectOption('#movie-fps', '12');
  await page.click('#movie-start');
  await page.waitForFunction(() => window.glyphcast.movie()?.state === 'running' || window.glyphcast.movie()?.state === 'done', null, { timeout: 30000 });
  const seen = [];
  for (const end = Date.now() + 120000; Date.now() < end; await page.waitForTimeout(250)) {
    const st = await page.evaluate(() => ({ job: window.glyphcast.movie(), bar: document.getElementById('movie-progress').value, shown: !document.getElementById('movie-progress').hidden }));
    if (st.shown) seen.push(st.bar);
    if (st.job.state !== 'queued' && st.job.state !== 'running') break;
  }
  const job = await page.evaluate(() => window.glyphcast.movie());
  if (job.state !== 'done') fail(`the movie job ended ${job.state}: ${job.error || ''}`);
  if (job.frames !== 12) fail(`a closed 1 s orbit at 12 fps is 12 frames; the job has ${job.frames}`);
  if (!job.movie?.ready) fail(`the job's movie is not ready: ${JSON.stringify(job.movie)}`);
  if (!seen.length || Math.max(...seen) !== 1) fail(`the progress bar showed ${JSON.stringify(seen)}`);
  const href = await page.locator('#movie-status a', { hasText: 'MP4' }).getAttribute('href');
  if (href !== `api/jobs/${job.id}/movie.mp4`) fail(`the MP4 link is ${href}`);
  const view = await page.evaluate(() => window.glyphcast.view());
  const movie = await decodeMp4(href);
  if (movie.error) fail(movie.error);
  else {
    if (movie.samples !== job.frames || movie.decoded !== job.frames) fail(`the MP4 holds ${movie.samples} samples and decodes to ${movie.decoded} frames; the job rendered ${job.frames}`);
    if (movie.width !== (view.width & ~1) || movie.height !== (view.height & ~1)) fail(`the MP4 is ${movie.width}x${movie.height}, the view ${view.width}x${view.height}`);
    if (movie.errors.length) fail(`decoder errors: ${movie.errors.join('; ')}`);
  }
  await page.screenshot({ path: join(outputDir, 'browser-movie.png') });
  const errors = await page.evaluate(() => window.glyphcast.errors);
  if (errors.length) fail(`server errors: ${JSON.stringify(errors)}`);
  console.log(`movie: job ${job.id} ${job.frames} frames, progress seen ${JSON.stringify(seen)}; MP4 ${JSON.stringify(movie)}`);
} catch (e) {
  fail(e.stack || String(e));
} finally {
  await close();
}
