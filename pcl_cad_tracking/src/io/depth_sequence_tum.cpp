// TUM RGB-D benchmark folders (depth.txt, depth/*.png, optional groundtruth.txt) as DepthSequences.

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/common/object_name.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/pose_io.h>

#include "../common/file_checks.h"
#include "../common/text_parsing.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

struct TumFrame
{
  double timestamp_s = 0.0;
  std::string path;
  std::optional<Eigen::Isometry3d> camera_from_world;
};

struct TumPose
{
  double timestamp_s = 0.0;
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
};

/** The whitespace-separated fields of `line`, or none for blank lines and TUM's `#` comment lines. */
std::vector<std::string>
fieldsOf(const std::string& line)
{
  const std::string content = detail::trimmed(line);
  std::vector<std::string> fields;
  if (content.empty() || content.front() == '#')
    return fields;
  std::istringstream tokens(content);
  std::string token;
  while (tokens >> token)
    fields.push_back(token);
  return fields;
}

/** Calls `row(fields, line_number)` for every line of `file` that is not blank or a comment, with its fields. */
template <typename Row>
void
forEachRow(const std::string& text, const Row& row)
{
  std::istringstream file(text);
  std::string line;
  int line_number = 0;
  while (std::getline(file, line)) {
    ++line_number;
    const std::vector<std::string> fields = fieldsOf(line);
    if (!fields.empty())
      row(fields, line_number);
  }
}

std::string
folderName(const std::string& folder)
{
  std::filesystem::path path = std::filesystem::path(folder).lexically_normal();
  if (path.filename().empty())
    path = path.parent_path();
  return path.filename().string();
}

std::vector<TumFrame>
readDepthList(const std::string& folder)
{
  const std::string list_path = folder + "/depth.txt";
  if (!detail::somethingExistsAt(list_path))
    throw InputError(list_path, 0, "missing: a TUM RGB-D folder lists its depth frames in depth.txt");
  // An empty list gets this reader's own message below.
  const std::string text = detail::readRegularFile(
      list_path, {"TUM depth frame list", max_tum_list_file_bytes, "max_tum_list_file_bytes", true});
  std::vector<TumFrame> frames;
  forEachRow(text, [&](const std::vector<std::string>& fields, int line_number) {
    if (fields.size() != 2)
      throw InputError(list_path, line_number,
                       "expected 'timestamp filename', got " + std::to_string(fields.size()) + " fields");
    TumFrame frame;
    if (!detail::parseFiniteDouble(fields[0], frame.timestamp_s))
      throw InputError(list_path, line_number, "'" + fields[0] + "' is not a timestamp in seconds");
    // The frame index is the line order; it must also be time order, or "previous frame" would mean nothing.
    if (!frames.empty() && !(frame.timestamp_s > frames.back().timestamp_s))
      throw InputError(list_path, line_number,
                       "timestamp " + fields[0] + " s is not after the previous frame's; timestamps must increase");
    const std::filesystem::path file_path(fields[1]);
    frame.path = file_path.is_absolute() ? fields[1] : folder + "/" + fields[1];
    frames.push_back(frame);
  });
  if (frames.empty())
    throw InputError(list_path, 0, "lists no depth frames");
  return frames;
}

