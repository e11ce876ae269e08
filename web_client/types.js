// The data set's particle types, each with its colour and a box to show or hide it: a hidden
// type is neither drawn nor hides anything, so what it covered shows (the server skips its
// particles in the culling, the glyph pass and the hole fill alike).

export class TypeList {
  // `el`: { root, list }; `send(settings)`.
  constructor(el, send) {
    this.el = el;
    this.send = send;
    this.hidden = new Set();
  }

  setDataset(d, keep = false) {
    const types = d?.types || [];
    if (!keep) this.hidden.clear();
    for (const name of [...this.hidden]) if (!types.some((t) => t.name === name)) this.hidden.delete(name);
    this.el.root.hidden = types.length < 2;
    this.el.list.replaceChildren(...types.map((t) => {
      const label = document.createElement('label');
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.checked = !this.hidden.has(t.name);
      box.dataset.type = t.name;
      box.addEventListener('change', () => {
        if (box.checked) this.hidden.delete(t.name);
        else this.hidden.add(t.name);
        this.send({ hiddenTypes: [...this.hidden] });
      });
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      swatch.style.background = t.colour;
      const name = document.createElement('span');
      name.textContent = t.name;
      label.append(box, swatch, name);
      return label;
    }));
  }

  // A set of hidden names named elsewhere (a link).
  restore(names) {
    this.hidden = new Set(names);
    for (const box of this.el.list.querySelectorAll('input')) box.checked = !this.hidden.has(box.dataset.type);
  }

  settings() {
    return { hiddenTypes: [...this.hidden] };
  }
}
