// ViSP camera XML: vpXmlParserCamera files and model-based-tracker configurations.

#include "camera_intrinsics_reading.h"

#include "../common/text_parsing.h"

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

class VispXmlReader
{
public:
  explicit VispXmlReader(std::string path)
      : path_(std::move(path))
  {}

  double number(const ptree& parent, const std::string& name, const std::string& where) const
  {
    const auto child = parent.get_child_optional(name);
    if (!child)
      throw InputError(path_, 0, "missing element <" + name + "> in " + where);
    const std::string text = detail::trimmed(child->data());
    double value = 0.0;
    if (!detail::parseFiniteDouble(text, value))
      throw InputError(path_, 0,
                       "<" + name + "> in " + where + " must be a finite number, got '" + excerpt(text) + "'");
    return value;
  }

  int integer(const ptree& parent, const std::string& name, const std::string& where) const
  {
    const std::string text = detail::trimmed(parent.get<std::string>(name, ""));
    int value = 0;
    if (!detail::parseInt(text, value))
      throw InputError(path_, 0, "<" + name + "> in " + where + " must be an integer, got '" + excerpt(text) + "'");
    return value;
  }

  /** Layout (a): <root><camera>... */
  CameraIntrinsics readParserCameraFile(const ptree& root, int width, int height, VispCameraModel preferred) const
  {
    std::vector<const ptree*> cameras;
    std::string sizes_found;
    for (const auto& child : root)
      if (child.first == "camera") {
        const ptree& camera = child.second;
        const int camera_width = camera.count("image_width") != 0 ? integer(camera, "image_width", "<camera>") : 0;
        const int camera_height = camera.count("image_height") != 0 ? integer(camera, "image_height", "<camera>") : 0;
        sizes_found += (sizes_found.empty() ? "" : ", ") + sizeText(camera_width, camera_height);
        const bool width_fits = width == 0 || camera_width == 0 || camera_width == width;
        const bool height_fits = height == 0 || camera_height == 0 || camera_height == height;
        if (width_fits && height_fits)
          cameras.push_back(&camera);
      }
    if (sizes_found.empty())
      throw InputError(path_, 0, "no <camera> element under <root>");
    if (cameras.empty())
      throw InputError(path_, 0,
                       "no <camera> for the requested image size " + sizeText(width, height) + " (the file has " +
                           sizes_found + ")");
    if (cameras.size() > 1)
      throw InputError(path_, 0,
                       std::to_string(cameras.size()) + " <camera> elements fit (sizes " + sizes_found +
                           "); pass the image width and height to pick one");
    const ptree& camera = *cameras.front();

    const ptree* without_distortion = nullptr;
    const ptree* with_distortion = nullptr;
    std::string types_found;
    for (const auto& child : camera)
      if (child.first == "model") {
        const std::string type = detail::trimmed(child.second.get<std::string>("type", ""));
        types_found += (types_found.empty() ? "'" : ", '") + excerpt(type) + "'";
        if (type == "perspectiveProjWithoutDistortion" && without_distortion == nullptr)
          without_distortion = &child.second;
        else if (type == "perspectiveProjWithDistortion" && with_distortion == nullptr)
          with_distortion = &child.second;
      }
    if (without_distortion == nullptr && with_distortion == nullptr)
      throw InputError(path_, 0,
                       types_found.empty()
                           ? std::string("<camera> has no <model>")
                           : "no supported <model> (found types " + types_found +
                                 "; supported: perspectiveProjWithoutDistortion, perspectiveProjWithDistortion)");
    const bool use_distortion =
        with_distortion != nullptr && (preferred == VispCameraModel::with_distortion || without_distortion == nullptr);

    CameraIntrinsics intrinsics;
    const ptree& model = use_distortion ? *with_distortion : *without_distortion;
    const std::string where =
        use_distortion ? "<model> perspectiveProjWithDistortion" : "<model> perspectiveProjWithoutDistortion";
    readPinhole(model, where, intrinsics);
    if (use_distortion) {
      // x_d = x (1 + kud r^2) is Brown-Conrady's k1 term exactly; kdu is ViSP's own approximate inverse.
      intrinsics.distortion.k1 = number(model, "kud", where);
      number(model, "kdu", where);
    }
    intrinsics.width = camera.count("image_width") != 0 ? integer(camera, "image_width", "<camera>") : 0;
    intrinsics.height = camera.count("image_height") != 0 ? integer(camera, "image_height", "<camera>") : 0;
    applySize(path_, width, height, intrinsics);
    return intrinsics;
  }

  /** Layout (b): <conf>...<camera><px/>...</camera></conf> */
  CameraIntrinsics readTrackerConfig(const ptree& conf, int width, int height) const
  {
    const auto camera = conf.get_child_optional("camera");
    if (!camera)
      throw InputError(path_, 0, "no <camera> element under <conf>");
    CameraIntrinsics intrinsics;
    readPinhole(*camera, "<conf><camera>", intrinsics);
    applySize(path_, width, height, intrinsics);
    return intrinsics;
  }

private:
  void readPinhole(const ptree& model, const std::string& where, CameraIntrinsics& intrinsics) const
  {
    // Same pixel-centre convention as ours (integer centres): no half-pixel shift.
    intrinsics.fx = number(model, "px", where);
    intrinsics.fy = number(model, "py", where);
    intrinsics.cx = number(model, "u0", where);
    intrinsics.cy = number(model, "v0", where);
  }

  std::string path_;
};

} // namespace

CameraIntrinsics
fromVispXml(const std::string& path, const ptree& tree, int width, int height, VispCameraModel preferred)
{
  VispXmlReader reader(path);
  CameraIntrinsics intrinsics;
  if (const auto root = tree.get_child_optional("root"))
    intrinsics = reader.readParserCameraFile(*root, width, height, preferred);
  else if (const auto conf = tree.get_child_optional("conf"))
    intrinsics = reader.readTrackerConfig(*conf, width, height);
  else
    throw InputError(path, 0,
                     "neither a vpXmlParserCamera file (<root><camera>) nor a model-based-tracker configuration "
                     "(<conf><camera>)");
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

} // namespace intrinsics_io
} // namespace detail

CameraIntrinsics
loadVispCameraXml(const std::string& path, int width, int height, VispCameraModel preferred)
{
  using namespace detail::intrinsics_io;
  requireNonNegativeSize("loadVispCameraXml", width, height);
  return fromVispXml(path, parseXml(path, readWholeFile(path)), width, height, preferred);
}

} // namespace cad_tracking
} // namespace pcl
