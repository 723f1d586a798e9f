// loadCadModel(): the choice of reader by extension, the isolation of other projects' readers, composite models and
// the command-line part syntax. The formats are read in their own files: .cao (cao_reader.cpp) and STL
// (stl_reader.cpp) by the library itself, the others by VTK's readers (vtk_model_readers.cpp, in the vtk component,
// which registers them when it is loaded) after our checks of each (model_file_checks.h).

#include "cad_model_reader.h"
#include "cao_reader.h"
#include "model_file_checks.h"
#include "stl_reader.h"

#include "../common/component_loader.h"
#include "../common/isolated_reader.h"
#include "../common/text_parsing.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace {

/** A check that finds nothing the reader must know, for the formats whose checks only throw. */
template <void (*validate)(const std::string&)>
detail::CadModelFileCheck
checkOnly(const std::string& path)
{
  validate(path);
  return {};
}

/** The formats other projects' readers read: every model format but .cao and STL. */
const std::array<detail::CadModelReader, 6> other_readers = {{
    {".ply", "VTK's PLY reader", &detail::checkPlyFile},
    {".obj", "VTK's OBJ reader", &checkOnly<detail::validateObj>},
    {".vtk", "VTK's legacy VTK reader", &checkOnly<detail::validateLegacyVtk>},
    {".vtp", "VTK's VTP (XML) reader", &checkOnly<detail::validateVtp>},
    {".wrl", "VTK's VRML importer", &checkOnly<detail::validateVrml>},
    {".vrml", "VTK's VRML importer", &checkOnly<detail::validateVrml>},
}};

/** The reader of `extension` (lower case, with its dot), or null. */
const detail::CadModelReader*
findReader(const std::string& extension)
{
  for (const detail::CadModelReader& reader : other_readers)
    if (extension == reader.extension)
      return &reader;
  return nullptr;
}

struct ReadFunctionRegistry
{
  std::mutex mutex;
  std::map<std::string, detail::CadModelReadFunction> functions;
};

ReadFunctionRegistry&
readFunctionRegistry()
{
  static ReadFunctionRegistry registry;
  return registry;
}

detail::CadModelReadFunction
registeredReadFunction(const std::string& extension)
{
  ReadFunctionRegistry& registry = readFunctionRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  const auto found = registry.functions.find(extension);
  return found == registry.functions.end() ? nullptr : found->second;
}

/** The registered reader of `reader`'s format, loading the vtk component if none is yet. */
detail::CadModelReadFunction
readFunctionFor(const std::string& path, const detail::CadModelReader& reader)
{
  detail::CadModelReadFunction read = registeredReadFunction(reader.extension);
  if (read != nullptr)
    return read;
  const std::string problem = detail::loadComponent("vtk");
  read = registeredReadFunction(reader.extension);
  if (read == nullptr)
    throw InputError(path, 0,
                     std::string(reader.extension) + " files are read by " + reader.reader_name +
                         ", in the pcl_cad_tracking::vtk component, which is not available (" +
                         (problem.empty() ? std::string("it registered no reader") : problem) +
                         "); link pcl_cad_tracking::vtk, or convert the model to .stl or .cao");
  return read;
}

[[noreturn]] void
failPart(const std::string& spec, const std::string& problem)
{
  throw InputError(spec, 0, problem);
}

/** A mesh as bytes for readIsolated(): vertex count (u64), xyz floats, triangle count (u64), index triples (i32). */
std::vector<unsigned char>
meshBytes(const TriangleMesh& mesh)
{
  std::vector<unsigned char> bytes;
  const std::uint64_t vertices = mesh.vertices_model_m.size(), triangles = mesh.triangles.size();
  bytes.reserve(16 + vertices * 12 + triangles * 12);
  detail::appendBytes(bytes, &vertices, 1);
  for (const Eigen::Vector3f& vertex : mesh.vertices_model_m)
    detail::appendBytes(bytes, vertex.data(), 3);
  detail::appendBytes(bytes, &triangles, 1);
  for (const Eigen::Vector3i& triangle : mesh.triangles)
    detail::appendBytes(bytes, triangle.data(), 3);
  return bytes;
}

