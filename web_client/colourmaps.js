// The colour maps the server shades a column with (renderer/view/ColourMaps.cpp,
// renderer/shaders/colour_maps.glsl): the same tables, so the legend shows what the picture does.
const VIRIDIS = [
  [0.2777273272234177, 0.005407344544966578, 0.3340998053353061], [0.1050930431085774, 1.404613529898575, 1.384590162594685],
  [-0.3308618287255563, 0.214847559468213, 0.09509516302823659], [-4.634230498983486, -5.799100973351585, -19.33244095627987],
  [6.228269936347081, 14.17993336680509, 56.69055260068105], [4.776384997670288, -13.74514537774601, -65.35303263337234],
  [-5.435455855934631, 4.645852612178535, 26.3124352495832],
];
const COOLWARM = [[0.230, 0.299, 0.754], [0.552, 0.690, 0.996], [0.865, 0.865, 0.865], [0.958, 0.604, 0.482], [0.706, 0.016, 0.150]];
export const CATEGORICAL = [0x4e79a7, 0xf28e2b, 0xe15759, 0x76b7b2, 0x59a14f, 0xedc948, 0xb07aa1, 0xff9da7, 0x9c755f, 0xbab0ac];
export const MAPS = ['viridis', 'coolwarm', 'categorical'];

const clamp01 = (t) => Math.min(1, Math.max(0, t));

function viridis(t) {
  let c = VIRIDIS[6];
  for (let k = 5; k >= 0; k--) c = c.map((v, i) => VIRIDIS[k][i] + t * v);
  return c;
}

function coolwarm(t) {
  const x = clamp01(t) * 4, i = Math.min(Math.floor(x), 3), f = x - i;
  return COOLWARM[i].map((a, k) => a + (COOLWARM[i + 1][k] - a) * f);
}

// [r, g, b] in 0..1 of `value` over [lo, hi] (as the server's colourOf).
export function colourOf(map, value, lo, hi) {
  if (!Number.isFinite(value)) return [0.5, 0.5, 0.5];
  if (map === 'categorical') {
    const k = ((Math.floor(value) % 10) + 10) % 10, c = CATEGORICAL[k];
    return [(c >> 16) & 255, (c >> 8) & 255, c & 255].map((v) => v / 255);
  }
  const t = hi > lo ? clamp01((value - lo) / (hi - lo)) : 0.5;
  return map === 'coolwarm' ? coolwarm(t) : viridis(t);
}

export const cssOf = (rgb) => `rgb(${rgb.map((v) => Math.round(clamp01(v) * 255)).join(',')})`;
