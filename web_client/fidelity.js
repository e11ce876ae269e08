// Says whether the picture shown is the full-quality reference's (docs/ACCURACY.md): while the
// camera moves the server sends JPEG or H.264, perhaps at a reduced resolution; glyphs narrower
// than the splat threshold may be splats; positions may be 16-bit. The still that follows a drag says
// "exact" when nothing of that is left.

// What a frame's header says it gives up, in words (empty: the reference's picture).
export function approximations(header) {
  const parts = [];
  if (header.reducedScale) parts.push(`${header.width}×${header.height}, scaled up`);
  if (header.codec === 'jpeg') parts.push('JPEG');
  else if (header.codec === 'h264') parts.push('H.264');
  if (header.splats) parts.push('splats');
  if (header.quantized) parts.push('16-bit positions');
  return parts;
}

export class Fidelity {
  constructor(el) {
    this.el = el;
  }

  frame(header) {
    const parts = approximations(header);
    this.el.hidden = false;
    this.el.classList.toggle('approximate', parts.length > 0);
    this.el.textContent = parts.length ? `approximate: ${parts.join(' · ')}` : 'exact';
    this.el.title = parts.length
      ? 'This picture differs from the full-quality rendering: ' + parts.join(', ') + (header.still ? '.' : '. The still after the camera stops is sharper.')
      : 'Every glyph ray cast at full resolution, sent lossless.';
  }
}
