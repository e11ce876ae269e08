// Saving a picture of the current view: the view state the page shows (data set, timestep,
// camera, colouring, hidden types, clip, ambient occlusion) rendered by the server at full quality through POST /api/render (the same
// renderer as glyphcast-render, so the file equals what glyphcast-render gives for that state),
// as PNG or as EXR with a Z channel of view distances, at the view's size or twice it.

export class Saver {
  // `el`: { button, format, scale, status }; `view()`: the view state ({dataset, timestep,
  // camera, width, height, colourBy, colourMap, colourRange}).
  constructor(el, view) {
    this.el = el;
    this.view = view;
    this.saved = 0;
    el.button.addEventListener('click', () => this.save());
  }

  async save() {
    const v = this.view();
    if (!v) return;
    const scale = Number(this.el.scale.value) || 1;
    const format = this.el.format.value;
    const body = {
      dataset: v.dataset, timestep: v.timestep, camera: v.camera, format,
      width: Math.max(1, Math.round(v.width * scale)), height: Math.max(1, Math.round(v.height * scale)),
      colourBy: v.colourBy, colourMap: v.colourMap, colourRange: v.colourRange, hiddenTypes: v.hiddenTypes,
      clip: v.clip, look: v.look, outline: v.outline,
      ambientOcclusion: v.ambientOcclusion !== 'off', // a saved picture is a still
    };
    this.el.button.disabled = true;
    this.el.status.textContent = 'rendering…';
    try {
      const r = await fetch('api/render', { method: 'POST', credentials: 'same-origin', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
      if (!r.ok) {
        const e = await r.json().catch(() => ({}));
        throw new Error(e.error?.message || `HTTP ${r.status}`);
      }
      const blob = await r.blob();
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = `${v.dataset}-t${v.timestep}-${body.width}x${body.height}.${format === 'exr' ? 'exr' : 'png'}`;
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
      this.saved += 1;
      this.el.status.textContent = `saved ${a.download}`;
    } catch (e) {
      this.el.status.textContent = `not saved: ${e.message}`;
    } finally {
      this.el.button.disabled = false;
    }
  }
}
