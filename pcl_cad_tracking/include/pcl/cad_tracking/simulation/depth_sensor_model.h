#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief The depth sensors DepthSensorSimulator knows by name. Where each number comes from: docs/SIMULATION.md. */
enum class DepthSensorPreset {
  ideal,          ///< the rendered depth unchanged
  kinect_v1,      ///< Microsoft Kinect (PrimeSense structured light), the first paper's sensor
  realsense_d435, ///< Intel RealSense D435 (active stereo)
  sr300           ///< Intel RealSense SR300 (short-range coded light), the sensor of ViSP's castel frames
};

/** \brief "ideal", "kinect_v1", "realsense_d435" or "sr300". */
std::string toString(DepthSensorPreset preset);

/** \brief The preset of that name.
 * \throws std::invalid_argument naming the accepted names for any other text */
DepthSensorPreset parseDepthSensorPreset(const std::string& name);

/** \brief All presets, in the order of the enum. */
std::vector<DepthSensorPreset> allDepthSensorPresets();

/** \brief What a depth sensor does to the ideal depth of a scene, as parameters of DepthSensorSimulator.
 *
 * Every effect is off at its default value, so a default-constructed model is the ideal sensor. Depth is along the
 * optical axis in metres. Triangulating sensors (structured light, stereo) see depth through a disparity
 * d = f b / z in pixels; their axial noise and quantization act on d, which is why both grow with z^2. */
struct DepthSensorModel
{
  std::string name = "ideal";

  /** The image geometry the preset is usually run at (its factory calibration at 640 x 480); the simulator takes its
   * intrinsics from the caller, so this is only a default for tools. */
  CameraIntrinsics intrinsics;

  double min_depth_m = 0.0;                                     ///< nearer surfaces give no data
  double max_depth_m = std::numeric_limits<double>::infinity(); ///< farther surfaces give no data

  /** Baseline between the sensor's camera and its projector (structured light) or second camera (stereo), metres,
   * along the camera's +x axis (positive: the projector is to the right of the camera looking out). 0: the sensor
   * does not triangulate, and the disparity-domain effects below are off. */
  double baseline_m = 0.0;
  /** Focal length of the disparity computation, pixels: the camera's fx at the resolution the sensor matches at. */
  double disparity_focal_px = 0.0;
  /** Disparity quantization step, pixels (Kinect: 1/8). 0 = none. */
  double disparity_step_px = 0.0;

  /** Axial noise in the form of Nguyen, Izadi & Lovell 2012: sigma_z(z) = a + b (z - z0)^2 metres, for the total
   * noise including quantization (the simulator adds only the Gaussian part that quantization does not already give).
   * All zero: off. */
  double axial_sigma_constant_m = 0.0;      ///< a
  double axial_sigma_quadratic_per_m = 0.0; ///< b, in 1 / m (sigma in metres for z in metres)
  double axial_sigma_origin_m = 0.0;        ///< z0
  /** Nguyen et al.'s incidence term, added to sigma_z: c / sqrt(z) * theta^2 / (pi/2 - theta)^2 metres, theta the
   * angle between the surface normal and the viewing ray. 0 = off. */
  double axial_sigma_incidence_m = 0.0;
  /** Stereo-style axial noise: a Gaussian disparity error of this many pixels, so sigma_z = z^2 sigma_d / (f b)
   * (Intel's depth RMS formula for the D400 series). Used instead of the Nguyen form when positive. */
  double disparity_sigma_px = 0.0;

