// Picking: a click (a press and release that did not drag) asks the server which particle is
// under it; the panel shows the last two picks (id as the file numbers it, type, position,
// radius, the columns the scene holds) and the distance between them, and the server
// highlights them. The picks belong to a data set: another data set clears them; another
// timestep keeps them (ids follow the atoms), though their positions are those of the
// timestep they were picked in, as the panel says.

const CLICK_SLOP_PX = 4;

export class Picker {
  // `el`: { panel, list, distance, clear }; `send(message)`.
  constructor(el, send) {
    this.el = el;
    this.send = send;
    this.picks = []; // newest last, at most 2: {id, idKind, typeName, position, radius, values, timestep, dataset}
    this.seq = 0;
    this.pending = new Map(); // seq -> time sent
    this.lastMs = null; // round trip of the last pick
    this.dataset = null;
    el.clear.addEventListener('click', () => this.clear());
    this.render();
  }

  // A press at (x, y) client pixels, then its release: a pick when it did not move.
  press(e) {
    this.down = { x: e.clientX, y: e.clientY, button: e.button };
  }
  release(e, canvas) {
    const d = this.down;
    this.down = null;
    if (!d || d.button !== 0 || Math.hypot(e.clientX - d.x, e.clientY - d.y) > CLICK_SLOP_PX) return false;
    const r = canvas.getBoundingClientRect();
    const x = (e.clientX - r.left) / Math.max(r.width, 1), y = (e.clientY - r.top) / Math.max(r.height, 1);
    if (x < 0 || x > 1 || y < 0 || y > 1) return false;
    this.pickAt(x, y);
    return true;
  }
  pickAt(x, y) {
    this.seq += 1;
    this.pending.set(this.seq, performance.now());
    this.send({ type: 'pick', x, y, seq: this.seq });
  }

  // The server's {"type":"pick"} answer.
  answer(m) {
    const sent = this.pending.get(m.seq);
    this.pending.delete(m.seq);
    if (sent !== undefined) this.lastMs = performance.now() - sent;
    this.lastHit = m.hit;
    if (m.hit) {
      if (this.dataset !== m.dataset) this.picks = [];
      this.dataset = m.dataset;
      this.picks = [...this.picks.filter((p) => p.id !== m.id), m].slice(-2);
      this.sendHighlight();
    }
    this.render();
  }

  setDataset(name) {
    if (name !== this.dataset && this.picks.length) this.clear(false);
    this.dataset = name;
  }
  clear(tell = true) {
    this.picks = [];
    this.lastHit = undefined;
    if (tell) this.sendHighlight();
    this.render();
  }
  sendHighlight() {
    this.send({ type: 'settings', highlight: this.picks.map((p) => p.id) });
  }
  distance() {
    if (this.picks.length < 2) return null;
    const [a, b] = this.picks;
    return Math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1], a.position[2] - b.position[2]);
  }
  snapshot() {
    return { picks: this.picks, distance: this.distance(), lastMs: this.lastMs, lastHit: this.lastHit };
  }

  render() {
    const { panel, list, distance } = this.el;
    panel.hidden = !this.picks.length && this.lastHit !== false;
    const n = (v) => (Math.abs(v) >= 1e5 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(4) : v.toFixed(4));
    list.replaceChildren(...this.picks.map((p, i) => {
      const div = document.createElement('div');
      div.className = 'pick';
      const rows = [
        [p.idKind === 'id' ? 'id' : 'index', `${p.id}  (${p.typeName})`],
        ['position', p.position.map(n).join(', ')],
        ['radius', n(p.radius)],
        ...Object.entries(p.values || {}).map(([k, v]) => [k, v === null ? '—' : n(v)]),
      ];
      const title = document.createElement('div');
      title.className = 'title';
      title.textContent = `${this.picks.length > 1 ? (i === 0 ? 'A' : 'B') : 'picked'}, timestep ${p.timestep}`;
      div.append(title);
      for (const [k, v] of rows) {
        const row = document.createElement('div');
        row.className = 'row';
        row.dataset.field = k;
        const key = document.createElement('span');
        key.textContent = k;
        const value = document.createElement('span');
        value.textContent = v;
        row.append(key, value);
        div.append(row);
      }
      return div;
    }));
    if (!this.picks.length && this.lastHit === false) list.textContent = 'nothing there (background)';
    const d = this.distance();
    distance.textContent = d === null ? '' : `distance A–B ${n(d)}`;
  }
}
