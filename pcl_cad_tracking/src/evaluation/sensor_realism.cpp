#include <pcl/cad_tracking/evaluation/sensor_realism.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include "../common/chebyshev_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

double
medianOf(std::vector<float>& values)
{
  if (values.empty())
    return std::nan("");
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  return values[mid];
}

} // namespace

SensorRealismStatistics::SensorRealismStatistics(std::vector<double> depth_bin_edges_m, int max_silhouette_distance_px,
                                                 double coarse_limit_m)
    : edges_m_(std::move(depth_bin_edges_m))
    , max_distance_px_(max_silhouette_distance_px)
    , coarse_limit_m_(coarse_limit_m)
{
  if (edges_m_.size() < 2 || !std::is_sorted(edges_m_.begin(), edges_m_.end()) ||
      std::adjacent_find(edges_m_.begin(), edges_m_.end()) != edges_m_.end())
    throw std::invalid_argument("SensorRealismStatistics: need at least two strictly increasing depth bin edges");
  if (max_silhouette_distance_px < 1 || max_silhouette_distance_px > 64)
    throw std::invalid_argument("SensorRealismStatistics: max_silhouette_distance_px must be in [1, 64]");
  if (!(coarse_limit_m > 0.0))
    throw std::invalid_argument("SensorRealismStatistics: coarse_limit_m must be positive");
  by_depth_.resize(edges_m_.size() - 1);
  by_distance_.resize(static_cast<std::size_t>(max_distance_px_) + 1);
}

void
SensorRealismStatistics::accumulate(const DepthFrame& rendered_model, const DepthFrame& raw)
{
  if (rendered_model.width != raw.width || rendered_model.height != raw.height ||
      rendered_model.depth_m.size() != raw.depth_m.size())
    throw std::invalid_argument("SensorRealismStatistics::accumulate: frames differ in size");
  const int w = raw.width, h = raw.height;
  auto index = [w](int u, int v) { return static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + u; };
  // Distance to the silhouette, up to max + 1, from the model's boundary pixels (on the model, next to a pixel off it,
  // across a depth step, or on the image border). An inner pixel's nearest boundary pixel is reached without leaving
  // the model, so the plain image distance is the distance within the model.
  const int deep = max_distance_px_ + 1;
  std::vector<int> distance(rendered_model.depth_m.size(), deep);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = rendered_model.at(u, v);
      if (!std::isfinite(z))
        continue;
      bool boundary = u == 0 || v == 0 || u == w - 1 || v == h - 1;
      for (int dv = -1; dv <= 1 && !boundary; ++dv)
        for (int du = -1; du <= 1 && !boundary; ++du) {
          const float zq = rendered_model.at(u + du, v + dv);
          boundary = !std::isfinite(zq) || std::abs(zq - z) > 0.05f * std::min(z, zq);
        }
      if (boundary)
        distance[index(u, v)] = 1;
    }
  detail::chebyshevDistanceFromSeeds(distance, w, h);

  std::size_t frame_pixels = 0, frame_invalid = 0;
  std::vector<float> frame_residuals;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = rendered_model.at(u, v);
      if (!std::isfinite(z))
        continue;
      const float r = raw.at(u, v);
      const auto bin = std::upper_bound(edges_m_.begin(), edges_m_.end(), static_cast<double>(z)) - edges_m_.begin();
      Pixels* depth_group = bin >= 1 && bin < static_cast<std::ptrdiff_t>(edges_m_.size())
                                ? &by_depth_[static_cast<std::size_t>(bin - 1)]
                                : nullptr;
      Pixels* groups[3] = {&all_, &by_distance_[static_cast<std::size_t>(distance[index(u, v)] - 1)], depth_group};
      ++frame_pixels;
      const bool valid = std::isfinite(r);
      frame_invalid += valid ? 0 : 1;
      const float residual = valid ? r - z : 0.0f;
      const bool coarse = valid && std::abs(residual) > coarse_limit_m_;
      if (valid && !coarse)
        frame_residuals.push_back(residual);
      for (Pixels* group : groups) {
        if (!group)
          continue;
        ++group->pixels;
        group->invalid += valid ? 0 : 1;
        group->coarse += coarse ? 1 : 0;
        if (valid && !coarse)
          group->residuals_m.push_back(residual);
      }
    }
  ++frames_;
  per_frame_invalid_.push_back(frame_pixels ? static_cast<double>(frame_invalid) / frame_pixels : std::nan(""));
  Pixels frame;
  frame.residuals_m = std::move(frame_residuals);
  per_frame_sigma_.push_back(summarize(frame).robust_sigma_m);
}

