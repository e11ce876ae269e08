// The view state in the page's address, so a copied link reopens the same picture: the data set,
// timestep, camera (numbers written as JavaScript writes them: they read back exactly),
// colouring and hidden types, as URL fragment parameters (the fragment never reaches the server; the access token,
// when the page was opened with one there, is never written back).

const num = (s) => (s === null || s === '' ? NaN : Number(s));
const vec = (s) => {
  const v = (s || '').split(',').map(num);
  return v.length === 3 && v.every(Number.isFinite) ? v : null;
};

export function encodeView(v) {
  const p = new URLSearchParams();
  p.set('dataset', v.dataset);
  p.set('t', String(v.timestep));
  p.set('eye', v.camera.eye.join(','));
  p.set('target', v.camera.target.join(','));
  p.set('up', v.camera.up.join(','));
  p.set('fov', String(v.camera.fov));
  if (v.hiddenTypes?.length) p.set('hide', v.hiddenTypes.map(encodeURIComponent).join(','));
  if (v.colourBy) {
    p.set('colour', v.colourBy);
    p.set('map', v.colourMap);
    if (v.colourRange) p.set('range', v.colourRange.join(','));
  }
  return p.toString();
}

// The view a fragment names, or null; fields it lacks or gets wrong are left out.
export function decodeView(hash) {
  const p = new URLSearchParams(hash.replace(/^#/, ''));
  if (!p.has('dataset')) return null;
  const v = { dataset: p.get('dataset') };
  const t = num(p.get('t'));
  if (Number.isInteger(t) && t >= 0) v.timestep = t;
  const eye = vec(p.get('eye')), target = vec(p.get('target')), up = vec(p.get('up')) || [0, 1, 0], fov = num(p.get('fov'));
  if (eye && target) v.camera = { eye, target, up, fov: fov > 0 && fov < 180 ? fov : 30 };
  if (p.get('hide')) v.hiddenTypes = p.get('hide').split(',').map(decodeURIComponent);
  if (p.get('colour')) {
    v.colourBy = p.get('colour');
    v.colourMap = p.get('map') || 'viridis';
    const r = (p.get('range') || '').split(',').map(num);
    if (r.length === 2 && r.every(Number.isFinite) && r[0] <= r[1]) v.colourRange = r;
  }
  return v;
}
