// Camera math for the page, mirroring protocol/Camera.cpp: a camera is {eye, target, up, fov}
// in world units; orbit turns the eye around the target without flipping over the poles.
export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const length = (a) => Math.hypot(a[0], a[1], a[2]);
export const normalize = (a) => scale(a, 1 / length(a));

// Rodrigues' rotation of v about the unit axis k by angle a.
function rotate(v, k, a) {
  const c = Math.cos(a), s = Math.sin(a);
  return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1 - c)));
}

export function frame(cam) {
  const forward = normalize(sub(cam.target, cam.eye));
  const right = normalize(cross(forward, cam.up));
  const up = cross(right, forward);
  return { forward, right, up };
}

// A view of the whole box {lo, hi} from the direction `from`, as glyphcast's named views.
export function viewOf(bounds, aspect, from = [1, 1, 1], fov = 30) {
  const centre = scale(add(bounds.lo, bounds.hi), 0.5);
  const radius = 0.5 * length(sub(bounds.hi, bounds.lo)) || 1;
  const half = (fov * Math.PI) / 360;
  const fit = Math.min(half, Math.atan(Math.tan(half) * aspect));
  const distance = (radius / Math.sin(fit)) * 1.02;
  const eye = add(centre, scale(normalize(from), distance));
  return { eye, target: centre, up: [0, 1, 0], fov };
}

// Yaw about the camera's up vector, pitch about its right vector (radians).
export function orbit(cam, yaw, pitch) {
  const f = frame(cam);
  let offset = sub(cam.eye, cam.target);
  let up = f.up;
  offset = rotate(offset, f.up, -yaw);
  const right = rotate(f.right, f.up, -yaw);
  offset = rotate(offset, right, -pitch);
  up = rotate(up, right, -pitch);
  return { ...cam, eye: add(cam.target, offset), up };
}

// Moves eye and target together by (dx, dy) in units of the view's height at the target.
export function pan(cam, dx, dy) {
  const f = frame(cam);
  const distance = length(sub(cam.eye, cam.target));
  const height = 2 * distance * Math.tan((cam.fov * Math.PI) / 360);
  const move = add(scale(f.right, -dx * height), scale(f.up, dy * height));
  return { ...cam, eye: add(cam.eye, move), target: add(cam.target, move) };
}

// Towards (factor < 1) or away from (factor > 1) the target.
export function dolly(cam, factor) {
  const offset = sub(cam.eye, cam.target);
  const d = Math.max(length(offset) * factor, 1e-9);
  return { ...cam, eye: add(cam.target, scale(normalize(offset), d)) };
}
