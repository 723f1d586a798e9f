#include <pcl/cad_tracking/io/depth_sequence.h> // invertBrownConrady, the castel SR300's lens
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>

#include "../common/chebyshev_distance.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double pi = 3.14159265358979323846;

/** What a random draw is for; part of its hash so that the draws of one pixel are independent. */
enum class Draw : std::uint64_t {
  incidence = 1,
  lateral = 2, // and 3: two Gaussians from one Box-Muller pair
  flying = 4,
  flying_weight = 5,
  hole = 6,
  axial = 7,    // and 8
  edge_band = 9 // and 10
};

std::uint64_t
splitMix64(std::uint64_t x)
{
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/** A uniform draw in [0, 1) that is a pure function of (seed, pixel, purpose): the same frame whatever the thread
 * count or the order pixels are visited in. */
double
uniformDraw(std::uint64_t seed, std::size_t pixel, Draw draw)
{
  const std::uint64_t h =
      splitMix64(seed ^ splitMix64(static_cast<std::uint64_t>(pixel) * 16u + static_cast<std::uint64_t>(draw)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

/** Standard normal draw (Box-Muller over two hashed uniforms). */
double
gaussianDraw(std::uint64_t seed, std::size_t pixel, Draw draw)
{
  const double u1 = 1.0 - uniformDraw(seed, pixel, draw); // (0, 1]
  const double u2 = uniformDraw(seed, pixel, static_cast<Draw>(static_cast<std::uint64_t>(draw) + 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * pi * u2);
}

bool
nonNegativeFinite(double value)
{
  return std::isfinite(value) && value >= 0.0;
}

void
validateModel(const DepthSensorModel& m)
{
  const std::pair<const char*, double> values[] = {{"min_depth_m", m.min_depth_m},
                                                   {"disparity_focal_px", m.disparity_focal_px},
                                                   {"disparity_step_px", m.disparity_step_px},
                                                   {"axial_sigma_constant_m", m.axial_sigma_constant_m},
                                                   {"axial_sigma_quadratic_per_m", m.axial_sigma_quadratic_per_m},
                                                   {"axial_sigma_origin_m", m.axial_sigma_origin_m},
                                                   {"axial_sigma_incidence_m", m.axial_sigma_incidence_m},
                                                   {"disparity_sigma_px", m.disparity_sigma_px},
                                                   {"lateral_sigma_px", m.lateral_sigma_px},
                                                   {"discontinuity_ratio", m.discontinuity_ratio},
                                                   {"flying_pixel_probability", m.flying_pixel_probability},
                                                   {"hole_fraction", m.hole_fraction},
                                                   {"hole_radius_px", m.hole_radius_px},
                                                   {"incidence_dropout_start_deg", m.incidence_dropout_start_deg},
                                                   {"max_incidence_deg", m.max_incidence_deg},
                                                   {"output_step_m", m.output_step_m},
                                                   {"edge_band_decay_px", m.edge_band_decay_px},
                                                   {"edge_band_bias_decay_px", m.edge_band_bias_decay_px},
                                                   {"edge_band_sigma_m", m.edge_band_sigma_m}};
  for (const auto& [name, value] : values)
    if (!nonNegativeFinite(value))
      throw std::invalid_argument("DepthSensorModel '" + m.name + "': " + name + " must be finite and >= 0, not " +
                                  std::to_string(value));
  if (!(m.max_depth_m > m.min_depth_m))
    throw std::invalid_argument("DepthSensorModel '" + m.name + "': max_depth_m must exceed min_depth_m");
  if (!std::isfinite(m.baseline_m) || std::abs(m.baseline_m) > 1.0)
    throw std::invalid_argument("DepthSensorModel '" + m.name + "': baseline_m must be finite and within 1 m");
  if (m.edge_fattening_px < 0 || m.edge_fattening_px > 16)
    throw std::invalid_argument("DepthSensorModel '" + m.name + "': edge_fattening_px must be in [0, 16]");
  if (!std::isfinite(m.edge_band_bias_m) || m.edge_band_decay_px > 64.0)
    throw std::invalid_argument("DepthSensorModel '" + m.name +
                                "': edge_band_bias_m must be finite and edge_band_decay_px at most 64");
  if (m.hole_radius_px > 64.0)
    throw std::invalid_argument("DepthSensorModel '" + m.name + "': hole_radius_px must be at most 64");
  if (m.flying_pixel_probability > 1.0 || m.hole_fraction > 1.0)
    throw std::invalid_argument("DepthSensorModel '" + m.name + "': probabilities must be at most 1");
  if (m.incidence_dropout_start_deg > m.max_incidence_deg)
    throw std::invalid_argument("DepthSensorModel '" + m.name +
                                "': incidence_dropout_start_deg must not exceed max_incidence_deg");
  if ((m.disparity_step_px > 0.0 || m.disparity_sigma_px > 0.0 || m.occlusion_shadows) &&
      (m.baseline_m == 0.0 || !(m.disparity_focal_px > 0.0)))
    throw std::invalid_argument("DepthSensorModel '" + m.name +
                                "': disparity effects and occlusion shadows need a baseline and a disparity focal "
                                "length");
}

/** Two depths are one continuous surface when they differ by at most `ratio` of the nearer one. */
bool
continuous(float a_m, float b_m, double ratio)
{
  return std::isfinite(a_m) && std::isfinite(b_m) && std::abs(a_m - b_m) <= ratio * std::min(a_m, b_m);
}

} // namespace

std::string
toString(DepthSensorPreset preset)
{
  switch (preset) {
  case DepthSensorPreset::ideal:
    return "ideal";
  case DepthSensorPreset::kinect_v1:
    return "kinect_v1";
  case DepthSensorPreset::realsense_d435:
    return "realsense_d435";
  case DepthSensorPreset::sr300:
    return "sr300";
  }
  return "unknown";
}

DepthSensorPreset
parseDepthSensorPreset(const std::string& name)
{
  for (const DepthSensorPreset preset : allDepthSensorPresets())
    if (toString(preset) == name)
      return preset;
  throw std::invalid_argument("unknown depth sensor '" + name + "' (ideal, kinect_v1, realsense_d435 or sr300)");
}

std::vector<DepthSensorPreset>
allDepthSensorPresets()
{
  return {DepthSensorPreset::ideal, DepthSensorPreset::kinect_v1, DepthSensorPreset::realsense_d435,
          DepthSensorPreset::sr300};
}

double
DepthSensorModel::axialSigmaM(double depth_m, double incidence_rad) const
{
  if (disparity_sigma_px > 0.0 && baseline_m != 0.0 && disparity_focal_px > 0.0)
    return depth_m * depth_m * disparity_sigma_px / (disparity_focal_px * std::abs(baseline_m));
  double sigma = axial_sigma_constant_m +
                 axial_sigma_quadratic_per_m * (depth_m - axial_sigma_origin_m) * (depth_m - axial_sigma_origin_m);
  if (axial_sigma_incidence_m > 0.0 && depth_m > 0.0) {
    const double theta = std::min(std::abs(incidence_rad), 0.5 * pi - 1e-3);
    sigma += axial_sigma_incidence_m / std::sqrt(depth_m) * theta * theta / ((0.5 * pi - theta) * (0.5 * pi - theta));
  }
  return sigma;
}

double
DepthSensorModel::quantizationStepM(double depth_m) const
{
  if (!(disparity_step_px > 0.0) || baseline_m == 0.0 || !(disparity_focal_px > 0.0))
    return 0.0;
  return depth_m * depth_m * disparity_step_px / (disparity_focal_px * std::abs(baseline_m));
}

DepthSensorModel
depthSensorModel(DepthSensorPreset preset)
{
  DepthSensorModel m;
  m.name = toString(preset);
  CameraIntrinsics& k = m.intrinsics;
  k.width = 640;
  k.height = 480;
  k.cx = 319.5;
  k.cy = 239.5;
  switch (preset) {
  case DepthSensorPreset::ideal:
    k.fx = k.fy = 525.0;
    break;
  case DepthSensorPreset::kinect_v1:
    // Konolige & Mihelich, "Technical description of Kinect calibration" (ROS, 2011): IR focal length about 580 px,
    // projector 7.5 cm from the IR camera, disparity reported in 1/8 pixel, 9 x 9 correlation window. Nguyen, Izadi
    // & Lovell 2012: axial and lateral noise. Khoshelham & Elberink 2012: range and quantization growing with z^2.
    k.fx = k.fy = 580.0;
    m.min_depth_m = 0.4;
    m.max_depth_m = 4.0;
    m.baseline_m = 0.075;
    m.disparity_focal_px = 580.0;
    m.disparity_step_px = 1.0 / 8.0;
    m.axial_sigma_constant_m = 0.0012;
    m.axial_sigma_quadratic_per_m = 0.0019;
    m.axial_sigma_origin_m = 0.4;
    m.axial_sigma_incidence_m = 0.0001;
    m.lateral_sigma_px = 0.8;
    m.edge_fattening_px = 2;
    m.occlusion_shadows = true;
    m.incidence_dropout_start_deg = 70.0;
    m.max_incidence_deg = 85.0;
    m.output_step_m = 0.001;
    break;
  case DepthSensorPreset::realsense_d435:
    // Intel RealSense D400 datasheet (rev. 2019): 50 mm stereo baseline, 0.1-10 m range (about 0.17 m at 640 x 480);
    // depth RMS error = z^2 * subpixel / (f * b) with a typical subpixel RMS of 0.08 px (Grunnet-Jepsen et al., "Best
    // known methods for tuning Intel RealSense D400 depth cameras", 2019). The depth stream is rectified: no
    // distortion. The left imager is the reference, the right one 50 mm to its right: occlusion bands appear on the
    // left of near objects. Flying pixels and holes: modelling choices (docs/SIMULATION.md).
    k.fx = k.fy = 385.0;
    m.min_depth_m = 0.17;
    m.max_depth_m = 10.0;
    m.baseline_m = 0.050;
    m.disparity_focal_px = 385.0;
    m.disparity_step_px = 1.0 / 32.0;
    m.disparity_sigma_px = 0.08;
    m.lateral_sigma_px = 0.5;
    m.edge_fattening_px = 1;
    m.occlusion_shadows = true;
    m.flying_pixel_probability = 0.5;
    m.hole_fraction = 0.01;
    m.hole_radius_px = 3.0;
    m.incidence_dropout_start_deg = 75.0;
    m.max_incidence_deg = 85.0;
    m.output_step_m = 0.001;
    break;
  case DepthSensorPreset::sr300:
    // Intel RealSense SR300 datasheet (2016): 0.2-1.5 m range, depth unit 1/8 mm (castel's 0.000124986647 m), the
    // castel frames' intrinsics. Noise level, projector baseline and silhouette behaviour fitted to ViSP's castel
    // frames (docs/SIMULATION.md, pcl_cad_simulation_realism): the SR300's lens model is inverse Brown-Conrady, whose
    // forward fit (CameraIntrinsics' direction) is castel's.
    k.fx = 476.0536499;
    k.fy = 476.0535889;
    k.cx = 311.4845581;
    k.cy = 246.2832184;
    m.min_depth_m = 0.2;
    m.max_depth_m = 1.5;
    m.baseline_m = 0.025;
    m.disparity_focal_px = 476.0536499;
    m.axial_sigma_constant_m = 0.0005;
    m.axial_sigma_quadratic_per_m = 0.0045;
    m.axial_sigma_origin_m = 0.0;
    m.lateral_sigma_px = 0.8;
    m.edge_fattening_px = 1;
    m.occlusion_shadows = true;
    m.incidence_dropout_start_deg = 70.0;
    m.max_incidence_deg = 85.0;
    m.output_step_m = 0.000124986647;
    m.edge_band_decay_px = 6.0;
    m.edge_band_bias_decay_px = 6.0;
    m.edge_band_bias_m = -0.0022;
    m.edge_band_sigma_m = 0.0032;
    m.hole_fraction = 0.09;
    m.hole_radius_px = 4.0;
    m.distortion = fitForwardBrownConrady(vispCastelSensorDistortion(), k).forward;
    break;
  }
  return m;
}

DepthSensorSimulator::DepthSensorSimulator(const DepthSensorModel& model, const CameraIntrinsics& intrinsics)
    : model_(model)
    , intrinsics_(intrinsics)
    , raw_intrinsics_(intrinsics)
{
  intrinsics.validate("DepthSensorSimulator");
  validateModel(model);
  raw_intrinsics_.distortion = model.distortion;
  if (model.distortion.isZero())
    return;
  // Raw pixel (u, v) sees the ray whose ideal normalized coordinates the lens maps onto its own: invert the forward
  // polynomial once per pixel here, so that simulate() is a table look-up. Nearest ideal pixel, as DepthUndistorter
  // does the other way: depth is not changed by the lens, and interpolation would invent depths across edges.
  const int w = intrinsics.width, h = intrinsics.height;
  lens_source_index_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), -1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector2d distorted_xy((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy);
      const Eigen::Vector2d ideal_xy = invertBrownConrady(model.distortion, distorted_xy);
      if (!ideal_xy.allFinite())
        continue;
      const long iu = std::lround(intrinsics.fx * ideal_xy.x() + intrinsics.cx);
      const long iv = std::lround(intrinsics.fy * ideal_xy.y() + intrinsics.cy);
      if (iu < 0 || iv < 0 || iu >= w || iv >= h)
        continue;
      lens_source_index_[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] =
          static_cast<std::int32_t>(iv * w + iu);
    }
}

DepthFrame
DepthSensorSimulator::simulate(const DepthFrame& ideal_depth, std::uint64_t seed) const
{
  DepthFrame raw;
  simulate(ideal_depth, seed, raw);
  return raw;
}

void
DepthSensorSimulator::simulate(const DepthFrame& ideal_depth, std::uint64_t seed, DepthFrame& raw) const
{
  const int w = intrinsics_.width, h = intrinsics_.height;
  if (ideal_depth.width != w || ideal_depth.height != h ||
      ideal_depth.depth_m.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h))
    throw std::invalid_argument("DepthSensorSimulator::simulate: frame is " + std::to_string(ideal_depth.width) +
                                " x " + std::to_string(ideal_depth.height) + ", intrinsics say " + std::to_string(w) +
                                " x " + std::to_string(h));
  if (&ideal_depth == &raw)
    throw std::invalid_argument("DepthSensorSimulator::simulate: output must not be the input");
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const DepthSensorModel& m = model_;
  const double ratio = m.discontinuity_ratio;
  auto index = [w](int u, int v) { return static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + u; };

  // 1. The lens: the scene's depth on the raw pixel grid.
  std::vector<float> scene_m(n);
  if (lens_source_index_.empty())
    scene_m = ideal_depth.depth_m;
  else
    for (std::size_t i = 0; i < n; ++i)
      scene_m[i] =
          lens_source_index_[i] >= 0 ? ideal_depth.depth_m[static_cast<std::size_t>(lens_source_index_[i])] : nan;

  // 2. What the sensor can triangulate at all: range, occlusion shadows, grazing incidence. Decided on the scene's
  // geometry, so that a surface out of range still casts its shadow.
  std::vector<float> incidence_rad(n, 0.0f);
  // Normals cost an acos per pixel; only the dropout ramp and Nguyen's incidence term read them.
  const bool needs_incidence = m.incidence_dropout_start_deg < 90.0 || m.axial_sigma_incidence_m > 0.0;
  for (int v = 1; needs_incidence && v < h - 1; ++v)
    for (int u = 1; u < w - 1; ++u) {
      const float z = scene_m[index(u, v)];
      if (!std::isfinite(z))
        continue;
      // One-sided differences where the other side is another surface, so that silhouettes keep a normal. The
      // neighbour test is looser than `ratio` here: a surface at 88 degrees changes depth by 5 % per pixel (at
      // 580 px focal length) and must still count as one surface, or the steepest pixels would get no normal.
      constexpr double normal_neighbour_ratio = 0.1;
      const float zl = scene_m[index(u - 1, v)], zr = scene_m[index(u + 1, v)];
      const float zu = scene_m[index(u, v - 1)], zd = scene_m[index(u, v + 1)];
      const bool l = continuous(z, zl, normal_neighbour_ratio), r = continuous(z, zr, normal_neighbour_ratio);
      const bool up = continuous(z, zu, normal_neighbour_ratio), down = continuous(z, zd, normal_neighbour_ratio);
      if (!(l || r) || !(up || down))
        continue;
      const Eigen::Vector3d p = intrinsics_.backProject(u, v, z);
      const Eigen::Vector3d px0 = l ? intrinsics_.backProject(u - 1, v, zl) : p;
      const Eigen::Vector3d px1 = r ? intrinsics_.backProject(u + 1, v, zr) : p;
      const Eigen::Vector3d py0 = up ? intrinsics_.backProject(u, v - 1, zu) : p;
      const Eigen::Vector3d py1 = down ? intrinsics_.backProject(u, v + 1, zd) : p;
      const Eigen::Vector3d normal = (px1 - px0).cross(py1 - py0);
      const double norm = normal.norm() * p.norm();
      if (norm > 0.0)
        incidence_rad[index(u, v)] = static_cast<float>(std::acos(std::min(1.0, std::abs(normal.dot(p)) / norm)));
    }

  std::vector<float> seen_m(n);
  const double incidence_start_rad = m.incidence_dropout_start_deg * pi / 180.0;
  const double incidence_max_rad = m.max_incidence_deg * pi / 180.0;
  for (std::size_t i = 0; i < n; ++i) {
    const float z = scene_m[i];
    bool lost = !std::isfinite(z) || z < m.min_depth_m || z > m.max_depth_m;
    const double theta = incidence_rad[i];
    if (!lost && theta > incidence_start_rad) {
      const double p_lost =
          theta >= incidence_max_rad ? 1.0 : (theta - incidence_start_rad) / (incidence_max_rad - incidence_start_rad);
      lost = uniformDraw(seed, i, Draw::incidence) < p_lost;
    }
    seen_m[i] = lost ? nan : z;
  }

  if (m.occlusion_shadows) {
    // The projector (or second camera) sits at (baseline, 0, 0) with the camera's orientation, so rows are its
    // epipolar lines and the point of pixel u at depth z lies on its column u - f b / z. A point is in shadow when a
    // nearer surface covers the same projector column. Coverage is rasterized per row from the continuous pieces of
    // the scene, so that a foreground surface leaves no gaps between its pixels' columns.
    const double fb = intrinsics_.fx * m.baseline_m;
    // Surfaces nearer than 5 cm are skipped, so no column shifts by more than |f b| / 0.05 m.
    const int offset = static_cast<int>(std::ceil(std::abs(fb) / 0.05)) + 2;
    const int columns = w + 2 * offset;
    std::vector<float> nearest_m(static_cast<std::size_t>(columns));
    for (int v = 0; v < h; ++v) {
      std::fill(nearest_m.begin(), nearest_m.end(), std::numeric_limits<float>::infinity());
      auto column = [&](int u, float z) { return u - fb / z + offset; };
      for (int u = 0; u < w; ++u) {
        const float z = scene_m[index(u, v)];
        if (!std::isfinite(z) || z < 0.05f)
          continue;
        const double c0 = column(u, z);
        double c1 = c0;
        float z1 = z;
        if (u + 1 < w && continuous(z, scene_m[index(u + 1, v)], ratio)) {
          z1 = scene_m[index(u + 1, v)];
          c1 = column(u + 1, z1);
        }
        const double lo = std::min(c0, c1), hi = std::max(c0, c1);
        const int k_begin = std::max(0, static_cast<int>(std::ceil(lo - 0.5)));
        const int k_end = std::min(columns - 1, static_cast<int>(std::floor(hi + 0.5)));
        for (int k = k_begin; k <= k_end; ++k)
          nearest_m[static_cast<std::size_t>(k)] = std::min(nearest_m[static_cast<std::size_t>(k)], std::min(z, z1));
      }
      for (int u = 0; u < w; ++u) {
        const std::size_t i = index(u, v);
        const float z = scene_m[i];
        if (!std::isfinite(seen_m[i]))
          continue;
        const long k = std::lround(column(u, z));
        if (k < 0 || k >= columns)
          continue;
        if (z > nearest_m[static_cast<std::size_t>(k)] * (1.0 + ratio))
          seen_m[i] = nan;
      }
    }
  }

  // The scene's own depth steps, once for the two effects that start at them: edge fattening (from their near
  // side) and the edge band (from both sides). A pixel the sensor lost (shadow, incidence) is no step of the scene.
  constexpr unsigned char at_step = 1, near_side_of_step = 2;
  std::vector<unsigned char> scene_steps;
  if (m.edge_fattening_px > 0 || m.edge_band_decay_px > 0.0) {
    scene_steps.assign(n, 0);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const float z = scene_m[index(u, v)];
        if (!std::isfinite(z))
          continue;
        const int neighbours[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
        unsigned char flags = 0;
        for (const auto& d : neighbours) {
          const int qu = u + d[0], qv = v + d[1];
          if (qu < 0 || qv < 0 || qu >= w || qv >= h)
            continue;
          const float zq = scene_m[index(qu, qv)];
          if (continuous(z, zq, ratio))
            continue;
          flags |= at_step;
          if (!std::isfinite(zq) || zq > z)
            flags |= near_side_of_step;
        }
        scene_steps[index(u, v)] = flags;
      }
  }

  // 3. Matching. Edge fattening: a window that straddles an edge matches the nearer surface's pattern. Only the near
  // side of a depth step spreads (a slanted surface has nearer pixels too, but no edge to straddle).
  std::vector<float> matched_m = seen_m;
  if (m.edge_fattening_px > 0) {
    const int r = m.edge_fattening_px;
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> near_side_m(n, inf), row_min(n, inf);
    for (std::size_t i = 0; i < n; ++i)
      if ((scene_steps[i] & near_side_of_step) && std::isfinite(seen_m[i]))
        near_side_m[i] = seen_m[i];
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        float z_min = inf;
        for (int q = std::max(0, u - r); q <= std::min(w - 1, u + r); ++q)
          z_min = std::min(z_min, near_side_m[index(q, v)]);
        row_min[index(u, v)] = z_min;
      }
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        float z_min = inf;
        for (int q = std::max(0, v - r); q <= std::min(h - 1, v + r); ++q)
          z_min = std::min(z_min, row_min[index(u, q)]);
        const std::size_t i = index(u, v);
        const float z = scene_m[i];
        if (z_min < inf && (!std::isfinite(z) || z_min * (1.0 + ratio) < z))
          matched_m[i] = z_min;
      }
  }

  // Pixels within two of a discontinuity (a depth step, or data next to no data): where lateral noise and flying
  // pixels act.
  const bool edge_effects = m.lateral_sigma_px > 0.0 || m.flying_pixel_probability > 0.0;
  std::vector<unsigned char> near_edge(edge_effects ? n : 0, 0);
  for (int v = 0; edge_effects && v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = matched_m[index(u, v)];
      const bool step_right = u + 1 < w && (std::isfinite(z) || std::isfinite(matched_m[index(u + 1, v)])) &&
                              !continuous(z, matched_m[index(u + 1, v)], ratio);
      const bool step_down = v + 1 < h && (std::isfinite(z) || std::isfinite(matched_m[index(u, v + 1)])) &&
                             !continuous(z, matched_m[index(u, v + 1)], ratio);
      if (!step_right && !step_down)
        continue;
      for (int dv = -2; dv <= 3; ++dv)
        for (int du = -2; du <= 3; ++du) {
          const int qu = u + du, qv = v + dv;
          if (qu >= 0 && qv >= 0 && qu < w && qv < h)
            near_edge[index(qu, qv)] = 1;
        }
    }

  std::vector<float> out_m = matched_m;
  if (edge_effects) {
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t i = index(u, v);
        if (!near_edge[i])
          continue;
        if (m.lateral_sigma_px > 0.0) {
          const long du = std::lround(m.lateral_sigma_px * gaussianDraw(seed, i, Draw::lateral));
          const long dv = std::lround(m.lateral_sigma_px * gaussianDraw(seed, i + n, Draw::lateral));
          const long qu = std::clamp<long>(u + du, 0, w - 1), qv = std::clamp<long>(v + dv, 0, h - 1);
          out_m[i] = matched_m[index(static_cast<int>(qu), static_cast<int>(qv))];
        }
        if (m.flying_pixel_probability > 0.0 && std::isfinite(matched_m[i]) &&
            uniformDraw(seed, i, Draw::flying) < m.flying_pixel_probability) {
          // The nearest 4-neighbour across a step: this pixel is on the far side of a silhouette.
          const float z = matched_m[i];
          float z_near = z;
          const int neighbours[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
          for (const auto& d : neighbours) {
            const int qu = u + d[0], qv = v + d[1];
            if (qu < 0 || qv < 0 || qu >= w || qv >= h)
              continue;
            const float zq = matched_m[index(qu, qv)];
            if (std::isfinite(zq) && zq < z_near && !continuous(z, zq, ratio))
              z_near = zq;
          }
          if (z_near < z)
            out_m[i] = static_cast<float>(z + uniformDraw(seed, i, Draw::flying_weight) * (z_near - z));
        }
      }
  }

  // Holes: blob centres drawn per pixel with the density that covers hole_fraction of the image on average.
  if (m.hole_fraction > 0.0) {
    const double r = m.hole_radius_px;
    const double centre_probability = std::min(1.0, m.hole_fraction / (pi * r * r));
    const int ri = static_cast<int>(std::ceil(r));
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (uniformDraw(seed, index(u, v), Draw::hole) >= centre_probability)
          continue;
        for (int dv = -ri; dv <= ri; ++dv)
          for (int du = -ri; du <= ri; ++du) {
            const int qu = u + du, qv = v + dv;
            if (qu >= 0 && qv >= 0 && qu < w && qv < h && du * du + dv * dv <= r * r)
              out_m[index(qu, qv)] = nan;
          }
      }
  }

  // The edge band: the distance of every pixel to the nearest step of the scene, then bias and noise fading with
  // it.
  std::vector<float> edge_offset_m;
  if (m.edge_band_decay_px > 0.0) {
    const int far = static_cast<int>(std::ceil(5.0 * std::max(m.edge_band_decay_px, m.edge_band_bias_decay_px))) + 1;
    std::vector<int> distance(n, far);
    for (std::size_t i = 0; i < n; ++i)
      if (scene_steps[i] & at_step)
        distance[i] = 1;
    detail::chebyshevDistanceFromSeeds(distance, w, h);
    edge_offset_m.assign(n, 0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      if (distance[i] >= far)
        continue;
      const double d = distance[i] - 1;
      const double bias_fade = m.edge_band_bias_decay_px > 0.0 ? std::exp(-d / m.edge_band_bias_decay_px) : 0.0;
      edge_offset_m[i] = static_cast<float>(m.edge_band_bias_m * bias_fade +
                                            m.edge_band_sigma_m * std::exp(-d / m.edge_band_decay_px) *
                                                gaussianDraw(seed, i, Draw::edge_band));
    }
  }

  // 4. Measurement: disparity noise and quantization, then the output unit.
  const bool triangulates = m.baseline_m != 0.0 && m.disparity_focal_px > 0.0;
  const double fb = m.disparity_focal_px * std::abs(m.baseline_m);
  raw.width = w;
  raw.height = h;
  raw.depth_m.resize(n);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = index(u, v);
      const double z = out_m[i];
      if (!std::isfinite(z) || z <= 0.0) {
        raw.depth_m[i] = nan;
        continue;
      }
      double measured_m = z;
      if (!edge_offset_m.empty())
        measured_m += edge_offset_m[i];
      if (triangulates) {
        double disparity_px = fb / measured_m;
        double sigma_px = m.disparity_sigma_px;
        if (!(sigma_px > 0.0)) {
          // Nguyen's sigma is the total the sensor shows, quantization included; add only the rest.
          const double total_px = m.axialSigmaM(z, incidence_rad[i]) * fb / (z * z);
          const double step = m.disparity_step_px;
          sigma_px = std::sqrt(std::max(0.0, total_px * total_px - step * step / 12.0));
        }
        disparity_px += sigma_px * gaussianDraw(seed, i, Draw::axial);
        if (m.disparity_step_px > 0.0)
          disparity_px = std::round(disparity_px / m.disparity_step_px) * m.disparity_step_px;
        measured_m = disparity_px > 0.0 ? fb / disparity_px : std::numeric_limits<double>::quiet_NaN();
      } else {
        measured_m += m.axialSigmaM(z, incidence_rad[i]) * gaussianDraw(seed, i, Draw::axial);
      }
      if (m.output_step_m > 0.0)
        measured_m = std::round(measured_m / m.output_step_m) * m.output_step_m;
      const bool in_range = measured_m >= m.min_depth_m && measured_m <= m.max_depth_m;
      raw.depth_m[i] = in_range ? static_cast<float>(measured_m) : nan;
    }
}

} // namespace cad_tracking
} // namespace pcl
