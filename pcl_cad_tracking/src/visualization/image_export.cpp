#include <pcl/cad_tracking/visualization/image_export.h>

#include "pixel_text.h"

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

/** Control points of a viridis-like ramp; perceptually ordered, so equal depth steps look like equal colour steps. */
constexpr std::array<std::array<double, 3>, 6> kRamp = {{{0.267, 0.005, 0.329},
                                                         {0.254, 0.265, 0.530},
                                                         {0.164, 0.471, 0.558},
                                                         {0.135, 0.659, 0.518},
                                                         {0.478, 0.821, 0.318},
                                                         {0.993, 0.906, 0.144}}};

/** The ramp's colour at `fraction` in [0, 1] (clamped). */
std::array<std::uint8_t, 3>
rampColour(double fraction)
{
  const double t = std::clamp(fraction, 0.0, 1.0) * static_cast<double>(kRamp.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(t), kRamp.size() - 2);
  const double f = t - static_cast<double>(i);
  std::array<std::uint8_t, 3> colour;
  for (int c = 0; c < 3; ++c)
    colour[c] = static_cast<std::uint8_t>(std::lround(255.0 * ((1.0 - f) * kRamp[i][c] + f * kRamp[i + 1][c])));
  return colour;
}

} // namespace

RgbImage
falseColourDepth(const DepthFrame& depth, double min_depth_m, double max_depth_m)
{
  if (!(min_depth_m < max_depth_m)) {
    std::vector<float> valid;
    for (const float z : depth.depth_m)
      if (std::isfinite(z))
        valid.push_back(z);
    if (valid.empty()) {
      min_depth_m = 0.0;
      max_depth_m = 1.0;
    } else {
      std::sort(valid.begin(), valid.end());
      min_depth_m = valid[valid.size() / 100];
      max_depth_m = valid[valid.size() - 1 - valid.size() / 100];
      if (!(max_depth_m > min_depth_m))
        max_depth_m = min_depth_m + 1e-3;
    }
  }
  RgbImage image(depth.width, depth.height);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!std::isfinite(z))
        continue;
      const std::array<std::uint8_t, 3> colour = rampColour((z - min_depth_m) / (max_depth_m - min_depth_m));
      image.set(u, v, colour[0], colour[1], colour[2]);
    }
  return image;
}

RgbImage
addDepthColourBar(const RgbImage& image, double min_depth_m, double max_depth_m)
{
  if (image.width <= 0 || image.height < 2 * kColourBarMarginPx + 2 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw std::invalid_argument("addDepthColourBar: the image is empty, malformed or less than " +
                                std::to_string(2 * kColourBarMarginPx + 2) + " px high");
  if (!std::isfinite(min_depth_m) || !std::isfinite(max_depth_m) || !(min_depth_m < max_depth_m))
    throw std::invalid_argument("addDepthColourBar: the range must be finite and increasing");
  RgbImage result(image.width + kColourBarPanelWidthPx, image.height);
  std::fill(result.rgb.begin(), result.rgb.end(), std::uint8_t{255});
  for (int v = 0; v < image.height; ++v)
    std::copy_n(&image.rgb[static_cast<std::size_t>(v) * image.width * 3], static_cast<std::size_t>(image.width) * 3,
                &result.rgb[static_cast<std::size_t>(v) * result.width * 3]);
  const int top = kColourBarMarginPx, bottom = image.height - 1 - kColourBarMarginPx;
  for (int v = top; v <= bottom; ++v) {
    // Far at the top, near at the bottom.
    const std::array<std::uint8_t, 3> colour = rampColour(static_cast<double>(bottom - v) / (bottom - top));
    for (int u = image.width + 8; u < image.width + 24; ++u)
      result.set(u, v, colour[0], colour[1], colour[2]);
  }
  const auto label = [](double depth_m) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.3f m", depth_m);
    return std::string(text);
  };
  const int scale = image.height >= 200 ? 2 : 1;
  drawPixelText(result, image.width + 28, top, label(max_depth_m), scale, 0, 0, 0);
  drawPixelText(result, image.width + 28, bottom + 1 - 5 * scale, label(min_depth_m), scale, 0, 0, 0);
  return result;
}

void
saveRgbPng(const std::string& path, const RgbImage& image)
{
  if (image.width <= 0 || image.height <= 0)
    throw std::runtime_error(path + ": cannot write an empty image");
  {
    // vtkPNGWriter reports an unwritable path only through VTK's error stream; check it here to give a clear error.
    std::ofstream probe(path, std::ios::binary);
    if (!probe)
      throw std::runtime_error(path + ": cannot open for writing");
  }
  vtkNew<vtkImageData> data;
  data->SetDimensions(image.width, image.height, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* scalars = static_cast<std::uint8_t*>(data->GetScalarPointer());
  // VTK images start at the bottom row.
  for (int v = 0; v < image.height; ++v)
    std::copy_n(&image.rgb[static_cast<std::size_t>(v) * image.width * 3], static_cast<std::size_t>(image.width) * 3,
                scalars + static_cast<std::size_t>(image.height - 1 - v) * image.width * 3);
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputData(data);
  writer->Write();
  if (writer->GetErrorCode() != 0)
    throw std::runtime_error(path + ": PNG write failed");
}

namespace {

/** The 3 x 5 glyphs, one row of 3 bits per entry (high bit leftmost), top row first; blank for other characters. */
std::array<std::uint8_t, 5>
glyph(char character)
{
  switch (character) {
  case '0':
    return {7, 5, 5, 5, 7};
  case '1':
    return {2, 6, 2, 2, 7};
  case '2':
    return {7, 1, 7, 4, 7};
  case '3':
    return {7, 1, 7, 1, 7};
  case '4':
    return {5, 5, 7, 1, 1};
  case '5':
    return {7, 4, 7, 1, 7};
  case '6':
    return {7, 4, 7, 5, 7};
  case '7':
    return {7, 1, 1, 1, 1};
  case '8':
    return {7, 5, 7, 5, 7};
  case '9':
    return {7, 5, 7, 1, 7};
  case '.':
    return {0, 0, 0, 0, 2};
  case '-':
    return {0, 0, 7, 0, 0};
  case '+':
    return {0, 2, 7, 2, 0};
  case 'm':
    return {0, 6, 7, 5, 5};
  case 'M':
    return {5, 7, 7, 5, 5};
  default:
    return {0, 0, 0, 0, 0};
  }
}

} // namespace

void
drawPixelText(RgbImage& image, int u, int v, const std::string& text, int scale, std::uint8_t r, std::uint8_t g,
              std::uint8_t b)
{
  for (std::size_t k = 0; k < text.size(); ++k) {
    const std::array<std::uint8_t, 5> rows = glyph(text[k]);
    const int left = u + static_cast<int>(k) * 4 * scale;
    for (int row = 0; row < 5; ++row)
      for (int column = 0; column < 3; ++column) {
        if (((rows[static_cast<std::size_t>(row)] >> (2 - column)) & 1) == 0)
          continue;
        for (int dv = 0; dv < scale; ++dv)
          for (int du = 0; du < scale; ++du) {
            const int x = left + column * scale + du, y = v + row * scale + dv;
            if (x >= 0 && x < image.width && y >= 0 && y < image.height)
              image.set(x, y, r, g, b);
          }
      }
  }
}

} // namespace cad_tracking
} // namespace pcl
