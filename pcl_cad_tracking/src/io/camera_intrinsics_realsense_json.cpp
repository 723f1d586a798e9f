// RealSense: intrinsics as JSON (rs2_intrinsics' fields, realdds' stream intrinsics and its legacy array).

#include "camera_intrinsics_realsense.h"

#include "../common/text_parsing.h"

#include <algorithm>
#include <set>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

struct RealSenseJsonCandidate
{
  std::string where;       ///< key path, e.g. "depth" or "intrinsics"; "" at the top level
  std::string stream_name; ///< realdds' "stream-name" beside the intrinsics, if any
  YAML::Node node;
};

bool
isRealSenseIntrinsicsObject(const YamlReader& yaml, const YAML::Node& node)
{
  return node.IsMap() && (yaml.find(node, "fx") || yaml.find(node, "focal-length"));
}

void
collectRealSenseCandidates(const YamlReader& yaml, const YAML::Node& node, const std::string& where,
                           const std::string& stream_name, int depth, std::set<int>& visited,
                           std::vector<RealSenseJsonCandidate>& found)
{
  constexpr int max_depth = 4;
  // YAML aliases (accepted in .json files, as yaml-cpp parses them) make the document a graph: an alias repeats its
  // anchor's node, so a 20 kB file of mappings aliasing mappings would take years to walk as a tree. Each mapping
  // is visited once, recognised by its position in the file.
  if (node.IsMap() && node.Mark().pos >= 0 && !visited.insert(node.Mark().pos).second)
    return;
  if (isRealSenseIntrinsicsObject(yaml, node)) {
    found.push_back({where, stream_name, node});
    return;
  }
  if (!node.IsMap() || depth >= max_depth)
    return;
  std::string inner_stream_name = stream_name;
  if (const std::optional<YamlEntry> name = yaml.find(node, "stream-name"))
    if (name->value.IsScalar())
      inner_stream_name = name->value.Scalar();
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar())
      continue;
    const std::string key = it->first.Scalar();
    const std::string child_where = where.empty() ? key : where + "." + key;
    if (key == "intrinsics" && it->second.IsSequence())
      found.push_back({child_where, inner_stream_name, it->second}); // realdds' legacy array
    else
      collectRealSenseCandidates(yaml, it->second, child_where, inner_stream_name, depth + 1, visited, found);
  }
}

/** Lower case without blanks, '_' and '-', so that "Infrared 1" matches "infrared_1". */
std::string
streamKey(const std::string& text)
{
  std::string key;
  for (const char c : detail::lowerCase(text))
    if (c != ' ' && c != '_' && c != '-')
      key += c;
  return key;
}

class RealSenseJsonReader
{
public:
  explicit RealSenseJsonReader(const YamlReader& yaml)
      : yaml_(yaml)
  {}

  CameraIntrinsics read(const RealSenseJsonCandidate& candidate) const
  {
    const std::string prefix = candidate.where.empty() ? "" : candidate.where + ".";
    if (candidate.node.IsSequence())
      return readLegacyArray(candidate.node, prefix.empty() ? "the top-level array" : "'" + candidate.where + "'");
    yaml_.rejectDuplicateKeys(candidate.node);
    return yaml_.find(candidate.node, "focal-length") ? readRealdds(candidate.node, prefix)
                                                      : readRs2Intrinsics(candidate.node, prefix);
  }

