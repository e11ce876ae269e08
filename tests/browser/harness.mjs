// What the browser tests share: a glyphcast-server started with a token file on a free port,
// and headless Chromium pointed at it.
import { chromium } from 'playwright-core';
import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, writeFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

export function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
}

// Starts the server with `args` (besides port and token) and a browser; returns
// { url, browser, page, work, close }. `work` is a scratch folder removed by close().
export async function start(serverExe, outputDir, args) {
  mkdirSync(outputDir, { recursive: true });
  const work = mkdtempSync(join(tmpdir(), 'glyphcast-browser-'));
  const token = 'browser-test-token-0123456789';
  writeFileSync(join(work, 'token'), token + '\n');
  const argv = typeof args === 'function' ? args(work) : args;
  // Its own jobs folder: the browser tests run side by side, and one folder takes one server.
  const server = spawn(serverExe, [...argv, '--port', '0', '--token', `@${join(work, 'token')}`, '--jobs-dir', join(work, 'jobs')],
    { stdio: ['ignore', 'pipe', 'inherit'] });
  const url = await new Promise((resolve, reject) => {
    let out = '';
    const timer = setTimeout(() => reject(new Error('glyphcast-server printed no URL in 60 s')), 60000);
    server.stdout.on('data', (d) => {
      out += d;
      // With --token @FILE the server names the file, never the token (it is in the log).
      const m = out.match(/open (http:\/\/\S+\/)\?token=TOKEN, TOKEN being the contents of (\S+)/);
      if (m) {
        clearTimeout(timer);
        if (out.includes(token)) reject(new Error('glyphcast-server printed the token from its file'));
        resolve(`${m[1]}?token=${token}`);
      }
    });
    server.on('exit', (code) => reject(new Error(`glyphcast-server exited with ${code}`)));
  });
  const browser = await chromium.launchPersistentContext(join(work, 'profile'), {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    bypassCSP: true, // the page's strict CSP would refuse the test's own evaluate() calls
    viewport: { width: 640, height: 480 },
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  const page = browser.pages()[0] || (await browser.newPage());
  page.on('pageerror', (e) => fail(`page error: ${e.message}`));
  const close = async () => {
    await browser.close();
    server.kill('SIGTERM');
    rmSync(work, { recursive: true, force: true });
  };
  return { url, browser, page, work, close };
}

// A hash of the canvas's pixels and how many are lit (not background).
export function canvasHash(page) {
  return page.evaluate(() => {
    const c = document.getElementById('view');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let h = 0, lit = 0;
    for (let i = 0; i < d.length; i += 4) {
      h = (h * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0;
      if (d[i] + d[i + 1] + d[i + 2] > 120) lit += 1;
    }
    return { h, lit };
  });
}

// Pixels of two PNGs (data: URLs) that differ by more than 2 levels in a channel, of how many,
// how many of the first are lit, and the PSNR (dB, over RGB); { size } when their sizes
// differ. Decoded by the page.
export function pngDiff(page, a, b) {
  return page.evaluate(async ([x0, y0]) => {
    const pixels = async (url) => {
      const bitmap = await createImageBitmap(await (await fetch(url)).blob());
      const c = new OffscreenCanvas(bitmap.width, bitmap.height), g = c.getContext('2d');
      g.drawImage(bitmap, 0, 0);
      return { w: bitmap.width, h: bitmap.height, d: g.getImageData(0, 0, bitmap.width, bitmap.height).data };
    };
    const x = await pixels(x0), y = await pixels(y0);
    if (x.w !== y.w || x.h !== y.h) return { size: `${x.w}x${x.h} against ${y.w}x${y.h}` };
    let differing = 0, lit = 0, se = 0;
    for (let i = 0; i < x.d.length; i += 4) {
      differing += Math.max(Math.abs(x.d[i] - y.d[i]), Math.abs(x.d[i + 1] - y.d[i + 1]), Math.abs(x.d[i + 2] - y.d[i + 2])) > 2 ? 1 : 0;
      lit += x.d[i] + x.d[i + 1] + x.d[i + 2] > 120 ? 1 : 0;
      for (let c = 0; c < 3; c++) se += (x.d[i + c] - y.d[i + c]) ** 2;
    }
    return { differing, lit, pixels: x.w * x.h, psnr: 10 * Math.log10((255 * 255) / Math.max(se / (3 * x.w * x.h), 1e-9)) };
  }, [a, b]);
}

// A PNG file as a data: URL.
export const pngUrl = (bytes) => `data:image/png;base64,${Buffer.from(bytes).toString('base64')}`;

// The page's canvas as a PNG data: URL.
export const canvasUrl = (page) => page.evaluate(() => document.getElementById('view').toDataURL('image/png'));
