// The glyphcast page: sends camera, viewport and settings; shows the frames the server sends.
import { viewOf, orbit, pan, dolly } from './camera.js';
import { Connection } from './connection.js';
import { Overlay } from './overlay.js';
import { Fidelity } from './fidelity.js';
import { Timeline } from './timeline.js';
import { Picker } from './picking.js';
import { Colouring } from './colouring.js';
import { Saver } from './saving.js';
import { encodeView, decodeView } from './share.js';
import { TypeList } from './types.js';
import { Clipping } from './clipping.js';
import { MoviePanel } from './movie.js';
import { Bookmarks } from './bookmarks.js';
import { Triad } from './triad.js';
import { VideoStream, videoSupported } from './video.js';

const $ = (id) => document.getElementById(id);
const canvas = $('view');
const context = canvas.getContext('2d');
const overlay = new Overlay($('stats'), $('graph'));
const fidelity = new Fidelity($('fidelity'));
const status = $('status');

// State visible to tests (tests/browser).
const state = { framesReceived: 0, stillsReceived: 0, lastFrame: null, connection: 'connecting', errors: [], serverStats: [],
  videoFrames: 0, keyFrames: 0, videoErrors: 0, codecs: {} };
window.glyphcast = state;

// Interactive frames as video where this browser decodes H.264 (WebCodecs), else JPEG.
const canDecodeVideo = await videoSupported();
state.videoSupported = canDecodeVideo;
const video = canDecodeVideo ? new VideoStream() : null;
function wantedCodecs() {
  return canDecodeVideo && $('stream').value !== 'jpeg' ? ['h264', 'jpeg'] : ['jpeg'];
}

let welcome = null;
let camera = null;
let cameraDirty = false;
let seq = 0;
const sentAt = new Map(); // camera seq -> performance.now() when sent
let viewportDirty = true;

let playback = { timestep: 0, playing: false, playDirection: 1, loop: true };
let frameDrawn = Promise.resolve(); // settles once the last frame received is on the canvas
const timeline = new Timeline({
  root: $('timeline'), slider: $('tl-slider'), label: $('tl-label'), play: $('tl-play'), back: $('tl-back'), forward: $('tl-forward'),
  first: $('tl-first'), last: $('tl-last'), loop: $('tl-loop'), speed: $('tl-speed'), follow: $('tl-follow'), state: $('tl-state'),
  error: $('tl-error'),
}, (p) => {
  playback = p;
  connection.send({ type: 'settings', ...p });
});
state.timeline = () => timeline.snapshot();
const picker = new Picker({ panel: $('pick'), list: $('pick-list'), distance: $('pick-distance'), clear: $('pick-clear') }, (m) => connection.send(m));
state.picks = () => picker.snapshot();
const colouring = new Colouring({
  column: $('colour-by'), map: $('colour-map'), auto: $('colour-auto'), lo: $('colour-lo'), hi: $('colour-hi'), rangeRow: $('colour-range'),
  legend: $('legend'), legendName: $('legend-name'), legendBar: $('legend-bar'), legendLo: $('legend-lo'), legendMid: $('legend-mid'), legendHi: $('legend-hi'),
}, (partial) => connection.send({ type: 'settings', ...partial }));
state.colour = () => ({ ...colouring.settings(), shown: colouring.shown, legendVisible: !$('legend').hidden });
const typeList = new TypeList({ root: $('types'), list: $('type-list'), scale: $('radius-scale'), scaleText: $('radius-scale-text'), radii: $('radii') },
  (partial) => connection.send({ type: 'settings', ...partial }));
const clipping = new Clipping({
  slab: $('clip-slab'), axis: $('clip-axis'), lo: $('clip-lo'), hi: $('clip-hi'), plane: $('clip-plane'), place: $('clip-place'), offset: $('clip-offset'),
  mode: $('clip-mode'),
}, (partial) => connection.send({ type: 'settings', ...partial }), () => camera);
state.clip = () => clipping.clip();

