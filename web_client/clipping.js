// Clipping: an axis-aligned slab (x, y or z, its two ends on sliders across the data set's box)
// and a free plane placed from the view (through the camera's target, facing the camera, so the
// half in front of the target goes), moved along its normal by a slider; the spheres it crosses
// removed whole (by their centres) or cut open with a flat cap. The server skips cells wholly
// outside before any other test, so clipping into a crystal costs less, not more.
import { dot, normalize, sub } from './camera.js';

const STEPS = 1000; // slider positions across the box

export class Clipping {
  // `el`: { slab, axis, lo, hi, plane, place, offset, mode }; `send(settings)`; `camera()`: the page's camera.
  constructor(el, send, camera) {
    this.el = el;
    this.send = send;
    this.camera = camera;
    this.bounds = null;
    this.normal = null; // the free plane's, placed from a view
    this.span = [0, 1]; // of dot(normal, p) over the box: the offset slider's ends
    this.pending = false;
    this.exact = null; // a link's clip, as it named it
    for (const s of [el.lo, el.hi, el.offset]) Object.assign(s, { min: 0, max: STEPS, step: 1 });
    el.lo.value = STEPS * 0.4;
    el.hi.value = STEPS * 0.6;
    const changed = () => this.changed();
    for (const input of [el.slab, el.axis, el.mode, el.plane]) input.addEventListener('change', changed);
    for (const input of [el.lo, el.hi, el.offset]) input.addEventListener('input', changed);
    el.place.addEventListener('click', () => {
      this.placeFromView();
      el.plane.checked = true;
      this.changed();
    });
  }

  setDataset(d, keep = false) {
    this.bounds = d?.bounds || null;
    if (!keep) {
      this.exact = null;
      this.el.slab.checked = false;
      this.el.plane.checked = false;
      this.normal = null;
    }
    if (this.normal) this.setSpan();
  }

  // The plane through the camera's target, its normal towards the eye: keeps what lies beyond.
  placeFromView() {
    const cam = this.camera();
    if (!cam) return;
    this.normal = normalize(sub(cam.eye, cam.target));
    this.setSpan();
    this.el.offset.value = this.toStep(dot(this.normal, cam.target), this.span);
  }

  setSpan() {
    const b = this.bounds;
    if (!b || !this.normal) return;
    let lo = Infinity, hi = -Infinity;
    for (let k = 0; k < 8; k++) {
      const corner = [k & 1 ? b.hi[0] : b.lo[0], k & 2 ? b.hi[1] : b.lo[1], k & 4 ? b.hi[2] : b.lo[2]];
      const d = dot(this.normal, corner);
      lo = Math.min(lo, d);
      hi = Math.max(hi, d);
    }
    this.span = [lo, hi];
  }

  toStep(v, [lo, hi]) {
    return hi > lo ? Math.round(Math.min(Math.max((v - lo) / (hi - lo), 0), 1) * STEPS) : 0;
  }

  fromStep(step, [lo, hi]) {
    return lo + (Number(step) / STEPS) * (hi - lo);
  }

  axisSpan() {
    const a = ['x', 'y', 'z'].indexOf(this.el.axis.value);
    return this.bounds ? [this.bounds.lo[a], this.bounds.hi[a]] : [0, 1];
  }

  // The clip the controls say, as the server takes it (null: none); a link's exactly, until a
  // control moves (the sliders' steps would round it).
  clip() {
    if (this.exact) return this.exact;
    const slab = this.el.slab.checked && this.bounds;
    const plane = this.el.plane.checked && this.normal;
    if (!slab && !plane) return null;
    const c = { cap: this.el.mode.value === 'cap' };
    if (slab) {
      const span = this.axisSpan();
      const ends = [this.fromStep(this.el.lo.value, span), this.fromStep(this.el.hi.value, span)].sort((a, b) => a - b);
      c.slab = { axis: this.el.axis.value, range: ends };
    }
    if (plane) c.plane = { normal: this.normal, offset: this.fromStep(this.el.offset.value, this.span) };
    return c;
  }

  // Sliders send as they move, once an animation frame at most.
  changed() {
    this.exact = null;
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.send(this.settings());
    });
  }

  settings() {
    return { clip: this.clip() };
  }

  // A clip named elsewhere (a link): the controls set to show it.
  restore(c) {
    if (!c) { // none: nothing clipped
      this.el.slab.checked = false;
      this.el.plane.checked = false;
      this.exact = null;
      return;
    }
    this.el.mode.value = c.cap ? 'cap' : 'whole';
    this.el.slab.checked = !!c.slab;
    if (c.slab) {
      this.el.axis.value = c.slab.axis;
      const span = this.axisSpan();
      this.el.lo.value = this.toStep(c.slab.range[0], span);
      this.el.hi.value = this.toStep(c.slab.range[1], span);
    }
    this.el.plane.checked = !!c.plane;
    if (c.plane) {
      this.normal = c.plane.normal;
      this.setSpan();
      this.el.offset.value = this.toStep(c.plane.offset, this.span);
    }
    this.exact = c;
  }
}