TriangleMesh
meshFromBytes(const std::string& path, const std::string& reader_name, const std::vector<unsigned char>& bytes)
{
  TriangleMesh mesh;
  std::size_t offset = 0;
  std::uint64_t vertices = 0, triangles = 0;
  bool whole = detail::takeBytes(bytes, offset, &vertices, 1) && vertices <= bytes.size() / 12;
  if (whole) {
    mesh.vertices_model_m.resize(static_cast<std::size_t>(vertices));
    for (Eigen::Vector3f& vertex : mesh.vertices_model_m)
      whole = whole && detail::takeBytes(bytes, offset, vertex.data(), 3);
  }
  whole = whole && detail::takeBytes(bytes, offset, &triangles, 1) && triangles <= bytes.size() / 12;
  if (whole) {
    mesh.triangles.resize(static_cast<std::size_t>(triangles));
    for (Eigen::Vector3i& triangle : mesh.triangles)
      whole = whole && detail::takeBytes(bytes, offset, triangle.data(), 3);
  }
  if (!whole || offset != bytes.size())
    throw InputError(path, 0, reader_name + " gave back a damaged mesh (internal error)");
  return mesh;
}

} // namespace

void
detail::registerCadModelReadFunction(const char* extension, CadModelReadFunction read)
{
  ReadFunctionRegistry& registry = readFunctionRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  registry.functions[extension] = read;
}

namespace {

TriangleMesh
loadCadModelUnguarded(const std::string& path, double unit_scale_m_per_unit)
{
  const std::string extension = detail::lowerCase(std::filesystem::path(path).extension().string());
  if (extension == ".cao")
    return loadCaoModel(path, unit_scale_m_per_unit);
  const detail::CadModelReader* reader = findReader(extension);
  if (reader == nullptr && extension != ".stl")
    throw InputError(path, 0,
                     (extension.empty() ? std::string("has no file extension to tell its format")
                                        : "unsupported model file extension '" + extension + "'") +
                         " (supported: .cao, .obj, .ply, .stl, .vtk, .vtp, .wrl)");
  detail::requireReadableFile(path);

  if (extension == ".stl")
    return detail::readStl(path, unit_scale_m_per_unit); // our own reader: see stl_reader.h for why

  // The other formats go to VTK's readers: first through our checks of what those readers trust (here, in this
  // process), then the reader itself in a child process (common/isolated_reader.h), where a crash of VTK's on a file
  // our checks did not foresee ends as an InputError.
  const detail::CadModelFileCheck check = reader->check(path);
  const detail::CadModelReadFunction read = readFunctionFor(path, *reader);
  detail::IsolatedReadLimits limits;
  // Generous for real models (VTK reads a 100 MB PLY in a few seconds here), short of what a hang would take.
  std::error_code size_error;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
  limits.timeout_s = 60.0 + (size_error ? 0.0 : 2.0 * static_cast<double>(file_bytes) / 1e6);
  const std::vector<unsigned char> bytes = detail::readIsolated(
      path, reader->reader_name, [&] { return meshBytes(read(path, unit_scale_m_per_unit, check)); }, limits);
  return meshFromBytes(path, reader->reader_name, bytes);
}

} // namespace

TriangleMesh
loadCadModel(const std::string& path, double unit_scale_m_per_unit)
{
  detail::requireValidUnitScale(path, unit_scale_m_per_unit);
  // Our own readers (.cao, .stl) run in this process and size their arrays from what they have read; should one be
  // asked for more than memory holds, the user reads why in words, with the file named, not "std::bad_alloc" or
  // "vector::_M_default_append" (the readers in the child process say the same: common/isolated_reader.cpp).
  try {
    return loadCadModelUnguarded(path, unit_scale_m_per_unit);
  } catch (const std::bad_alloc&) {
    throw InputError(path, 0,
                     "reading it ran out of memory: the file declares more data than it holds, or than "
                     "memory allows");
  } catch (const std::length_error&) {
    throw InputError(path, 0,
                     "reading it asked for an impossibly large array: the file declares more data than it "
                     "holds, or than memory allows");
  }
}

