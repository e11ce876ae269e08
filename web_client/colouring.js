// The colour controls and the legend: colour by type or by any column the data set carries,
// through a map, over the timestep's own range or a fixed one typed in. The server maps the
// column in its shading pass (a map or range change re-shades; a column change loads only the
// column); each frame's stats say what it showed, and the legend draws that.
import { MAPS, CATEGORICAL, colourOf, cssOf } from './colourmaps.js';

const fmt = (v) => (Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-2 && v !== 0) ? v.toExponential(2) : Number(v.toPrecision(4)).toString());

export class Colouring {
  // `el`: { column, map, auto, lo, hi, rangeRow, legend, legendName, legendBar, legendLo, legendMid, legendHi };
  // `send(settings)`.
  constructor(el, send) {
    this.el = el;
    this.send = send;
    this.shown = null; // the last frame's colour {column, map, range}, or null
    el.map.replaceChildren(...MAPS.map((m) => new Option(m, m)));
    el.column.addEventListener('change', () => {
      this.send({ colourBy: el.column.value, colourRange: null });
      el.auto.checked = true;
      this.sync();
    });
    el.map.addEventListener('change', () => this.send({ colourMap: el.map.value }));
    el.auto.addEventListener('change', () => {
      if (el.auto.checked) this.send({ colourRange: null });
      else {
        const r = this.shown?.range || [0, 1];
        el.lo.value = fmt(r[0]);
        el.hi.value = fmt(r[1]);
        this.sendRange();
      }
      this.sync();
    });
    for (const input of [el.lo, el.hi]) input.addEventListener('change', () => this.sendRange());
    this.sync();
  }

  // The data set's columns (from the welcome or a datasets update).
  setDataset(d) {
    const columns = d?.colourBy || [];
    const current = this.el.column.value;
    this.el.column.replaceChildren(new Option('type', ''), ...columns.map((c) => new Option(c, c)));
    this.el.column.value = columns.includes(current) ? current : '';
    this.el.column.disabled = columns.length === 0;
    this.sync();
  }

  // A colouring named elsewhere (a link): the column if the data set has it, its map and range.
  restore(v) {
    const has = [...this.el.column.options].some((o) => o.value === v.colourBy);
    this.el.column.value = has ? v.colourBy : '';
    if (has && v.colourMap) this.el.map.value = v.colourMap;
    this.el.auto.checked = !(has && v.colourRange);
    if (has && v.colourRange) [this.el.lo.value, this.el.hi.value] = v.colourRange.map(String);
    this.sync();
  }

  // What the server's settings message should carry for a fresh session (reconnect).
  settings() {
    const s = { colourBy: this.el.column.value, colourMap: this.el.map.value };
    s.colourRange = this.el.auto.checked ? null : this.range();
    return s;
  }

  range() {
    const lo = Number(this.el.lo.value), hi = Number(this.el.hi.value);
    return Number.isFinite(lo) && Number.isFinite(hi) && lo <= hi ? [lo, hi] : null;
  }
  sendRange() {
    const r = this.range();
    this.el.lo.classList.toggle('invalid', !r);
    this.el.hi.classList.toggle('invalid', !r);
    if (r) this.send({ colourRange: r });
  }

  sync() {
    const byColumn = this.el.column.value !== '';
    this.el.map.disabled = !byColumn;
    this.el.auto.disabled = !byColumn;
    this.el.rangeRow.hidden = !byColumn || this.el.auto.checked;
  }

  // A frame's stats: its colouring, drawn as the legend.
  frame(colour) {
    this.shown = colour || null;
    const { legend } = this.el;
    legend.hidden = !colour;
    if (!colour) return;
    const [lo, hi] = colour.range;
    this.el.legendName.textContent = `${colour.column} (${colour.map})`;
    const bar = this.el.legendBar, g = bar.getContext('2d'), w = bar.width, h = bar.height;
    g.clearRect(0, 0, w, h);
    if (colour.map === 'categorical') {
      // The integers the range spans, at most the ten colours.
      const first = Math.floor(lo), n = Math.min(10, Math.max(1, Math.floor(hi) - first + 1));
      for (let k = 0; k < n; k++) {
        g.fillStyle = cssOf(colourOf('categorical', first + k, lo, hi));
        g.fillRect((k * w) / n, 0, w / n - 1, h);
      }
      this.el.legendLo.textContent = String(first);
      this.el.legendMid.textContent = n < 10 ? '' : `… ${CATEGORICAL.length} colours, value mod 10`;
      this.el.legendHi.textContent = String(first + n - 1);
      return;
    }
    for (let x = 0; x < w; x++) {
      g.fillStyle = cssOf(colourOf(colour.map, lo + ((hi - lo) * (x + 0.5)) / w, lo, hi));
      g.fillRect(x, 0, 1, h);
    }
    this.el.legendLo.textContent = fmt(lo);
    this.el.legendMid.textContent = fmt((lo + hi) / 2);
    this.el.legendHi.textContent = fmt(hi);
  }
}
