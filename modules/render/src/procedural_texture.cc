#include "evp/render/procedural_texture.h"

#include <cmath>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "evp/common/options.h"

namespace evp::render {

void ProceduralTextureOptions::Check() const {
  EVP_CONFIG_CHECK(size_px >= 64 && size_px <= 8192, "procedural.size_px must be in [64, 8192]");
  EVP_CONFIG_CHECK(octaves >= 1 && octaves <= 16, "procedural.octaves must be in [1, 16]");
  EVP_CONFIG_CHECK(persistence > 0.0 && persistence <= 1.0,
                   "procedural.persistence must be in (0, 1]");
  EVP_CONFIG_CHECK(row_spacing_px == 0.0 || row_spacing_px >= 2.0,
                   "procedural.row_spacing_px must be 0 (no rows) or >= 2 px");
  EVP_CONFIG_CHECK(row_contrast >= 0.0 && row_contrast <= 1.0,
                   "procedural.row_contrast must be in [0, 1]");
  EVP_CONFIG_CHECK(std::isfinite(row_angle_deg), "procedural.row_angle_deg must be finite");
  EVP_CONFIG_CHECK(noise_contrast_dn >= 0.0 && noise_contrast_dn <= 100.0,
                   "procedural.noise_contrast_dn must be in [0, 100]");
  EVP_CONFIG_CHECK(clutter_per_kpx2 >= 0.0 && clutter_per_kpx2 <= 50.0,
                   "procedural.clutter_per_kpx2 must be in [0, 50]");
  EVP_CONFIG_CHECK(clutter_contrast_dn >= 0.0 && clutter_contrast_dn <= 127.0,
                   "procedural.clutter_contrast_dn must be in [0, 127]");
  EVP_CONFIG_CHECK(clutter_max_radius_px >= 1.0 && clutter_max_radius_px <= 64.0,
                   "procedural.clutter_max_radius_px must be in [1, 64]");
}

namespace {

// Value noise: a random grid of `cells` x `cells` values, smoothly upsampled into `out`
// (size x size; reused across octaves: fresh 36 MB buffers per octave cost more in page faults
// than the interpolation itself).
void NoiseOctave(cv::RNG& rng, int size, int cells, cv::Mat* out) {
  cv::Mat grid(cells + 1, cells + 1, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  if (cells >= size) {
    grid(cv::Rect(0, 0, size, size)).copyTo(*out);
  } else {
    cv::resize(grid, *out, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
  }
}

cv::Mat Field(cv::RNG& rng, const ProceduralTextureOptions& o) {
  const int n = o.size_px;
  cv::Mat sum = cv::Mat::zeros(n, n, CV_32F);
  cv::Mat octave(n, n, CV_32F);
  double amplitude = 1.0, total = 0.0;
  int cells = 2;
  for (int k = 0; k < o.octaves && cells <= n; ++k, cells *= 2) {
    NoiseOctave(rng, n, cells, &octave);
    octave *= amplitude;  // in place, then added: the same roundings as sum += octave * amplitude
    sum += octave;
    total += amplitude;
    amplitude *= o.persistence;
  }
  sum /= total;
  return sum;  // roughly in [-1, 1]
}

}  // namespace

cv::Mat MakeProceduralTexture(const ProceduralTextureOptions& o, bool color) {
  o.Check();
  cv::RNG rng(o.seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull);
  const int n = o.size_px;
  cv::Mat soil = Field(rng, o);
  cv::Mat vegetation = Field(rng, o);

  // Crop rows: a stripe profile across the row direction, its strength varying along the rows
  // (gaps, uneven growth) through the vegetation field.
  cv::Mat rows = cv::Mat::zeros(n, n, CV_32F);
  if (o.row_spacing_px > 0.0) {
    const double a = o.row_angle_deg * M_PI / 180.0;
    const double nx = -std::sin(a), ny = std::cos(a);  // normal to the rows
    auto stripe = [&](double along_normal_px) {
      const double x = 0.5 + 0.5 * std::cos(2.0 * M_PI * along_normal_px / o.row_spacing_px);
      return x * x * x;  // narrow bright rows
    };
    // Rows along an image axis: the stripe depends on one coordinate only, so it is computed
    // once per row (or column) instead of per pixel (the same values: u * nx is zero then).
    std::vector<double> per_column;
    if (ny == 0.0) {
      per_column.resize(n);
      for (int u = 0; u < n; ++u) per_column[u] = stripe(u * nx);
    }
    for (int v = 0; v < n; ++v) {
      float* r = rows.ptr<float>(v);
      const float* g = vegetation.ptr<float>(v);
      const double row_stripe = nx == 0.0 ? stripe(v * ny) : 0.0;
      for (int u = 0; u < n; ++u) {
        const double st = nx == 0.0 ? row_stripe : ny == 0.0 ? per_column[u] : stripe(u * nx + v * ny);
        r[u] = static_cast<float>(st * (0.6 + 0.4 * g[u]));
      }
    }
  }
  const float c = static_cast<float>(o.row_contrast);
  // Soil noise normalised to the requested contrast (averaging octaves shrinks its spread).
  cv::Scalar mean, stddev;
  cv::meanStdDev(soil, mean, stddev);
  const double scale = stddev[0] > 1e-9 ? o.noise_contrast_dn / stddev[0] : 0.0;
  cv::Mat luminance = (soil - mean[0]) * scale * (1.0 - c) + rows * (150.0f * c);
  luminance += 128.0f - 40.0f * c;
  // Clutter: small dark and bright blobs (stones, weeds, clods) give the corners a real field
  // has at the scale a camera at a few metres resolves.
  const int blobs = static_cast<int>(o.clutter_per_kpx2 * n * static_cast<double>(n) / 1000.0);
  for (int k = 0; k < blobs; ++k) {
    const cv::Point2f centre(rng.uniform(0.0f, static_cast<float>(n)),
                             rng.uniform(0.0f, static_cast<float>(n)));
    const float rx = rng.uniform(1.0f, static_cast<float>(o.clutter_max_radius_px));
    const float ry = rng.uniform(1.0f, static_cast<float>(o.clutter_max_radius_px));
    const double value = rng.uniform(-o.clutter_contrast_dn, o.clutter_contrast_dn);
    const cv::RotatedRect blob(centre, cv::Size2f(2 * rx, 2 * ry), rng.uniform(0.0f, 180.0f));
    const cv::Rect box = blob.boundingRect() & cv::Rect(0, 0, n, n);
    if (box.empty()) continue;
    cv::Mat mask = cv::Mat::zeros(box.size(), CV_8U);
    cv::ellipse(mask, cv::RotatedRect(centre - cv::Point2f(box.tl()), blob.size, blob.angle),
                cv::Scalar(255), cv::FILLED, cv::LINE_AA);
    cv::Mat patch = luminance(box);
    cv::Mat add(box.size(), CV_32F, cv::Scalar(value));
    cv::add(patch, add, patch, mask);
  }
  cv::GaussianBlur(luminance, luminance, cv::Size(0, 0), 0.6);

  cv::Mat out;
  if (!color) {
    luminance.convertTo(out, CV_8U);
    return out;
  }
  // Tint: soil brown where rows are weak, green where vegetation is.
  cv::Mat w = rows * 0.8f + (vegetation + 1.0f) * 0.1f;
  cv::Mat b = luminance * 0.80f - w * 20.0f, g = luminance * 0.95f + w * 40.0f,
          r = luminance * 1.05f - w * 25.0f;
  cv::Mat channels[3];
  b.convertTo(channels[0], CV_8U);
  g.convertTo(channels[1], CV_8U);
  r.convertTo(channels[2], CV_8U);
  cv::merge(channels, 3, out);
  return out;
}

}  // namespace evp::render
