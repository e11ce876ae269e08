// The WebSocket to glyphcast-server (docs/PROTOCOL.md): JSON text both ways, binary frames
// from the server with a 48-byte little-endian header (version 3). Reconnects with exponential backoff,
// except after a refusal (close code 1008: no or wrong token).
export const HEADER_BYTES = 48;
const MAGIC = 0x31464347; // "GCF1"
const VERSION = 3;
const CODECS = { 1: 'jpeg', 2: 'png', 3: 'h264' };

export function parseFrame(buffer) {
  const v = new DataView(buffer);
  if (buffer.byteLength < HEADER_BYTES || v.getUint32(0, true) !== MAGIC) throw new Error('not a glyphcast frame');
  if (v.getUint16(4, true) !== VERSION) throw new Error(`frame header version ${v.getUint16(4, true)}; this page reads ${VERSION}`);
  const flags = v.getUint16(34, true);
  const header = {
    version: v.getUint16(4, true),
    frameId: Number(v.getBigUint64(8, true)),
    seq: Number(v.getBigUint64(16, true)),
    width: v.getUint32(24, true),
    height: v.getUint32(28, true),
    codec: CODECS[v.getUint8(32)] || 'unknown',
    still: v.getUint8(33) === 1,
    keyFrame: (flags & 1) === 1,
    // What the picture gives up against the full-quality reference, besides a lossy codec.
    reducedScale: (flags & 2) !== 0, // rendered smaller, scaled up here
    splats: (flags & 4) !== 0, // some glyphs drawn as one-pixel splats
    quantized: (flags & 8) !== 0, // 16-bit positions
    renderMs: v.getFloat32(36, true),
    encodeMs: v.getFloat32(40, true),
    payloadBytes: v.getUint32(44, true),
  };
  if (HEADER_BYTES + header.payloadBytes !== buffer.byteLength) throw new Error('frame length disagrees with its header');
  return { header, payload: new Uint8Array(buffer, HEADER_BYTES) };
}

export class Connection {
  // codecs: what the page decodes, most wanted first (its hello says so; so do its settings).
  constructor(url, { token = '', codecs = ['jpeg', 'png'], onOpen, onText, onFrame, onState }) {
    Object.assign(this, { url, token, codecs, onOpen, onText, onFrame, onState });
    this.backoffMs = 500;
    this.refused = false;
    this.connect();
  }

  connect() {
    this.onState?.('connecting');
    const ws = new WebSocket(this.url);
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      this.backoffMs = 500;
      this.send({ type: 'hello', token: this.token, codecs: this.codecs, client: 'glyphcast-web' });
      this.onState?.('open');
      this.onOpen?.();
    };
    ws.onmessage = (event) => {
      if (typeof event.data === 'string') this.onText?.(JSON.parse(event.data));
      else this.onFrame?.(parseFrame(event.data));
    };
    ws.onclose = (event) => {
      if (event.code === 1008) {
        this.refused = true;
        this.onState?.('refused', event.reason || 'unauthorized');
        return;
      }
      this.onState?.('closed', `reconnecting in ${(this.backoffMs / 1000).toFixed(1)} s`);
      setTimeout(() => this.connect(), this.backoffMs);
      this.backoffMs = Math.min(this.backoffMs * 2, 10000);
    };
  }

  send(message) {
    if (this.ws?.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(message));
  }
}
