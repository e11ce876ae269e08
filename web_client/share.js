// The view state in the page's address, so a copied link reopens the same picture: the data set,
// timestep, camera (numbers written as JavaScript writes them: they read back exactly),
// colouring, hidden types and their look, clip and shading, as URL fragment parameters (the fragment never reaches the server; the access token,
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
  if (v.clip?.slab) p.set('slab', [v.clip.slab.axis, ...v.clip.slab.range].join(','));
  if (v.clip?.plane) p.set('plane', [...v.clip.plane.normal, v.clip.plane.offset].join(','));
  if (v.clip?.cap) p.set('cap', '1');
  if (v.ambientOcclusion) p.set('ao', v.ambientOcclusion);
  if (v.look) p.set('look', JSON.stringify(v.look));
  if (v.outline) p.set('outline', '1');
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
  const slab = (p.get('slab') || '').split(','), ends = slab.slice(1).map(num);
  const plane = (p.get('plane') || '').split(',').map(num);
  const clip = { cap: p.get('cap') === '1' };
  if (slab.length === 3 && ['x', 'y', 'z'].includes(slab[0]) && ends.every(Number.isFinite) && ends[0] <= ends[1]) clip.slab = { axis: slab[0], range: ends };
  if (plane.length === 4 && plane.every(Number.isFinite) && Math.hypot(plane[0], plane[1], plane[2]) > 0) clip.plane = { normal: plane.slice(0, 3), offset: plane[3] };
  if (clip.slab || clip.plane) v.clip = clip;
  if (['off', 'stills', 'always'].includes(p.get('ao'))) v.ambientOcclusion = p.get('ao');
  v.outline = p.get('outline') === '1';
  try {
    const look = JSON.parse(p.get('look') || 'null');
    if (look && typeof look === 'object' && Number.isFinite(look.radiusScale)) v.look = look;
  } catch (e) {
    // a damaged link: the data's own look
  }
  if (p.get('colour')) {
    v.colourBy = p.get('colour');
    v.colourMap = p.get('map') || 'viridis';
    const r = (p.get('range') || '').split(',').map(num);
    if (r.length === 2 && r.every(Number.isFinite) && r[0] <= r[1]) v.colourRange = r;
  }
  return v;
}
