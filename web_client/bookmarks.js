// Named bookmarks of the data set's views, kept by the server (GET/POST/DELETE api/bookmarks):
// "save view" stores the view state the page shows under a name (the same name replaces it), a
// bookmark's name shows that view again, x deletes it. The movie panel can fly through them.

import { encodeView, decodeView } from './share.js';

// A bookmark's view state: the page's own are link fragments; an API client's may be objects.
const viewOf = (m) => (typeof m.view === 'string' ? decodeView(m.view) || {} : m.view || {});

export class Bookmarks {
  // `el`: { root, name, add, list, status }; `view()`: the view state; `show(view)`: apply one.
  constructor(el, view, show) {
    this.el = el;
    this.view = view;
    this.showView = show;
    this.dataset = '';
    this.marks = [];
    el.add.addEventListener('click', () => this.add());
    el.name.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') {
        e.preventDefault();
        this.add();
      }
    });
  }

  setDataset(name) {
    this.dataset = name;
    this.marks = [];
    this.render();
    this.load();
  }

  async call(method, body, query = '') {
    const r = await fetch(`api/bookmarks?dataset=${encodeURIComponent(this.dataset)}${query}`, {
      method, credentials: 'same-origin', headers: body ? { 'Content-Type': 'application/json' } : {}, body: body ? JSON.stringify(body) : undefined,
    });
    const answer = await r.json().catch(() => ({}));
    if (!r.ok) throw new Error(answer.error?.message || `HTTP ${r.status}`);
    if (answer.dataset === this.dataset) this.marks = answer.bookmarks || [];
    this.render();
  }

  async load() {
    if (!this.dataset) return;
    await this.call('GET').catch((e) => this.say(`bookmarks: ${e.message}`));
  }

  async add() {
    const v = this.view();
    const name = this.el.name.value.trim() || `view ${this.marks.length + 1}`;
    if (!v) return;
    try {
      // As a link has it (share.js): its numbers come back exactly, through any JSON parser.
      await this.call('POST', { dataset: this.dataset, name, view: encodeView(v) });
      this.el.name.value = '';
      this.say(`saved "${name}"`);
    } catch (e) {
      this.say(`not saved: ${e.message}`);
    }
  }

  async remove(name) {
    await this.call('DELETE', null, `&name=${encodeURIComponent(name)}`).catch((e) => this.say(`not deleted: ${e.message}`));
  }

  render() {
    this.el.list.replaceChildren(...this.marks.map((m) => {
      const row = document.createElement('div');
      row.className = 'row';
      const go = Object.assign(document.createElement('button'), { type: 'button', textContent: m.name, className: 'go' });
      go.dataset.name = m.name;
      go.addEventListener('click', () => {
        this.showView(viewOf(m));
        this.say(`showing "${m.name}"`);
      });
      const del = Object.assign(document.createElement('button'), { type: 'button', textContent: '×', title: `delete "${m.name}"` });
      del.setAttribute('aria-label', `delete ${m.name}`);
      del.addEventListener('click', () => this.remove(m.name));
      row.append(go, del);
      return row;
    }));
  }

  say(text) {
    this.el.status.textContent = text;
  }

  snapshot() {
    return this.marks.map((m) => ({ name: m.name, view: viewOf(m) }));
  }
}