  /** The size a candidate states, for choosing among several (0 x 0 when it cannot be read: read() will say why). */
  std::pair<int, int> size(const RealSenseJsonCandidate& candidate) const
  {
    int width = 0;
    int height = 0;
    if (candidate.node.IsSequence()) {
      if (candidate.node.size() >= 2 && candidate.node[0].IsScalar() && candidate.node[1].IsScalar()) {
        detail::parseInt(candidate.node[0].Scalar(), width);
        detail::parseInt(candidate.node[1].Scalar(), height);
      }
    } else {
      if (const std::optional<YamlEntry> w = yaml_.find(candidate.node, "width"))
        if (w->value.IsScalar())
          detail::parseInt(w->value.Scalar(), width);
      if (const std::optional<YamlEntry> h = yaml_.find(candidate.node, "height"))
        if (h->value.IsScalar())
          detail::parseInt(h->value.Scalar(), height);
    }
    return {width, height};
  }

private:
  /** {"width", "height", "ppx", "ppy", "fx", "fy", "model", "coeffs"}: rs2_intrinsics' fields. */
  CameraIntrinsics readRs2Intrinsics(const YAML::Node& node, const std::string& prefix) const
  {
    const int line = yamlLine(node);
    const std::string where = prefix.empty() ? "" : " in '" + prefix.substr(0, prefix.size() - 1) + "'";
    CameraIntrinsics intrinsics;
    intrinsics.width = yaml_.integer(yaml_.require(node, "width", where, line), prefix + "width");
    intrinsics.height = yaml_.integer(yaml_.require(node, "height", where, line), prefix + "height");
    intrinsics.cx = yaml_.number(yaml_.require(node, "ppx", where, line), prefix + "ppx");
    intrinsics.cy = yaml_.number(yaml_.require(node, "ppy", where, line), prefix + "ppy");
    intrinsics.fx = yaml_.number(yaml_.require(node, "fx", where, line), prefix + "fx");
    intrinsics.fy = yaml_.number(yaml_.require(node, "fy", where, line), prefix + "fy");
    std::vector<double> coeffs(5, 0.0);
    int coeffs_line = line;
    if (const std::optional<YamlEntry> entry = yaml_.find(node, "coeffs")) {
      coeffs = fiveCoefficients(*entry, prefix + "coeffs");
      coeffs_line = yamlLine(entry->key);
    }
    const std::optional<YamlEntry> model_entry = yaml_.find(node, "model");
    if (!model_entry) {
      if (std::any_of(coeffs.begin(), coeffs.end(), [](double c) { return c != 0.0; }))
        throw InputError(yaml_.path(), coeffs_line,
                         "'" + prefix + "coeffs' are non-zero but there is no '" + prefix +
                             "model' to say which distortion model they belong to");
      return intrinsics;
    }
    intrinsics.distortion =
        realSenseDistortion(yaml_.path(), yamlLine(model_entry->key), model(*model_entry, prefix + "model"), coeffs);
    return intrinsics;
  }

  /** realdds' {"width", "height", "principal-point", "focal-length", "model", "coefficients"}. */
  CameraIntrinsics readRealdds(const YAML::Node& node, const std::string& prefix) const
  {
    const int line = yamlLine(node);
    const std::string where = prefix.empty() ? "" : " in '" + prefix.substr(0, prefix.size() - 1) + "'";
    CameraIntrinsics intrinsics;
    intrinsics.width = yaml_.integer(yaml_.require(node, "width", where, line), prefix + "width");
    intrinsics.height = yaml_.integer(yaml_.require(node, "height", where, line), prefix + "height");
    const std::vector<double> principal =
        pair(yaml_.require(node, "principal-point", where, line), prefix + "principal-point");
    const std::vector<double> focal = pair(yaml_.require(node, "focal-length", where, line), prefix + "focal-length");
    intrinsics.cx = principal[0];
    intrinsics.cy = principal[1];
    intrinsics.fx = focal[0];
    intrinsics.fy = focal[1];
    // The ICD: the model defaults to brown, and missing coefficients are zero.
    RealSenseModel distortion_model = RealSenseModel::brown_conrady;
    int model_line = line;
    if (const std::optional<YamlEntry> entry = yaml_.find(node, "model")) {
      distortion_model = model(*entry, prefix + "model");
      model_line = yamlLine(entry->key);
    }
    std::vector<double> coeffs(5, 0.0);
    if (const std::optional<YamlEntry> entry = yaml_.find(node, "coefficients"))
      coeffs = fiveCoefficients(*entry, prefix + "coefficients");
    intrinsics.distortion = realSenseDistortion(yaml_.path(), model_line, distortion_model, coeffs);
    return intrinsics;
  }

  /** realdds' legacy [width, height, ppx, ppy, fx, fy, model, c0, c1, c2, c3, c4]. */
  CameraIntrinsics readLegacyArray(const YAML::Node& node, const std::string& what) const
  {
    const int line = yamlLine(node);
    if (node.size() != 12)
      throw InputError(yaml_.path(), line,
                       what + " must hold 12 values [width, height, ppx, ppy, fx, fy, model, c0..c4], got " +
                           std::to_string(node.size()));
    const auto integerAt = [&](std::size_t index, const char* name) {
      const YAML::Node item = node[index];
      int value = 0;
      if (!item.IsScalar() || isQuoted(item) || !detail::parseInt(item.Scalar(), value))
        throw InputError(yaml_.path(), line,
                         what + " value " + std::to_string(index + 1) + " (" + name + ") must be an integer, got " +
                             describe(item));
      return value;
    };
    const auto numberAt = [&](std::size_t index, const char* name) {
      return yaml_.number(node[index], what + " value " + std::to_string(index + 1) + " (" + name + ")", line);
    };
    CameraIntrinsics intrinsics;
    intrinsics.width = integerAt(0, "width");
    intrinsics.height = integerAt(1, "height");
    intrinsics.cx = numberAt(2, "ppx");
    intrinsics.cy = numberAt(3, "ppy");
    intrinsics.fx = numberAt(4, "fx");
    intrinsics.fy = numberAt(5, "fy");
    const int model_value = integerAt(6, "model");
    const std::optional<RealSenseModel> distortion_model = realSenseModelFromInteger(model_value);
    if (!distortion_model)
      throw InputError(yaml_.path(), line,
                       what + " value 7 (model) must be an rs2_distortion value 0..5, got " +
                           std::to_string(model_value));
    std::vector<double> coeffs;
    for (std::size_t i = 7; i < 12; ++i)
      coeffs.push_back(numberAt(i, "coefficient"));
    intrinsics.distortion = realSenseDistortion(yaml_.path(), line, *distortion_model, coeffs);
    return intrinsics;
  }

