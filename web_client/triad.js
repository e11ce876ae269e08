// The axes triad: x, y and z as the current camera sees them (red, green, blue), drawn by the
// page in a corner of the view, so it turns with every drag at no cost to the server. It is
// the page's, not the picture's: saved pictures and movies do not carry it.
import { frame, dot } from './camera.js';

const AXES = [
  { name: 'x', dir: [1, 0, 0], colour: '#f55' },
  { name: 'y', dir: [0, 1, 0], colour: '#5d5' },
  { name: 'z', dir: [0, 0, 1], colour: '#58f' },
];

export class Triad {
  constructor(canvas) {
    this.canvas = canvas;
    this.last = '';
  }

  // Redraws for `camera` when it changed since the last call.
  draw(camera) {
    if (!camera) return;
    const key = JSON.stringify([camera.eye, camera.target, camera.up]);
    if (key === this.last) return;
    this.last = key;
    const { right, up, forward } = frame(camera);
    const g = this.canvas.getContext('2d');
    const w = this.canvas.width, h = this.canvas.height, r = Math.min(w, h) * 0.36;
    g.clearRect(0, 0, w, h);
    g.lineWidth = 2;
    g.font = `${Math.round(r * 0.45)}px system-ui, sans-serif`;
    g.textAlign = 'center';
    g.textBaseline = 'middle';
    // Farthest first, so the axis pointing at the viewer is drawn over the others.
    const placed = AXES.map((a) => ({ ...a, x: dot(a.dir, right), y: dot(a.dir, up), depth: dot(a.dir, forward) })).sort((a, b) => b.depth - a.depth);
    for (const a of placed) {
      const x = w / 2 + a.x * r, y = h / 2 - a.y * r;
      g.strokeStyle = a.colour;
      g.fillStyle = a.colour;
      g.globalAlpha = a.depth > 0.3 ? 0.55 : 1; // pointing away
      g.beginPath();
      g.moveTo(w / 2, h / 2);
      g.lineTo(x, y);
      g.stroke();
      g.fillText(a.name, w / 2 + a.x * r * 1.3, h / 2 - a.y * r * 1.3);
    }
    g.globalAlpha = 1;
  }

  // The screen directions last drawn (tests): each axis's x and y on the canvas, y up.
  snapshot(camera) {
    const { right, up } = frame(camera);
    return Object.fromEntries(AXES.map((a) => [a.name, [dot(a.dir, right), dot(a.dir, up)]]));
  }
}
