// Fitting at reduced resolution (the paper fits at about a fifth of the photos' resolution): a
// scene whose cameras, photos and masks are all reduced by an integer factor K.
#ifndef IVORY_DATA_DOWNSAMPLE_H_
#define IVORY_DATA_DOWNSAMPLE_H_

#include <string>

#include "data/image.h"
#include "data/scene.h"

namespace ivory {

// Every camera's width/height become floor(w/K), floor(h/K) (the last w mod K columns and
// h mod K rows are dropped) and fx, fy, cx, cy are divided by K: pixel (i, j) covers
// [i, i+1) x [j, j+1), so continuous image coordinates simply scale by 1/K. Loaded photos are
// box-filtered (mean over each KxK block); a low-resolution mask pixel is valid only where all
// K² source pixels are valid, so no background leaks into a fit. Masks come out one-channel 1/0;
// an absent mask stays absent (every pixel valid). Photos that are not loaded stay empty. K = 1
// returns an identical copy. Returns false with *error when K < 1, when a camera would get no
// pixels, or when a loaded photo or mask does not have its camera's resolution. `out` may be
// `&in`'s own object only through a copy: it is written after everything was checked.
bool DownsampleScene(const Scene& in, int k, Scene* out, std::string* error);

// Mean over KxK blocks, dropping the remainder rows and columns; every channel. K >= 1, and the
// image must be at least KxK. A box-filtered OpenImageIO resize: the mean to float rounding.
Image BoxDownsample(const Image& image, int k);

// One-channel mask: 1 where every source pixel of the KxK block has a nonzero first channel.
Image ConservativeMaskDownsample(const Image& mask, int k);

}  // namespace ivory

#endif  // IVORY_DATA_DOWNSAMPLE_H_