/** groundtruth.txt sorted by time, or nothing when the folder has none. */
std::vector<TumPose>
readGroundTruth(const std::string& folder)
{
  const std::string path = folder + "/groundtruth.txt";
  std::vector<TumPose> poses;
  // Optional; but a FIFO or a device in its place is refused, not taken for a missing file.
  if (!detail::somethingExistsAt(path))
    return poses;
  const std::string text =
      detail::readRegularFile(path, {"ground-truth file", max_tum_list_file_bytes, "max_tum_list_file_bytes", true});
  forEachRow(text, [&](const std::vector<std::string>& fields, int line_number) {
    if (fields.size() != 8)
      throw InputError(path, line_number,
                       "expected 'timestamp tx ty tz qx qy qz qw', got " + std::to_string(fields.size()) + " fields");
    double values[8];
    for (int i = 0; i < 8; ++i)
      if (!detail::parseFiniteDouble(fields[i], values[i]))
        throw InputError(path, line_number, "'" + fields[i] + "' is not a finite number");
    // TUM prints 4 decimals, so a unit quaternion reads back within about 1e-4 of unit length; more is an error.
    Eigen::Quaterniond world_from_camera_rotation(values[7], values[4], values[5], values[6]);
    const double norm = world_from_camera_rotation.norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      std::ostringstream problem;
      problem << "the quaternion (qx qy qz qw) has norm " << norm << "; expected a unit quaternion";
      throw InputError(path, line_number, problem.str());
    }
    Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
    world_from_camera.linear() = world_from_camera_rotation.normalized().toRotationMatrix();
    world_from_camera.translation() = Eigen::Vector3d(values[1], values[2], values[3]);
    TumPose pose;
    pose.timestamp_s = values[0];
    // Our poses are camera_from_model; with the model frame = TUM's world that is the inverse of TUM's pose.
    pose.camera_from_world = world_from_camera.inverse();
    poses.push_back(pose);
  });
  // Only a lookup table: sorting (stably) costs nothing and accepts files merged from several recordings.
  std::stable_sort(poses.begin(), poses.end(),
                   [](const TumPose& a, const TumPose& b) { return a.timestamp_s < b.timestamp_s; });
  return poses;
}

/** objects.txt, or nothing when the folder has none (openTumSequence() documents the format). */
std::vector<SceneObjectEntry>
readSceneObjects(const std::string& folder)
{
  const std::string path = folder + "/" + tumSceneObjectsFileName();
  std::vector<SceneObjectEntry> objects;
  if (!detail::somethingExistsAt(path))
    return objects;
  const std::string text = detail::readRegularFile(
      path, {"scene objects file", max_scene_objects_file_bytes, "max_scene_objects_file_bytes", true});
  forEachRow(text, [&](const std::vector<std::string>& fields, int line_number) {
    const bool symmetric = fields.size() == 19 && fields[18] == "symmetric";
    if (fields.size() != 18 && !symmetric)
      throw InputError(path, line_number,
                       "expected 'NAME MODEL_FILE' and 16 numbers (world_from_object), optionally 'symmetric'; got " +
                           std::to_string(fields.size()) + " fields" +
                           (fields.size() == 19 ? " (the last is '" + fields[18] + "', not 'symmetric')" : ""));
    SceneObjectEntry object;
    object.name = fields[0];
    if (!isObjectName(object.name))
      throw InputError(path, line_number,
                       "the name '" + object.name + "' may hold only letters, digits, '_', '.' and '-'");
    for (const SceneObjectEntry& known : objects)
      if (known.name == object.name)
        throw InputError(path, line_number, "a second object called '" + object.name + "'");
    const std::filesystem::path model_path(fields[1]);
    object.model.path = model_path.is_absolute() ? fields[1] : folder + "/" + fields[1];
    std::string matrix_text;
    for (std::size_t i = 2; i < 18; ++i)
      matrix_text += fields[i] + " ";
    try {
      object.world_from_object = parsePoseText(matrix_text, "world_from_object of '" + object.name + "'");
    } catch (const std::invalid_argument& error) {
      throw InputError(path, line_number, error.what());
    }
    object.symmetric = symmetric;
    objects.push_back(object);
  });
  if (objects.empty())
    throw InputError(path, 0, "names no object (a one-object sequence has no objects.txt)");
  return objects;
}

/** Index of the pose nearest in time to `timestamp_s` (the earlier one on a tie), or -1 when none is closer than
 * `max_difference_s`. */
int
nearestPose(const std::vector<TumPose>& poses, double timestamp_s, double max_difference_s)
{
  const auto after = std::lower_bound(poses.begin(), poses.end(), timestamp_s,
                                      [](const TumPose& pose, double time) { return pose.timestamp_s < time; });
  int best = -1;
  double best_difference = max_difference_s;
  if (after != poses.begin()) {
    const double difference = timestamp_s - std::prev(after)->timestamp_s;
    if (difference < best_difference) {
      best = static_cast<int>(std::prev(after) - poses.begin());
      best_difference = difference;
    }
  }
  if (after != poses.end()) {
    const double difference = after->timestamp_s - timestamp_s;
    if (difference < best_difference)
      best = static_cast<int>(after - poses.begin());
  }
  return best;
}

