// The movie panel: an orbit of the current view (a whole turn about its up axis) or the
// trajectory played with the camera held, at a size and frame rate, rendered by the server as a
// job (POST /api/jobs) with the view state the page shows; a progress bar while it runs, then the
// MP4 (H.264) and the frames as a tar to download.

export class MoviePanel {
  // `el`: { path, seconds, fps, size, start, cancel, progress, status }; `view()`: the view
  // state (as saving a picture takes it) and `dataset()`: the data set's description.
  // `bookmarks()`: the data set's bookmarks (name, view), for a path through them.
  constructor(el, view, dataset, bookmarks) {
    this.el = el;
    this.view = view;
    this.dataset = dataset;
    this.bookmarks = bookmarks;
    this.job = null; // the last status the server gave
    this.timer = null;
    el.start.addEventListener('click', () => this.start());
    el.cancel.addEventListener('click', () => this.cancel());
  }

  // The job's camera path: a closed orbit from the view, the timesteps with the view held, or a
  // smooth flight through the bookmarks' cameras (and timesteps), evenly spaced in time.
  path(v, seconds) {
    const cam = v.camera;
    if (this.el.path.value === 'bookmarks') {
      const marks = this.bookmarks().filter((m) => m.view?.camera);
      if (marks.length < 2) throw new Error('a path through the bookmarks needs two of them');
      const keyframes = marks.map((m, i) => {
        const c = m.view.camera;
        const key = { time: (seconds * i) / (marks.length - 1), eye: c.eye, target: c.target, up: c.up || [0, 1, 0], fov: c.fov || 30 };
        if (Number.isInteger(m.view.timestep)) key.timestep = m.view.timestep;
        return key;
      });
      return { keyframes };
    }
    if (this.el.path.value === 'timesteps') {
      const last = Math.max(0, (this.dataset()?.timesteps || 1) - 1);
      const key = (time, timestep) => ({ time, eye: cam.eye, target: cam.target, up: cam.up, fov: cam.fov, timestep });
      return { keyframes: [key(0, 0), key(seconds, last)], interpolation: 'linear' };
    }
    return { orbit: { eye: cam.eye, target: cam.target, axis: cam.up, degrees: 360, duration: seconds, fov: cam.fov } };
  }

  async start() {
    const v = this.view();
    if (!v) return;
    const seconds = Math.min(Math.max(Number(this.el.seconds.value) || 8, 0.5), 600);
    const fps = Number(this.el.fps.value) || 24;
    const [w, h] = this.el.size.value === 'view' ? [v.width, v.height] : this.el.size.value.split('x').map(Number);
    let path;
    try {
      path = this.path(v, seconds);
    } catch (e) {
      this.show(e.message);
      return;
    }
    const body = {
      dataset: v.dataset, path, fps, width: w, height: h, format: 'png', movie: 'mp4',
      colourBy: v.colourBy, colourMap: v.colourMap, colourRange: v.colourRange, hiddenTypes: v.hiddenTypes, clip: v.clip, look: v.look, outline: v.outline,
      ambientOcclusion: v.ambientOcclusion !== 'off',
    };
    this.el.start.disabled = true;
    this.show('starting…');
    try {
      const r = await fetch('api/jobs', { method: 'POST', credentials: 'same-origin', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
      const st = await r.json().catch(() => ({}));
      if (!r.ok) throw new Error(st.error?.message || `HTTP ${r.status}`);
      this.track(st);
    } catch (e) {
      this.show(`not started: ${e.message}`);
      this.el.start.disabled = false;
    }
  }

  track(st) {
    this.job = st;
    this.render();
    clearTimeout(this.timer);
    if (st.state === 'queued' || st.state === 'running') {
      this.timer = setTimeout(async () => {
        try {
          const r = await fetch(`api/jobs/${st.id}`, { credentials: 'same-origin' });
          if (r.ok) this.track(await r.json());
          else this.show(`lost the job: HTTP ${r.status}`);
        } catch (e) {
          this.timer = setTimeout(() => this.track(st), 1000); // the server is busy or restarting
        }
      }, 500);
    } else this.el.start.disabled = false;
  }

  async cancel() {
    if (!this.job) return;
    await fetch(`api/jobs/${this.job.id}`, { method: 'DELETE', credentials: 'same-origin' }).catch(() => {});
  }

  render() {
    const st = this.job;
    const running = st.state === 'queued' || st.state === 'running';
    this.el.progress.hidden = !running && st.state !== 'done';
    this.el.progress.value = st.progress || 0;
    this.el.cancel.hidden = !running;
    if (running) {
      const left = st.seconds_left === null || st.seconds_left === undefined ? '' : `, about ${Math.ceil(st.seconds_left)} s left`;
      this.show(st.state === 'queued' ? 'waiting for the renderer…' : `frame ${st.frames_done} of ${st.frames}${left}`);
    } else if (st.state === 'done') {
      const a = (href, text, name) => Object.assign(document.createElement('a'), { href, textContent: text, download: name });
      this.el.status.replaceChildren(`${st.frames} frames: `, a(`api/jobs/${st.id}/movie.mp4`, 'MP4', `${st.dataset}-${st.id}.mp4`), ' · ',
        a(`api/jobs/${st.id}/archive`, 'frames (tar)', `${st.dataset}-${st.id}.tar`));
    } else this.show(`${st.state}${st.error ? `: ${st.error}` : ''}`);
  }

  show(text) {
    this.el.status.textContent = text;
  }

  snapshot() {
    return this.job ? { ...this.job } : null;
  }
}
