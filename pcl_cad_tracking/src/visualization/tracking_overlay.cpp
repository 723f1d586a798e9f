#include <pcl/cad_tracking/visualization/tracking_overlay.h>

#include "pixel_text.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace {

constexpr int kBarMarginPx = 80; // bar 14 px, then labels of up to 6 glyphs of 8 px
constexpr int kBarLeftPx = 6;
constexpr int kBarWidthPx = 14;
constexpr int kGlyphScale = 2; // 3 x 5 glyphs drawn 6 x 10 pixels (drawPixelText)

void
checkSizes(const DepthFrame& raw_depth, const DepthFrame& model_depth, const char* who)
{
  if (raw_depth.width != model_depth.width || raw_depth.height != model_depth.height || raw_depth.width <= 0 ||
      raw_depth.height <= 0)
    throw std::invalid_argument(std::string(who) + ": the raw frame is " + std::to_string(raw_depth.width) + " x " +
                                std::to_string(raw_depth.height) + ", the model's render " +
                                std::to_string(model_depth.width) + " x " + std::to_string(model_depth.height));
}

std::string
formatRange(double value_mm)
{
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value_mm);
  return text;
}

/** 1, 2 or 5 times a power of ten at or above `value`. */
double
niceCeiling(double value)
{
  const double decade = std::pow(10.0, std::floor(std::log10(value)));
  for (const double step : {1.0, 2.0, 5.0, 10.0})
    if (step * decade >= value * (1.0 - 1e-12))
      return step * decade;
  return 10.0 * decade;
}

} // namespace

int
residualColourBarWidthPx()
{
  return kBarMarginPx;
}

void
residualColour(double residual_mm, double range_mm, std::uint8_t rgb[3])
{
  // Blue (-range) through white (0) to red (+range), linear in each half: the sign reads at a glance and the
  // magnitude by how saturated the colour is.
  const double t = std::clamp(residual_mm / range_mm, -1.0, 1.0);
  const auto fade = static_cast<std::uint8_t>(std::lround(255.0 * (1.0 - std::abs(t))));
  if (t >= 0.0) {
    rgb[0] = 255;
    rgb[1] = fade;
    rgb[2] = fade;
  } else {
    rgb[0] = fade;
    rgb[1] = fade;
    rgb[2] = 255;
  }
}

RgbImage
trackingOverlay(const DepthFrame& raw_depth, const DepthFrame& model_depth, const TrackingOverlayOptions& options)
{
  checkSizes(raw_depth, model_depth, "trackingOverlay");
  RgbImage image = falseColourDepth(raw_depth);
  const int w = model_depth.width, h = model_depth.height;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = model_depth.at(u, v);
      if (!std::isfinite(z))
        continue;
      bool outline = false, edge = false;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int n = 0; n < 4; ++n) {
        const int x = u + du[n], y = v + dv[n];
        const float neighbour = x >= 0 && x < w && y >= 0 && y < h ? model_depth.at(x, y)
                                                                   : std::numeric_limits<float>::quiet_NaN();
        if (!std::isfinite(neighbour))
          outline = true;
        // The nearer side of a step draws it, so that an edge is one pixel wide and lies on the occluding surface.
        else if (neighbour - z > options.depth_edge_m)
          edge = true;
      }
      if (outline)
        image.set(u, v, 255, 255, 255);
      else if (edge)
        image.set(u, v, 255, 0, 255);
    }
  return image;
}

void
objectOverlayColour(std::size_t object, std::uint8_t rgb[3])
{
  static constexpr std::uint8_t kPalette[7][3] = {{255, 255, 255}, {255, 40, 40},   {255, 0, 255}, {255, 150, 0},
                                                  {0, 255, 255},   {255, 150, 200}, {150, 255, 100}};
  const std::uint8_t* colour = kPalette[object % 7];
  rgb[0] = colour[0];
  rgb[1] = colour[1];
  rgb[2] = colour[2];
}