// A view state (a link's, a bookmark's) shown: with `whole`, what it leaves out is reset (a
// bookmark replaces the view), else kept (a link names only what differs from the defaults).
function applyView(v, whole) {
  if (v.camera) [camera, cameraDirty] = [v.camera, true];
  if (Number.isInteger(v.timestep) && v.timestep < (dataset()?.timesteps || 1)) playback = { ...playback, timestep: v.timestep };
  if (v.colourBy || whole) colouring.restore({ colourBy: v.colourBy || '', colourMap: v.colourMap, colourRange: v.colourRange });
  if (v.hiddenTypes || v.look || whole) typeList.restore(v.hiddenTypes || [], v.look || (whole ? { radiusScale: 1, radii: 'file', styles: [] } : null));
  if (v.clip || whole) clipping.restore(v.clip || null);
  if (v.ambientOcclusion) $('ao').value = v.ambientOcclusion;
  if (v.outline !== undefined || whole) $('outline').checked = !!v.outline;
}

// The view state the page shows: what a saved picture renders, and a copied link reopens.
function viewState() {
  if (!camera || !welcome) return null;
  const max = { w: welcome.maxWidth || 4096, h: welcome.maxHeight || 4096 };
  return { dataset: $('dataset').value, timestep: playback.timestep, camera, width: Math.min(canvas.width, max.w), height: Math.min(canvas.height, max.h),
    ...colouring.settings(), ...typeList.settings(), ...clipping.settings(), ambientOcclusion: $('ao').value, outline: $('outline').checked };
}
state.view = viewState;
const saver = new Saver({ button: $('save-still'), format: $('save-format'), scale: $('save-scale'), status: $('save-status') }, viewState);
state.saved = () => saver.saved;
const bookmarks = new Bookmarks({ root: $('bookmarks'), name: $('bm-name'), add: $('bm-add'), list: $('bm-list'), status: $('bm-status') }, viewState, (v) => {
  applyView(v, true);
  sendSettings();
  if (playback.timestep !== undefined) timeline.go(playback.timestep);
});
state.bookmarks = () => bookmarks.snapshot();
const movie = new MoviePanel({
  path: $('movie-path'), seconds: $('movie-seconds'), fps: $('movie-fps'), size: $('movie-size'), start: $('movie-start'), cancel: $('movie-cancel'),
  progress: $('movie-progress'), status: $('movie-status'),
}, viewState, () => dataset(), () => bookmarks.snapshot());
state.movie = () => movie.snapshot();

function setStatus(text, isError = false) {
  status.textContent = text;
  status.classList.toggle('error', isError);
}

function dataset() {
  return welcome?.datasets.find((d) => d.name === $('dataset').value) || welcome?.datasets[0];
}

function resetView() {
  const d = dataset();
  if (!d) return;
  camera = viewOf(d.bounds, canvas.width / Math.max(canvas.height, 1));
  cameraDirty = true;
}

