#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

template <typename T>
void
writeLittleEndian(std::ofstream& file, T value)
{
  static_assert(sizeof(T) == 4, "PLY fields written here are 4 bytes");
  std::uint32_t bits;
  std::memcpy(&bits, &value, 4);
  const unsigned char bytes[4] = {static_cast<unsigned char>(bits), static_cast<unsigned char>(bits >> 8),
                                  static_cast<unsigned char>(bits >> 16), static_cast<unsigned char>(bits >> 24)};
  file.write(reinterpret_cast<const char*>(bytes), 4);
}

} // namespace

void
saveMeshPly(const std::string& path, const TriangleMesh& mesh)
{
  if (mesh.empty())
    throw std::invalid_argument("saveMeshPly: the mesh has no triangles (" + path + ")");
  std::ofstream file(path, std::ios::binary);
  if (!file)
    throw InputError(path, 0, "cannot be opened for writing");
  file << "ply\nformat binary_little_endian 1.0\ncomment pcl_cad_tracking mesh, metres\nelement vertex "
       << mesh.vertices_model_m.size() << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
       << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3f& vertex : mesh.vertices_model_m)
    for (int axis = 0; axis < 3; ++axis)
      writeLittleEndian(file, vertex[axis]);
  for (const Eigen::Vector3i& triangle : mesh.triangles) {
    const char three = 3;
    file.write(&three, 1);
    for (int corner = 0; corner < 3; ++corner)
      writeLittleEndian(file, static_cast<std::int32_t>(triangle[corner]));
  }
  if (!file.flush())
    throw InputError(path, 0, "could not be written completely");
}

} // namespace cad_tracking
} // namespace pcl
