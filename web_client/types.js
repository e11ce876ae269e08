// The data set's particle types, each with its colour (a picker restyles it) and a box to show
// or hide it (a hidden type is neither drawn nor hides anything, so what it covered shows: the
// server skips its particles in the culling, the glyph pass and the hole fill alike), and how
// every type is drawn: a radius scale, and element types at the file's (van der Waals) or
// covalent radii. The server resizes the culling's boxes with the radii, so it stays exact.

export class TypeList {
  // `el`: { root, list, scale, scaleText, radii }; `send(settings)`.
  constructor(el, send) {
    this.el = el;
    this.send = send;
    this.hidden = new Set();
    this.colours = new Map(); // type name -> "#rrggbb" chosen here
    this.pending = false;
    el.scale.addEventListener('input', () => {
      this.exactScale = null;
      el.scaleText.textContent = `${this.scale().toFixed(2)}x`;
      this.changed();
    });
    el.radii.addEventListener('change', () => this.changed());
  }

  // The slider runs over 0.1x..4x, logarithmic (its value is 100 log10 of the scale).
  scale() {
    if (this.exactScale) return this.exactScale;
    return Math.round(Math.pow(10, Number(this.el.scale.value) / 100) * 100) / 100;
  }

  setDataset(d, keep = false) {
    const types = d?.types || [];
    if (!keep) {
      this.exactScale = null;
      this.hidden.clear();
      this.colours.clear();
      this.el.scale.value = 0;
      this.el.scaleText.textContent = '1.00x';
      this.el.radii.value = 'file';
    }
    for (const name of [...this.hidden]) if (!types.some((t) => t.name === name)) this.hidden.delete(name);
    this.el.root.hidden = types.length < 1;
    this.el.list.replaceChildren(...types.map((t) => {
      const label = document.createElement('label');
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.checked = !this.hidden.has(t.name);
      box.dataset.type = t.name;
      box.hidden = types.length < 2;
      box.addEventListener('change', () => {
        if (box.checked) this.hidden.delete(t.name);
        else this.hidden.add(t.name);
        this.send({ hiddenTypes: [...this.hidden] });
      });
      const swatch = document.createElement('input');
      swatch.type = 'color';
      swatch.className = 'swatch';
      swatch.value = this.colours.get(t.name) || t.colour;
      swatch.dataset.type = t.name;
      swatch.setAttribute('aria-label', `colour of ${t.name}`);
      swatch.addEventListener('input', () => {
        if (swatch.value === t.colour) this.colours.delete(t.name);
        else this.colours.set(t.name, swatch.value);
        this.changed();
      });
      const name = document.createElement('span');
      name.textContent = t.name;
      label.append(box, swatch, name);
      return label;
    }));
  }

  // Pickers and the slider send as they move, once an animation frame at most.
  changed() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.send({ look: this.look() });
    });
  }

  // The look the controls say, as the server takes it (null: the data's own).
  look() {
    const styles = [...this.colours].map(([name, colour]) => ({ name, colour }));
    const scale = this.scale();
    if (scale === 1 && this.el.radii.value === 'file' && !styles.length) return null;
    return { radiusScale: scale, radii: this.el.radii.value, styles };
  }

  // Hidden names and a look named elsewhere (a link).
  restore(names, look) {
    if (names) this.hidden = new Set(names);
    if (look) {
      this.colours = new Map((look.styles || []).filter((s) => s.colour).map((s) => [s.name, s.colour]));
      this.el.scale.value = Math.round(Math.log10(look.radiusScale || 1) * 100);
      this.el.scaleText.textContent = `${(look.radiusScale || 1).toFixed(2)}x`;
      this.el.radii.value = look.radii === 'covalent' ? 'covalent' : 'file';
      this.exactScale = look.radiusScale; // the slider's steps would round it
    }
    for (const box of this.el.list.querySelectorAll('input[type="checkbox"]')) box.checked = !this.hidden.has(box.dataset.type);
    for (const swatch of this.el.list.querySelectorAll('input[type="color"]')) if (this.colours.has(swatch.dataset.type)) swatch.value = this.colours.get(swatch.dataset.type);
  }

  settings() {
    return { hiddenTypes: [...this.hidden], look: this.look() };
  }
}
