// The timeline: a slider over the data set's timesteps labelled with the simulation's own step
// numbers (or times), play/pause, step buttons, loop, speed, and "follow latest" for a file still
// being written. Playback asks for the next timestep only once the frame of the current one has
// been shown, so it runs as fast as the speed asks and rendering allows, never ahead of it; the
// server is told that it plays (and which way) so it reads the next timesteps ahead.

const SPEEDS = [1, 2, 5, 10, 15, 24, 30, 60, 0]; // timesteps a second; 0: as fast as frames come

export class Timeline {
  // `el`: the panel's elements by role; `onChange({timestep, playing, playDirection, loop})`.
  constructor(el, onChange) {
    this.el = el;
    this.onChange = onChange;
    this.count = 1;
    this.steps = [];
    this.times = [];
    this.wanted = 0;
    this.shown = 0;
    this.playing = false;
    this.loop = true;
    this.follow = false;
    this.speed = 10;
    this.lastAdvance = 0;
    this.loadingSince = null;
    this.failed = null;
    el.speed.replaceChildren(...SPEEDS.map((s) => new Option(s ? `${s}/s` : 'max', String(s))));
    el.speed.value = String(this.speed);
    el.slider.addEventListener('input', () => this.go(Number(el.slider.value)));
    el.play.addEventListener('click', () => this.setPlaying(!this.playing));
    el.back.addEventListener('click', () => this.step(-1));
    el.forward.addEventListener('click', () => this.step(1));
    el.first.addEventListener('click', () => this.go(0));
    el.last.addEventListener('click', () => this.go(this.count - 1));
    el.loop.addEventListener('change', () => {
      this.loop = el.loop.checked;
      this.send();
    });
    el.follow.addEventListener('change', () => {
      this.follow = el.follow.checked;
      if (this.follow) this.go(this.count - 1);
    });
    el.speed.addEventListener('change', () => (this.speed = Number(el.speed.value)));
    const tick = (now) => {
      this.advance(now);
      this.drawState(now);
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  // A data set chosen (or told again after it grew): its timesteps and labels.
  setDataset(d, keepPosition = false) {
    const grew = keepPosition && (d.timesteps || 1) > this.count;
    this.count = Math.max(1, d.timesteps || 1);
    this.steps = d.steps || [];
    this.times = d.times || [];
    this.el.slider.max = String(this.count - 1);
    this.el.follow.parentElement.hidden = !d.following;
    this.el.root.hidden = this.count <= 1 && !d.following;
    this.el.error.textContent = d.error ? `data set: ${d.error}` : '';
    if (!keepPosition) {
      this.wanted = this.shown = 0;
      this.failed = null;
      this.showPlaying(false);
    }
    if (grew && this.follow) this.go(this.count - 1);
    this.drawLabels();
  }

  // The label of timestep i: the file's step number (and time), else its index.
  label(i) {
    const parts = [];
    if (this.steps.length === this.count) parts.push(`step ${this.steps[i]}`);
    if (this.times.length === this.count) parts.push(`t ${Number(this.times[i]).toPrecision(6)}`);
    if (!parts.length) parts.push(`timestep ${i}`);
    return `${parts.join(', ')} (${i + 1}/${this.count})`;
  }

  // A frame of timestep t was shown.
  frameShown(t) {
    this.shown = t;
    if (t === this.wanted) {
      this.loadingSince = null;
      this.failed = null;
    }
    this.drawLabels();
  }

  // The server's {"type":"timestep"} message: loading, or failed with why.
  serverState(m) {
    if (m.timestep !== this.wanted) return;
    if (m.state === 'failed') {
      this.failed = m.message;
      this.setPlaying(false);
    } else if (this.loadingSince === null) this.loadingSince = performance.now();
  }

  go(t) {
    t = Math.max(0, Math.min(this.count - 1, t));
    if (t !== this.count - 1 && this.follow && !this.playing) {
      this.follow = false; // moving back from the newest stops following it
      this.el.follow.checked = false;
    }
    this.wanted = t;
    this.failed = null;
    this.loadingSince = t === this.shown ? null : performance.now();
    this.send();
    this.drawLabels();
  }

  step(direction) {
    this.setPlaying(false);
    this.go(this.next(direction) ?? this.wanted);
  }

  next(direction) {
    const t = this.wanted + direction;
    if (t >= 0 && t < this.count) return t;
    return this.loop ? (t + this.count) % this.count : null;
  }

  setPlaying(playing) {
    if (playing && this.count <= 1) return;
    this.showPlaying(playing);
    this.lastAdvance = 0;
    this.send();
  }

  showPlaying(playing) {
    this.playing = playing;
    this.el.play.textContent = playing ? '❚❚' : '▶';
    this.el.play.setAttribute('aria-label', playing ? 'pause' : 'play');
  }

  // Playing: the next timestep once the wanted one is on screen and its time is up.
  advance(now) {
    if (!this.playing || this.shown !== this.wanted) return;
    if (this.speed && now - this.lastAdvance < 1000 / this.speed) return;
    const t = this.next(1);
    if (t === null) {
      this.setPlaying(false);
      return;
    }
    this.lastAdvance = now;
    this.go(t);
  }

  send() {
    this.onChange({ timestep: this.wanted, playing: this.playing, playDirection: 1, loop: this.loop });
  }

  drawLabels() {
    this.el.slider.value = String(this.wanted);
    this.el.label.textContent = this.label(this.wanted);
  }

  drawState(now) {
    // "loading" only when it lasts (a prefetched timestep shows within a frame).
    let text = '';
    if (this.failed) text = `cannot show ${this.label(this.wanted)}: ${this.failed}`;
    else if (this.loadingSince !== null && now - this.loadingSince > 150) text = `loading… showing ${this.label(this.shown)}`;
    if (this.el.state.textContent !== text) this.el.state.textContent = text;
    this.el.state.classList.toggle('error', !!this.failed);
  }

  // What tests read (tests/browser).
  snapshot() {
    return { wanted: this.wanted, shown: this.shown, playing: this.playing, count: this.count, follow: this.follow, label: this.el.label.textContent,
      state: this.el.state.textContent };
  }
}
