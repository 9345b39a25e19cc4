#pragma once
/// Checks that a rendered viewer image is "non-trivial": its size, that it is not uniform, and
/// how many pixels have a given colour.

#include <mrpt/img/CImage.h>
#include <mrpt/img/TColor.h>

#include <cstdint>
#include <set>

namespace evp::gui::test {

/// Pixels of `img` within `tol` (per channel) of `c`, in the rectangle [x0, x1) x [y0, y1)
/// (whole image by default).
inline int CountColour(const mrpt::img::CImage& img, const mrpt::img::TColor& c, int tol = 40,
                       int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = static_cast<int>(img.getWidth());
  if (y1 < 0) y1 = static_cast<int>(img.getHeight());
  const bool bgr = img.getChannelsOrder() == "BGR";
  int n = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const uint8_t* p = img.ptr<uint8_t>(x, y);
      const int r = bgr ? p[2] : p[0], g = p[1], b = bgr ? p[0] : p[2];
      if (std::abs(r - c.R) <= tol && std::abs(g - c.G) <= tol && std::abs(b - c.B) <= tol) ++n;
    }
  }
  return n;
}

/// Number of distinct colours (quantised to 5 bits a channel) in `img`.
inline int DistinctColours(const mrpt::img::CImage& img) {
  std::set<int> colours;
  for (unsigned y = 0; y < img.getHeight(); y += 2) {
    for (unsigned x = 0; x < img.getWidth(); x += 2) {
      const uint8_t* p = img.ptr<uint8_t>(x, y);
      colours.insert((p[0] >> 3) << 10 | (p[1] >> 3) << 5 | (p[2] >> 3));
    }
  }
  return static_cast<int>(colours.size());
}

}  // namespace evp::gui::test