TriangleMesh
loadCadModel(const std::vector<CadModelPart>& parts)
{
  if (parts.empty())
    throw InputError("(composite model)", 0, "no model parts given");
  TriangleMesh model;
  for (const CadModelPart& part : parts) {
    if (!part.model_from_part.matrix().allFinite())
      throw InputError(part.path, 0, "the placement model_from_part of this part is not finite");
    model.append(loadCadModel(part.path, part.unit_scale_m_per_unit), part.model_from_part);
  }
  return model;
}

CadModelPart
parseCadModelPart(const std::string& spec)
{
  CadModelPart part;
  const std::size_t first_at = spec.find('@');
  part.path = spec.substr(0, first_at);
  if (part.path.empty())
    failPart(spec, "the model part names no file before its first '@'");
  if (first_at == std::string::npos)
    return part;

  bool have_placement = false, have_scale = false;
  std::size_t begin = first_at + 1;
  for (;;) {
    const std::size_t end = spec.find('@', begin);
    const std::string field = spec.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (field.empty())
      failPart(spec, "empty field after '@'; expected 16 comma-separated numbers or scale=S");
    if (field.compare(0, 6, "scale=") == 0) {
      if (have_scale)
        failPart(spec, "the unit scale is given twice");
      have_scale = true;
      if (!detail::parseFiniteDouble(field.substr(6), part.unit_scale_m_per_unit) || part.unit_scale_m_per_unit <= 0.0)
        failPart(spec, "unit scale " + detail::quoteForMessage(field.substr(6)) +
                           " is not a positive number of metres per file unit");
    } else {
      if (have_placement)
        failPart(spec, "the placement matrix is given twice");
      have_placement = true;
      std::vector<double> values;
      std::size_t value_begin = 0;
      for (;;) {
        const std::size_t value_end = field.find(',', value_begin);
        const std::string token =
            field.substr(value_begin, value_end == std::string::npos ? std::string::npos : value_end - value_begin);
        double value = 0.0;
        if (!detail::parseFiniteDouble(token, value))
          failPart(spec, detail::quoteForMessage(token) +
                             " in the placement is not a number (expected 16 "
                             "comma-separated numbers, a row-major 4x4 matrix, or scale=S)");
        values.push_back(value);
        if (value_end == std::string::npos)
          break;
        value_begin = value_end + 1;
      }
      if (values.size() != 16)
        failPart(spec, "the placement has " + std::to_string(values.size()) +
                           " numbers; a row-major 4x4 matrix model_from_part needs 16");
      const Eigen::Matrix4d matrix = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(values.data());
      if ((matrix.row(3) - Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)).cwiseAbs().maxCoeff() > 1e-9)
        failPart(spec, "the last row of the placement must be 0,0,0,1");
      const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
      if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
          rotation.determinant() <= 0.0)
        failPart(spec, "the upper-left 3x3 of the placement is not a rotation (orthonormal, determinant +1, to "
                       "1e-4): scaling belongs in scale=S and mirroring is not supported");
      // Hand-typed matrices are orthonormal only to their printed digits; the nearest rotation keeps the part rigid.
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
      part.model_from_part.linear() = svd.matrixU() * svd.matrixV().transpose();
      part.model_from_part.translation() = matrix.topRightCorner<3, 1>();
      // The bound of every other pose the programs read (pose_io.h): a placement beyond it is a typo, and its
      // vertices would overflow the float the mesh stores them in.
      const double translation_m = part.model_from_part.translation().stableNorm();
      if (!(translation_m <= max_pose_translation_m))
        failPart(spec, "the placement's translation is " + std::to_string(translation_m) +
                           " m long, more than 1e6 m "
                           "(max_pose_translation_m)");
    }
    if (end == std::string::npos)
      break;
    begin = end + 1;
  }
  return part;
}

} // namespace cad_tracking
} // namespace pcl
