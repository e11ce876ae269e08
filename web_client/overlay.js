// The statistics overlay: fps, latency (camera sent to frame shown), bit rate, KB per frame, cells
// visible, glyphs drawn, server render/encode times, and a small frame-time graph.
export class Overlay {
  constructor(textEl, graphEl) {
    this.textEl = textEl;
    this.graph = graphEl.getContext('2d');
    this.graphEl = graphEl;
    this.frameTimes = [];
    this.latencies = [];
    this.arrivals = [];
    this.arrivalBytes = []; // of the frames in this.arrivals
    this.server = {};
    this.last = null;
  }

  frame(now, bytes, latencyMs, header) {
    if (this.last !== null) this.frameTimes.push(now - this.last);
    this.last = now;
    this.arrivals.push(now);
    this.arrivalBytes.push(bytes);
    while (this.arrivals.length && now - this.arrivals[0] > 1000) {
      this.arrivals.shift();
      this.arrivalBytes.shift();
    }
    if (latencyMs !== undefined) this.latencies.push(latencyMs);
    if (this.frameTimes.length > 100) this.frameTimes.shift();
    if (this.latencies.length > 30) this.latencies.shift();
    this.bytes = bytes;
    this.header = header;
    this.draw();
  }

  stats(message) {
    this.server = message;
    this.draw();
  }

  draw() {
    const sorted = [...this.latencies].sort((a, b) => a - b);
    const p50 = sorted.length ? sorted[Math.floor(sorted.length / 2)] : 0;
    const h = this.header || {};
    const s = this.server;
    this.textEl.textContent =
      `${this.arrivals.length} fps   latency ${p50.toFixed(0)} ms   ${((this.arrivalBytes.reduce((a, b) => a + b, 0) * 8) / 1e6).toFixed(1)} Mbit/s\n` +
      `${((this.bytes || 0) / 1024).toFixed(0)} KB ${h.codec || ''}${h.keyFrame ? ' key' : ''} ${h.width || 0}x${h.height || 0}${h.still ? ' still' : ''}\n` +
      `render ${(h.renderMs || 0).toFixed(1)} ms, encode ${(h.encodeMs || 0).toFixed(1)} ms\n` +
      // A CPU renderer's frame culls nothing: it says what its rays tested.
      (s.spheresTested ? `ray cast, spheres tested ${s.spheresTested.toLocaleString()}`
        : `cells visible ${(s.cellsVisiblePercent || 0).toFixed(1)}%   glyphs ${(s.glyphsDrawn || 0).toLocaleString()}`) +
      (s.clipped ? `\nclipped ${s.clipped.toLocaleString()}` : '') +
      (s.budgetKbps ? `\nbudget ${(s.budgetKbps / 1000).toFixed(1)} Mbit/s${s.linkKbps ? `, link ${(s.linkKbps / 1000).toFixed(1)}` : ''}` : '');
    const g = this.graph, w = this.graphEl.width, ht = this.graphEl.height;
    g.clearRect(0, 0, w, ht);
    g.strokeStyle = '#7ad';
    g.beginPath();
    this.frameTimes.forEach((t, i) => {
      const x = (i / 100) * w, y = ht - Math.min(t / 200, 1) * ht; // 0..200 ms
      i ? g.lineTo(x, y) : g.moveTo(x, y);
    });
    g.stroke();
  }
}