RgbImage
trackingOverlay(const DepthFrame& raw_depth, const DepthFrame& model_depth, const ObjectIdImage& ids,
                std::size_t num_objects, const TrackingOverlayOptions& options)
{
  checkSizes(raw_depth, model_depth, "trackingOverlay");
  if (ids.width != model_depth.width || ids.height != model_depth.height || ids.id.size() != model_depth.depth_m.size())
    throw std::invalid_argument("trackingOverlay: the id image is " + std::to_string(ids.width) + " x " +
                                std::to_string(ids.height) + ", the render " + std::to_string(model_depth.width) +
                                " x " + std::to_string(model_depth.height));
  RgbImage image = falseColourDepth(raw_depth);
  const int w = model_depth.width, h = model_depth.height;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = model_depth.at(u, v);
      const std::uint16_t id = ids.at(u, v);
      if (!std::isfinite(z) || id >= num_objects)
        continue;
      bool outline = false, edge = false;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int n = 0; n < 4; ++n) {
        const int x = u + du[n], y = v + dv[n];
        if (x < 0 || x >= w || y < 0 || y >= h || ids.at(x, y) != id || !std::isfinite(model_depth.at(x, y)))
          outline = true;
        else if (model_depth.at(x, y) - z > options.depth_edge_m)
          edge = true;
      }
      if (!outline && !edge)
        continue;
      std::uint8_t rgb[3];
      objectOverlayColour(id, rgb);
      if (edge && !outline)
        for (std::uint8_t& channel : rgb)
          channel = static_cast<std::uint8_t>(channel / 2);
      image.set(u, v, rgb[0], rgb[1], rgb[2]);
    }
  return image;
}

RgbImage
signedResidualImage(const DepthFrame& raw_depth, const DepthFrame& model_depth, double& range_mm,
                    const TrackingOverlayOptions& options)
{
  checkSizes(raw_depth, model_depth, "signedResidualImage");
  const int w = raw_depth.width, h = raw_depth.height;
  range_mm = options.residual_range_mm;
  if (!(range_mm > 0.0)) {
    std::vector<double> magnitudes_mm;
    for (std::size_t i = 0; i < raw_depth.depth_m.size(); ++i)
      if (std::isfinite(raw_depth.depth_m[i]) && std::isfinite(model_depth.depth_m[i]))
        magnitudes_mm.push_back(std::abs(raw_depth.depth_m[i] - model_depth.depth_m[i]) * 1000.0);
    double p95_mm = 0.0;
    if (!magnitudes_mm.empty()) {
      const auto at = magnitudes_mm.begin() + static_cast<std::ptrdiff_t>(magnitudes_mm.size() * 95 / 100);
      std::nth_element(magnitudes_mm.begin(), at, magnitudes_mm.end());
      p95_mm = *at;
    }
    range_mm = niceCeiling(std::max(p95_mm, 0.1));
  }

  RgbImage image(w + kBarMarginPx, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float raw = raw_depth.at(u, v), model = model_depth.at(u, v);
      if (std::isfinite(raw) && std::isfinite(model)) {
        std::uint8_t rgb[3];
        residualColour((static_cast<double>(raw) - model) * 1000.0, range_mm, rgb);
        image.set(u, v, rgb[0], rgb[1], rgb[2]);
      } else if (std::isfinite(raw)) {
        image.set(u, v, 96, 96, 96);
      }
    }

  // The bar: +range at the top, -range at the bottom, labelled at both ends and at zero.
  const int top = 12, bottom = std::max(top + 1, h - 24);
  for (int v = top; v <= bottom; ++v) {
    const double residual_mm = range_mm * (1.0 - 2.0 * (v - top) / static_cast<double>(bottom - top));
    std::uint8_t rgb[3];
    residualColour(residual_mm, range_mm, rgb);
    for (int u = 0; u < kBarWidthPx; ++u)
      image.set(w + kBarLeftPx + u, v, rgb[0], rgb[1], rgb[2]);
  }
  const int label_u = w + kBarLeftPx + kBarWidthPx + 4;
  if (bottom - top >= 40) {
    drawPixelText(image, label_u, top, "+" + formatRange(range_mm), kGlyphScale, 255, 255, 255);
    drawPixelText(image, label_u, (top + bottom) / 2 - 5, "0", kGlyphScale, 255, 255, 255);
    drawPixelText(image, label_u, bottom - 10, "-" + formatRange(range_mm), kGlyphScale, 255, 255, 255);
    drawPixelText(image, w + kBarLeftPx, bottom + 6, "MM", kGlyphScale, 255, 255, 255);
  }
  return image;
}

} // namespace cad_tracking
} // namespace pcl
