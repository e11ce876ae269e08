#pragma once

#include "renderer/view/Image.h"

#include <cstdint>

namespace glyphcast::reference {

// How far an image is from a reference of the same size (RGB; alpha ignored).
struct ImageError {
    double psnr = 0;             // dB over RGB; +inf for identical images
    double ssim = 1;             // mean SSIM of the luma over 8 x 8 windows, stride 4 (Wang et al. 2004)
    double differingShare = 0;   // pixels with any channel different, as a share of all
    double visibleShare = 0;     // pixels with a channel more than 3/255 off
    int largest = 0;             // largest channel difference, 0..255
};

// Throws std::invalid_argument when the sizes differ.
ImageError compareToReference(const view::Image& image, const view::Image& reference);

// Bilinear resampling to width x height (pixel centres aligned), as a browser scales a canvas
// image drawn at a lower resolution.
view::Image resizeBilinear(const view::Image& image, int width, int height);

} // namespace glyphcast::reference