// ---- connection ----
const hashToken = new URLSearchParams(location.hash.slice(1)).get('token') || '';
let linked = decodeView(location.hash); // the view a copied link names, applied once the data sets are known
const connection = new Connection(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`, {
  token: hashToken,
  codecs: [...wantedCodecs(), 'png'],
  onOpen: () => {
    viewportDirty = true;
    if (camera) cameraDirty = true;
  },
  onState: (s, detail) => {
    state.connection = s;
    if (s === 'open') setStatus('connected, loading…');
    else if (s === 'refused') setStatus(`refused: ${detail}. Open the URL with the token that glyphcast-server printed.`, true);
    else if (s === 'closed') setStatus(`disconnected, ${detail}`, true);
    else setStatus('connecting…');
  },
  onText: (m) => {
    if (m.type === 'welcome') {
      welcome = m;
      const select = $('dataset');
      select.replaceChildren(...m.datasets.map((d) => new Option(`${d.name} (${d.particles.toLocaleString()})`, d.name)));
      select.value = m.dataset;
      if (linked && m.datasets.some((d) => d.name === linked.dataset)) select.value = linked.dataset;
      timeline.setDataset(dataset(), true);
      colouring.setDataset(dataset());
      typeList.setDataset(dataset(), true);
      clipping.setDataset(dataset(), true);
      picker.setDataset(select.value);
      if (linked && select.value === linked.dataset) {
        applyView(linked, false);
        linked = null;
      }
      bookmarks.setDataset(select.value);
      if (!camera) resetView();
      sendSettings();
      if (playback.timestep) timeline.go(playback.timestep);
      setStatus(`${m.dataset}: ${dataset()?.particles.toLocaleString()} particles on ${m.renderer}`);
    } else if (m.type === 'stats') {
      overlay.stats(m);
      if (m.dataset === $('dataset').value) frameDrawn.then(() => colouring.frame(m.colour));
      // A frame's stats come right after it, while it may still be decoding: the timeline says
      // which step is shown once the picture is.
      if (m.dataset === $('dataset').value) frameDrawn.then(() => timeline.frameShown(m.timestep));
      state.serverStats.push({ cellsVisiblePercent: m.cellsVisiblePercent, glyphsDrawn: m.glyphsDrawn });
      if (state.serverStats.length > 200) state.serverStats.shift();
    }
    else if (m.type === 'timestep') timeline.serverState(m);
    else if (m.type === 'pick') picker.answer(m);
    else if (m.type === 'datasets' && welcome) {
      welcome.datasets = m.datasets;
      timeline.setDataset(dataset(), true); // grown (follow latest jumps to the newest) or broken
      colouring.setDataset(dataset());
      typeList.setDataset(dataset(), true);
      clipping.setDataset(dataset(), true);
    }
    else if (m.type === 'error') {
      state.errors.push(m);
      setStatus(`server: ${m.message}`, true);
    }
  },
  onFrame: async ({ header, payload }) => {
    const received = performance.now();
    let drawn;
    frameDrawn = new Promise((resolve) => (drawn = resolve));
    try {
      context.imageSmoothingEnabled = true;
      if (header.codec === 'h264') {
        let picture = null;
        try {
          picture = await video.decode(header, payload);
        } catch (e) {
          // Lost its place (or never had one): keep the last picture, ask for a key frame.
          state.videoErrors += 1;
          connection.send({ type: 'keyframe' });
        }
        if (picture) {
          // The picture may be padded to even sizes: its top-left width x height is the frame.
          context.drawImage(picture, 0, 0, header.width, header.height, 0, 0, canvas.width, canvas.height);
          picture.close();
          state.videoFrames += 1;
          state.keyFrames += header.keyFrame ? 1 : 0;
        }
      } else {
        const bitmap = await createImageBitmap(new Blob([payload], { type: header.codec === 'png' ? 'image/png' : 'image/jpeg' }));
        context.drawImage(bitmap, 0, 0, canvas.width, canvas.height);
        bitmap.close();
      }
      state.codecs[header.codec] = (state.codecs[header.codec] || 0) + 1;
    } finally {
      drawn();
      connection.send({ type: 'ack', frame: header.frameId }); // the server sends the next frame only after this
    }
    const sent = sentAt.get(header.seq);
    for (const k of sentAt.keys()) if (k <= header.seq) sentAt.delete(k);
    state.framesReceived += 1;
    state.stillsReceived += header.still ? 1 : 0;
    state.lastFrame = header;
    fidelity.frame(header);
    overlay.frame(received, payload.byteLength, sent === undefined ? undefined : received - sent, header);
  },
});

function sendSettings() {
  const [quality, scale] = $('quality').value.split(',').map(Number);
  connection.send({
    type: 'settings',
    dataset: $('dataset').value || undefined,
    ...playback,
    culling: $('culling').value,
    cellTest: $('cell-test').value,
    ...colouring.settings(),
    ...typeList.settings(),
    ...clipping.settings(),
    ambientOcclusion: $('ao').value,
    outline: $('outline').checked,
    interactiveQuality: quality,
    interactiveScale: scale,
    stillFormat: $('still').value,
    codecs: wantedCodecs(),
    maxKbps: Number($('budget').value),
  });
}

$('advanced-controls').addEventListener('change', () => sendSettings());
$('controls').addEventListener('change', (event) => {
  if (event.target.closest('#colour') || event.target.closest('#save') || event.target.closest('#types') || event.target.closest('#clip') || event.target.closest('#movie') || event.target.closest('#bookmarks')) return; // they send their own
  if (event.target.id === 'dataset') {
    timeline.setDataset(dataset());
    colouring.setDataset(dataset()); // a new data set starts with type colours
    typeList.setDataset(dataset()); // and every type shown
    clipping.setDataset(dataset()); // and nothing clipped
    picker.setDataset($('dataset').value); // the server clears its highlight with the data set
    bookmarks.setDataset($('dataset').value);
    playback = { ...playback, timestep: 0, playing: false };
    sendSettings();
    resetView();
  } else sendSettings();
});
$('reset').addEventListener('click', resetView);

// ---- input: orbit (drag), pan (right or shift drag), zoom (wheel, pinch), touch ----
const pointers = new Map();
let pinch = null;
canvas.addEventListener('contextmenu', (e) => e.preventDefault());
canvas.addEventListener('pointerdown', (e) => {
  canvas.setPointerCapture(e.pointerId);
  pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey });
  canvas.classList.add('dragging');
  pinch = null;
  if (pointers.size === 1 && !e.shiftKey) picker.press(e);
});
canvas.addEventListener('pointermove', (e) => {
  const p = pointers.get(e.pointerId);
  if (!p || !camera) return;
  const h = canvas.clientHeight || 1;
  if (pointers.size === 2) {
    const [a, b] = [...pointers.values()];
    const before = { d: Math.hypot(a.x - b.x, a.y - b.y), x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
    p.x = e.clientX;
    p.y = e.clientY;
    const after = { d: Math.hypot(a.x - b.x, a.y - b.y), x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
    if (pinch !== null && before.d > 0 && after.d > 0) camera = dolly(camera, before.d / after.d);
    camera = pan(camera, (after.x - before.x) / h, (after.y - before.y) / h);
    pinch = after;
  } else {
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    p.x = e.clientX;
    p.y = e.clientY;
    camera = p.pan ? pan(camera, dx / h, dy / h) : orbit(camera, (dx / h) * Math.PI, (dy / h) * Math.PI);
  }
  cameraDirty = true;
});
const release = (e) => {
  if (e.type === 'pointerup' && pointers.size === 1) picker.release(e, canvas);
  pointers.delete(e.pointerId);
  if (!pointers.size) canvas.classList.remove('dragging');
  pinch = null;
};
canvas.addEventListener('pointerup', release);
canvas.addEventListener('pointercancel', release);
canvas.addEventListener('wheel', (e) => {
  e.preventDefault();
  if (!camera) return;
  camera = dolly(camera, Math.exp(e.deltaY * (e.deltaMode === 1 ? 0.05 : 0.0015)));
  cameraDirty = true;
}, { passive: false });
canvas.addEventListener('keydown', (e) => {
  if (e.key === 'r') resetView();
  else if (e.key === 'Escape') picker.clear();
  else if (e.key === ' ') {
    e.preventDefault();
    timeline.setPlaying(!timeline.playing);
  } else if (e.key === 'ArrowRight' || e.key === '.') timeline.step(1);
  else if (e.key === 'ArrowLeft' || e.key === ',') timeline.step(-1);
});

// ---- HiDPI canvas and the send loop: one camera message per animation frame at most ----
function resize() {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
    viewportDirty = true;
  }
}
new ResizeObserver(resize).observe(canvas);
resize();

// The address follows the view (a copied link reopens it), a little after it settles.
let lastShared = '';
function shareView() {
  const v = viewState();
  if (!v) return;
  const text = encodeView(v);
  if (text !== lastShared) {
    lastShared = text;
    history.replaceState(null, '', `${location.pathname}${location.search}#${text}`);
  }
}
setInterval(shareView, 500);

const triad = new Triad($('triad'));
state.triad = () => (camera ? triad.snapshot(camera) : null);

function tick() {
  triad.draw(camera);
  if (viewportDirty && welcome) {
    const max = { w: welcome.maxWidth || 4096, h: welcome.maxHeight || 4096 };
    connection.send({ type: 'viewport', width: Math.min(canvas.width, max.w), height: Math.min(canvas.height, max.h), dpr: window.devicePixelRatio || 1 });
    viewportDirty = false;
  }
  if (cameraDirty && camera && welcome) {
    seq += 1;
    sentAt.set(seq, performance.now());
    connection.send({ type: 'camera', seq, ...camera });
    cameraDirty = false;
  }
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);