  /** Lateral noise at depth discontinuities, pixels: pixels within two of a discontinuity take the depth of a
   * neighbour displaced by a Gaussian offset of this sigma (Nguyen et al.: 0.8 px on the Kinect). 0 = off. */
  double lateral_sigma_px = 0.0;
  /** Two neighbouring depths differ by more than this fraction of the nearer one: a discontinuity (silhouette or
   * self-occlusion edge) rather than a slanted surface. 5 % keeps surfaces up to about 87 degrees from the viewing
   * ray continuous at 580 px focal length (their depth changes by tan(theta) / f per pixel). */
  double discontinuity_ratio = 0.05;
  /** Correlation-window edge fattening, pixels: a farther pixel (or one without data) this close (Chebyshev
   * distance) to the near side of a depth step takes that side's depth, as block matching of a window that straddles
   * the edge locks onto the brighter, nearer pattern. 0 = off. */
  int edge_fattening_px = 0;
  /** Occlusion shadows of the projector (or the second stereo camera) at +baseline_m x: a point it cannot see gives no
   * data. Needs baseline_m != 0. */
  bool occlusion_shadows = false;
  /** Flying pixels: each silhouette pixel (background side of a discontinuity) becomes, with this probability, a mix
   * of the two depths with a uniform random weight, as stereo matching blends the two sides. 0 = off. */
  double flying_pixel_probability = 0.0;
  /** Edge band: depth near a step of the scene is biased and noisier, fading with the distance d (pixels, 1 at the
   * step): an extra Gaussian sigma edge_band_sigma_m exp(-(d - 1) / edge_band_decay_px) and a bias
   * edge_band_bias_m exp(-(d - 1) / edge_band_bias_decay_px) (negative: nearer). It stands for the smoothing a sensor's
   * depth pipeline applies across edges (the SR300's is wide, castel shows 3.7 mm of spread and -2.3 mm of bias at the
   * silhouette); drawn independently per pixel, so it matches the spread's statistics, not its spatial smoothness.
   * decay 0 = off. */
  double edge_band_decay_px = 0.0;
  double edge_band_bias_decay_px = 1.0;
  double edge_band_bias_m = 0.0;
  double edge_band_sigma_m = 0.0;
  /** Holes: this fraction of the image lost in round blobs of radius hole_radius_px (untextured or dark spots the
   * sensor cannot match). 0 = off. */
  double hole_fraction = 0.0;
  double hole_radius_px = 3.0;
  /** Grazing incidence: no data where the angle between the viewing ray and the surface normal exceeds
   * max_incidence_deg; from incidence_dropout_start_deg on, the probability of losing a pixel rises linearly to 1. */
  double incidence_dropout_start_deg = 90.0;
  double max_incidence_deg = 90.0;
  /** Metres per unit of the sensor's integer depth output (Kinect through OpenNI: 1 mm); depths are rounded to it.
   * 0 = none. */
  double output_step_m = 0.0;
  /** Lens distortion applied to the image (the raw frame is seen through it; DepthUndistorter removes it). In
   * CameraIntrinsics' direction: the polynomial maps ideal normalized coordinates to raw ones. */
  BrownConradyDistortion distortion;

  /** \brief sigma_z at depth z for a surface seen at incidence theta, metres, as the model's formula states it. */
  double axialSigmaM(double depth_m, double incidence_rad = 0.0) const;

  /** \brief The depth quantization step at z from the disparity step, metres (0 without one). */
  double quantizationStepM(double depth_m) const;
};

/** \brief The parameters of a named sensor, each from a published measurement where one exists (docs/SIMULATION.md
 * lists every number with its source, and says which are modelling choices). */
DepthSensorModel depthSensorModel(DepthSensorPreset preset);

/** \brief Turns an ideal rendered depth frame into what a depth sensor would deliver.
 *
 * The effects run in the order the physics does: the lens maps the ideal image onto the raw pixel grid (nearest
 * ideal pixel, so that no depth between two surfaces is invented); then the geometry of the scene decides what the
 * sensor can triangulate (range limits, occlusion shadows of the projector, grazing incidence); then matching
 * corrupts it (edge fattening, lateral noise and flying pixels at discontinuities, holes); then the disparity is
 * measured with noise and quantized, and the depth rounded to the output unit.
 *
 * Deterministic: the output depends only on the input, the intrinsics, the model and the seed, because each random
 * draw is a hash of (seed, pixel, purpose) rather than a step of a shared generator; pixels may therefore be
 * processed in any order. Single-threaded: sequence generation is bound by rendering and PNG encoding, and OpenMP
 * barriers between this function's passes spun for longer than the passes took whenever the other core was busy
 * (37 % of a generation run in libgomp's spin-wait, measured with perf). */
class DepthSensorSimulator
{
public:
  /** \throws std::invalid_argument for intrinsics that fail validate() or a model with negative or non-finite
   *  parameters */
  DepthSensorSimulator(const DepthSensorModel& model, const CameraIntrinsics& intrinsics);

  const DepthSensorModel& model() const
  {
    return model_;
  }

  /** \brief The intrinsics of the raw frames: the pinhole ones with the model's distortion. */
  const CameraIntrinsics& rawIntrinsics() const
  {
    return raw_intrinsics_;
  }

  /** \brief Simulates one frame.
   * \param[in] ideal_depth pinhole depth of the scene (metres, NaN = no surface), the intrinsics' size
   * \param[in] seed any number; the same seed and input give the same frame bit for bit
   * \param[out] raw what the sensor delivers, same size; must not be ideal_depth
   * \throws std::invalid_argument for a frame of another size or aliasing */
  void simulate(const DepthFrame& ideal_depth, std::uint64_t seed, DepthFrame& raw) const;

  /** \brief Convenience overload that allocates the frame. */
  DepthFrame simulate(const DepthFrame& ideal_depth, std::uint64_t seed) const;

private:
  DepthSensorModel model_;
  CameraIntrinsics intrinsics_;
  CameraIntrinsics raw_intrinsics_;
  /** For every raw pixel, the ideal pixel it sees through the lens (row-major index), or -1. Empty: no distortion. */
  std::vector<std::int32_t> lens_source_index_;
};

} // namespace cad_tracking
} // namespace pcl