  RealSenseModel model(const YamlEntry& entry, const std::string& name) const
  {
    if (entry.value.IsScalar() && !isQuoted(entry.value)) {
      int value = 0;
      if (detail::parseInt(entry.value.Scalar(), value)) {
        if (const std::optional<RealSenseModel> found = realSenseModelFromInteger(value))
          return *found;
        yaml_.fail(entry.key, "'" + name + "' must be an rs2_distortion value 0..5, got " + std::to_string(value));
      }
    }
    const std::optional<RealSenseModel> found = realSenseModelFromName(yaml_.text(entry, name));
    if (!found)
      yaml_.fail(entry.key, "unknown distortion model " + describe(entry.value) + " in '" + name + "'");
    return *found;
  }

  std::vector<double> fiveCoefficients(const YamlEntry& entry, const std::string& name) const
  {
    std::vector<double> coeffs = yaml_.numbers(entry, name);
    if (coeffs.size() != 5)
      yaml_.fail(entry.key,
                 "'" + name + "' must hold 5 coefficients (k1, k2, p1, p2, k3), got " + std::to_string(coeffs.size()));
    return coeffs;
  }

  std::vector<double> pair(const YamlEntry& entry, const std::string& name) const
  {
    std::vector<double> values = yaml_.numbers(entry, name);
    if (values.size() != 2)
      yaml_.fail(entry.key, "'" + name + "' must be [x, y], got " + std::to_string(values.size()) + " values");
    return values;
  }

  const YamlReader& yaml_;
};

} // namespace

CameraIntrinsics
fromRealSenseJson(const std::string& path, const YAML::Node& root, int width, int height,
                  const std::string& stream_name)
{
  const YamlReader yaml(path);
  const CameraIntrinsics intrinsics = readYamlSafely(path, [&] {
    std::vector<RealSenseJsonCandidate> candidates;
    std::set<int> visited;
    if (root.IsSequence())
      candidates.push_back({"", "", root});
    else
      collectRealSenseCandidates(yaml, root, "", "", 0, visited, candidates);
    if (candidates.empty())
      throw InputError(path, 0,
                       "no RealSense intrinsics: expected an object with fx, fy, ppx, ppy, width, height (or "
                       "realdds' focal-length, principal-point), at the top level or nested");
    const RealSenseJsonReader reader(yaml);
    const auto name = [](const RealSenseJsonCandidate& candidate) {
      return candidate.where.empty() ? std::string("the top level") : "'" + candidate.where + "'";
    };
    std::vector<RealSenseJsonCandidate> kept;
    std::string sizes;
    for (const RealSenseJsonCandidate& candidate : candidates) {
      const auto [candidate_width, candidate_height] = reader.size(candidate);
      sizes += (sizes.empty() ? "" : ", ") + name(candidate) + " " + sizeText(candidate_width, candidate_height);
      if ((width == 0 || candidate_width == width) && (height == 0 || candidate_height == height))
        kept.push_back(candidate);
    }
    if (kept.empty())
      throw InputError(path, 0, "no intrinsics for " + sizeText(width, height) + " (the file has " + sizes + ")");
    if (kept.size() > 1) {
      std::vector<RealSenseJsonCandidate> named;
      const std::string wanted = streamKey(stream_name);
      for (const RealSenseJsonCandidate& candidate : kept)
        if (streamKey(candidate.where).find(wanted) != std::string::npos || streamKey(candidate.stream_name) == wanted)
          named.push_back(candidate);
      if (named.size() != 1) {
        std::string listed;
        for (const RealSenseJsonCandidate& candidate : named.empty() ? kept : named)
          listed += (listed.empty() ? "" : ", ") + name(candidate);
        throw InputError(path, 0,
                         "several intrinsics fit (" + listed + ") and not exactly one of them is named \"" +
                             stream_name + "\"");
      }
      kept = named;
    }
    return reader.read(kept.front());
  });
  checkRequestedSize(path, width, height, intrinsics);
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

} // namespace intrinsics_io
} // namespace detail

} // namespace cad_tracking
} // namespace pcl