class TumSequence : public DepthSequence
{
public:
  TumSequence(const std::string& folder, const TumSequenceOptions& options)
      : name_(folderName(folder))
      , depth_units_per_metre_(options.depth_units_per_metre)
  {
    if (!(options.depth_units_per_metre > 0.0) || !std::isfinite(options.depth_units_per_metre))
      throw std::invalid_argument("TUM sequence: depth_units_per_metre must be positive, got " +
                                  std::to_string(options.depth_units_per_metre));
    if (!(options.max_ground_truth_time_difference_s > 0.0) ||
        !std::isfinite(options.max_ground_truth_time_difference_s))
      throw std::invalid_argument("TUM sequence: max_ground_truth_time_difference_s must be positive, got " +
                                  std::to_string(options.max_ground_truth_time_difference_s));
    detail::requireDirectory(folder, "TUM RGB-D sequence folder");

    frames_ = readDepthList(folder);
    const std::vector<TumPose> poses = readGroundTruth(folder);
    for (TumFrame& frame : frames_) {
      const int pose = nearestPose(poses, frame.timestamp_s, options.max_ground_truth_time_difference_s);
      if (pose >= 0) {
        frame.camera_from_world = poses[static_cast<std::size_t>(pose)].camera_from_world;
        has_ground_truth_ = true;
      }
    }

    std::vector<std::string> paths;
    for (const TumFrame& frame : frames_)
      paths.push_back(frame.path);
    IntrinsicsSource intrinsics_source = options.intrinsics;
    const std::filesystem::path folder_path(folder);
    // Both optional files are taken when anything is there by their names, so that the readers refuse a FIFO or a
    // device in their place in words (is_regular_file() skipped them without one).
    if (!intrinsics_source.intrinsics && intrinsics_source.path.empty() &&
        detail::somethingExistsAt((folder_path / tumCalibrationFileName()).string()))
      intrinsics_source.path = (folder_path / tumCalibrationFileName()).string();
    intrinsics_ = intrinsics_source.resolve(paths, "TUM sequence " + folder);
    if (detail::somethingExistsAt((folder_path / tumModelFileName()).string()))
      model_path_ = (folder_path / tumModelFileName()).string();
    scene_objects_ = readSceneObjects(folder);
    // The PNGs' unit is a property of the files, so it overrides whatever scale the calibration carried.
    intrinsics_.depth_scale_m_per_unit = 1.0 / depth_units_per_metre_;
  }

  std::string name() const override
  {
    return name_;
  }
  int size() const override
  {
    return static_cast<int>(frames_.size());
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return frames_.front().camera_from_world;
  }
  bool hasGroundTruth() const override
  {
    return has_ground_truth_;
  }
  std::vector<CadModelPart> modelParts() const override
  {
    if (model_path_.empty())
      return {};
    CadModelPart part;
    part.path = model_path_;
    return {part};
  }

  std::vector<SceneObjectEntry> sceneObjects() const override
  {
    return scene_objects_;
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    SequenceFrame frame = loadFrameHeader(index);
    frame.depth = loadDepthPng(frame.path, depth_units_per_metre_);
    return frame;
  }
  SequenceFrame loadFrameHeader(int index) const override
  {
    const TumFrame& entry = frames_[static_cast<std::size_t>(index)];
    SequenceFrame frame;
    frame.index = index;
    frame.timestamp_s = entry.timestamp_s;
    frame.path = entry.path;
    frame.ground_truth_camera_from_model = entry.camera_from_world;
    return frame;
  }

private:
  std::string name_;
  double depth_units_per_metre_;
  std::vector<TumFrame> frames_;
  CameraIntrinsics intrinsics_;
  std::string model_path_;
  std::vector<SceneObjectEntry> scene_objects_;
  bool has_ground_truth_ = false;
};

} // namespace

CameraIntrinsics
tumDefaultIntrinsics()
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = 525.0;
  intrinsics.fy = 525.0;
  intrinsics.cx = 319.5;
  intrinsics.cy = 239.5;
  intrinsics.width = 640;
  intrinsics.height = 480;
  intrinsics.depth_scale_m_per_unit = 1.0 / 5000.0;
  return intrinsics;
}

std::unique_ptr<DepthSequence>
openTumSequence(const std::string& folder, const TumSequenceOptions& options)
{
  return std::make_unique<TumSequence>(folder, options);
}

} // namespace cad_tracking
} // namespace pcl
