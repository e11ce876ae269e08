// The interactive video stream (docs/PROTOCOL.md, "Video frames"): H.264 pictures decoded with
// WebCodecs' VideoDecoder. Each key frame carries its parameter sets, from which the decoder is
// configured (the codec string comes from the sequence parameter set); delta frames refer to
// the picture before. A decoder that fails, or a delta with no key frame before it, throws:
// the page then asks the server for a key frame and shows the last picture until it comes.

// Whether this browser decodes the stream (WebCodecs with H.264); false where it has no
// VideoDecoder or no H.264 decoder, or does not say within 2 s.
export async function videoSupported() {
  if (typeof VideoDecoder === 'undefined' || typeof EncodedVideoChunk === 'undefined') return false;
  const check = VideoDecoder.isConfigSupported({ codec: 'avc1.64001F', optimizeForLatency: true }).then((r) => !!r.supported, () => false);
  return Promise.race([check, new Promise((resolve) => setTimeout(() => resolve(false), 2000))]);
}

// "avc1.PPCCLL" from the first sequence parameter set (NAL unit type 7) of an Annex-B picture.
export function codecString(bytes) {
  for (let i = 0; i + 7 < bytes.length; i++) {
    if (bytes[i] === 0 && bytes[i + 1] === 0 && bytes[i + 2] === 1 && (bytes[i + 3] & 0x1f) === 7) {
      const hex = (b) => b.toString(16).padStart(2, '0').toUpperCase();
      return `avc1.${hex(bytes[i + 4])}${hex(bytes[i + 5])}${hex(bytes[i + 6])}`;
    }
  }
  return '';
}

export class VideoStream {
  constructor() {
    this.decoder = null;
    this.configured = null; // "codec WxH" the decoder was set up for
    this.waiting = []; // { resolve, reject } per chunk given, in order
  }

  open() {
    this.close();
    this.decoder = new VideoDecoder({
      output: (frame) => {
        const w = this.waiting.shift();
        if (w) w.resolve(frame);
        else frame.close();
      },
      error: (e) => this.fail(e),
    });
  }

  fail(error) {
    const waiting = this.waiting;
    this.waiting = [];
    this.decoder = null;
    this.configured = null;
    for (const w of waiting) w.reject(error);
  }

  close() {
    if (this.decoder && this.decoder.state !== 'closed') this.decoder.close();
    this.fail(new Error('video decoder closed'));
  }

  // The picture of one frame message: a VideoFrame the caller draws and closes. Throws when
  // it cannot be decoded (the caller asks for a key frame).
  async decode(header, payload) {
    if (header.keyFrame) {
      const codec = codecString(payload);
      if (!codec) throw new Error('a key frame without parameter sets');
      const config = `${codec} ${header.width}x${header.height}`;
      if (!this.decoder || this.decoder.state === 'closed') this.open();
      if (this.configured !== config) {
        this.decoder.configure({ codec, optimizeForLatency: true });
        this.configured = config;
      }
    } else if (!this.decoder || !this.configured) {
      throw new Error('a delta frame before any key frame');
    }
    const picture = new Promise((resolve, reject) => this.waiting.push({ resolve, reject }));
    const decoder = this.decoder;
    decoder.decode(new EncodedVideoChunk({ type: header.keyFrame ? 'key' : 'delta', timestamp: header.frameId, data: payload }));
    // One picture in, one out: with no reordering the decoder gives it back without a flush;
    // one that holds it anyway is flushed after 250 ms rather than leave the stream waiting.
    const nudge = setTimeout(() => decoder.state === 'configured' && decoder.flush().catch(() => {}), 250);
    try {
      return await picture;
    } finally {
      clearTimeout(nudge);
    }
  }
}