SensorRealismStatistics::Group
SensorRealismStatistics::summarize(const Pixels& pixels)
{
  Group group;
  group.pixels = pixels.pixels;
  group.invalid = pixels.invalid;
  group.coarse = pixels.coarse;
  group.invalid_ratio = pixels.pixels ? static_cast<double>(pixels.invalid) / pixels.pixels : std::nan("");
  std::vector<float> values = pixels.residuals_m;
  group.median_m = medianOf(values);
  std::vector<float> deviations(values.size()), magnitudes(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    deviations[i] = static_cast<float>(std::abs(values[i] - group.median_m));
    magnitudes[i] = std::abs(values[i]);
  }
  group.robust_sigma_m = 1.4826 * medianOf(deviations);
  if (!magnitudes.empty()) {
    const std::size_t k = static_cast<std::size_t>(0.9 * static_cast<double>(magnitudes.size() - 1));
    std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(k), magnitudes.end());
    group.p90_abs_m = magnitudes[k];
  } else {
    group.p90_abs_m = std::nan("");
  }
  return group;
}

std::vector<SensorRealismStatistics::Group>
SensorRealismStatistics::byDepth() const
{
  std::vector<Group> groups;
  for (const Pixels& pixels : by_depth_)
    groups.push_back(summarize(pixels));
  return groups;
}

std::vector<SensorRealismStatistics::Group>
SensorRealismStatistics::bySilhouetteDistance() const
{
  std::vector<Group> groups;
  for (const Pixels& pixels : by_distance_)
    groups.push_back(summarize(pixels));
  return groups;
}

SensorRealismStatistics::Group
SensorRealismStatistics::overall() const
{
  return summarize(all_);
}

std::vector<double>
SensorRealismStatistics::residualHistogram(int bins) const
{
  if (bins < 1)
    throw std::invalid_argument("SensorRealismStatistics::residualHistogram: need at least one bin");
  std::vector<double> histogram(static_cast<std::size_t>(bins), 0.0);
  for (const float r : all_.residuals_m) {
    const int bin = static_cast<int>((r + coarse_limit_m_) / (2.0 * coarse_limit_m_) * bins);
    histogram[static_cast<std::size_t>(std::clamp(bin, 0, bins - 1))] += 1.0;
  }
  if (!all_.residuals_m.empty())
    for (double& value : histogram)
      value /= static_cast<double>(all_.residuals_m.size());
  return histogram;
}

SensorRealismComparison
compareSimulationWithSequence(const DepthSequence& sequence, const TriangleMesh& model, const TriangleMesh& unmodelled,
                              const DepthSensorModel& sensor, const std::vector<double>& depth_bin_edges_m)
{
  const std::optional<Eigen::Isometry3d> initial = sequence.initialCameraFromModel();
  if (!initial)
    throw std::invalid_argument("compareSimulationWithSequence: sequence " + sequence.name() +
                                " has no initial pose to track from");
  const CameraIntrinsics raw_intrinsics = sequence.intrinsics();
  CameraIntrinsics pinhole = raw_intrinsics;
  pinhole.distortion = BrownConradyDistortion();
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  CadModelTracker tracker(model, raw_intrinsics, options);
  tracker.reset(*initial);
  TriangleMesh scene = model;
  scene.append(unmodelled);
  DepthRenderer model_renderer(DepthRendererBackend::SOFTWARE), scene_renderer(DepthRendererBackend::SOFTWARE);
  model_renderer.setModel(model);
  model_renderer.setIntrinsics(pinhole);
  scene_renderer.setModel(scene);
  scene_renderer.setIntrinsics(pinhole);
  const DepthSensorSimulator simulator(sensor, pinhole);

  SensorRealismComparison comparison;
  for (int split = 0; split < 2; ++split) {
    comparison.real.emplace_back(depth_bin_edges_m);
    comparison.simulated.emplace_back(depth_bin_edges_m);
  }
  TrackingReport report;
  DepthFrame rendered_model, ideal_scene, simulated;
  for (int i = 0; i < sequence.size(); ++i) {
    const SequenceFrame frame = sequence.frame(i);
    tracker.track(frame.depth, report);
    comparison.tracked_frames += report.tracked ? 1 : 0;
    model_renderer.render(tracker.pose(), rendered_model);
    scene_renderer.render(tracker.pose(), ideal_scene);
    // One seed per frame, fixed, so that the comparison is the same on every run.
    simulator.simulate(ideal_scene, 1000 + static_cast<std::uint64_t>(i), simulated);
    comparison.real[static_cast<std::size_t>(i % 2)].accumulate(rendered_model, frame.depth);
    comparison.simulated[static_cast<std::size_t>(i % 2)].accumulate(rendered_model, simulated);
  }
  comparison.frames = sequence.size();
  return comparison;
}

} // namespace cad_tracking
} // namespace pcl
