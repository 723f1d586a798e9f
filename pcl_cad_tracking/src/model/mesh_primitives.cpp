#include <pcl/cad_tracking/model/mesh_primitives.h>

#include <cmath>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

TriangleMesh
makePlaneMesh(double half_x_m, double half_y_m, int subdivisions)
{
  if (subdivisions < 1)
    throw std::invalid_argument("makePlaneMesh: subdivisions must be >= 1");
  TriangleMesh mesh;
  const int n = subdivisions;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      mesh.vertices_model_m.emplace_back(static_cast<float>(-half_x_m + 2.0 * half_x_m * i / n),
                                         static_cast<float>(-half_y_m + 2.0 * half_y_m * j / n), 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      mesh.triangles.emplace_back(a, a + 1, a + n + 2);
      mesh.triangles.emplace_back(a, a + n + 2, a + n + 1);
    }
  return mesh;
}

TriangleMesh
makeBoxMesh(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m)
{
  TriangleMesh mesh;
  for (int corner = 0; corner < 8; ++corner)
    mesh.vertices_model_m.emplace_back(static_cast<float>((corner & 1) ? max_m.x() : min_m.x()),
                                       static_cast<float>((corner & 2) ? max_m.y() : min_m.y()),
                                       static_cast<float>((corner & 4) ? max_m.z() : min_m.z()));
  // Corner index bits: 1 = +x, 2 = +y, 4 = +z. Each face as two counter-clockwise triangles seen from outside.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& face : faces) {
    mesh.triangles.emplace_back(face[0], face[1], face[2]);
    mesh.triangles.emplace_back(face[0], face[2], face[3]);
  }
  return mesh;
}

TriangleMesh
makeSphereMesh(double radius_m, int rings, int segments)
{
  if (rings < 2 || segments < 3)
    throw std::invalid_argument("makeSphereMesh: need rings >= 2 and segments >= 3");
  TriangleMesh mesh;
  mesh.vertices_model_m.emplace_back(0.0f, 0.0f, static_cast<float>(radius_m)); // north pole
  for (int ring = 1; ring < rings; ++ring) {
    const double theta = M_PI * ring / rings;
    for (int segment = 0; segment < segments; ++segment) {
      const double phi = 2.0 * M_PI * segment / segments;
      mesh.vertices_model_m.emplace_back(static_cast<float>(radius_m * std::sin(theta) * std::cos(phi)),
                                         static_cast<float>(radius_m * std::sin(theta) * std::sin(phi)),
                                         static_cast<float>(radius_m * std::cos(theta)));
    }
  }
  const int south = static_cast<int>(mesh.vertices_model_m.size());
  mesh.vertices_model_m.emplace_back(0.0f, 0.0f, static_cast<float>(-radius_m));
  auto ring_vertex = [segments](int ring, int segment) { return 1 + (ring - 1) * segments + segment % segments; };
  for (int segment = 0; segment < segments; ++segment) {
    mesh.triangles.emplace_back(0, ring_vertex(1, segment), ring_vertex(1, segment + 1));
    mesh.triangles.emplace_back(south, ring_vertex(rings - 1, segment + 1), ring_vertex(rings - 1, segment));
  }
  for (int ring = 1; ring < rings - 1; ++ring)
    for (int segment = 0; segment < segments; ++segment) {
      const int a = ring_vertex(ring, segment);
      const int b = ring_vertex(ring, segment + 1);
      const int c = ring_vertex(ring + 1, segment + 1);
      const int d = ring_vertex(ring + 1, segment);
      mesh.triangles.emplace_back(a, d, c);
      mesh.triangles.emplace_back(a, c, b);
    }
  return mesh;
}

TriangleMesh
makePyramidMesh(double half_base_m, double height_m)
{
  if (!(half_base_m > 0.0) || !(height_m > 0.0))
    throw std::invalid_argument("makePyramidMesh: base and height must be positive");
  TriangleMesh mesh;
  const float b = static_cast<float>(half_base_m);
  mesh.vertices_model_m = {
      {-b, -b, 0.0f}, {b, -b, 0.0f}, {b, b, 0.0f}, {-b, b, 0.0f}, {0.0f, 0.0f, static_cast<float>(height_m)}};
  for (int side = 0; side < 4; ++side)
    mesh.triangles.emplace_back(side, (side + 1) % 4, 4);
  mesh.triangles.emplace_back(0, 2, 1);
  mesh.triangles.emplace_back(0, 3, 2);
  return mesh;
}

TriangleMesh
makeHemisphereMesh(double radius_m, int rings, int segments)
{
  if (!(radius_m > 0.0) || rings < 1 || segments < 3)
    throw std::invalid_argument("makeHemisphereMesh: need a positive radius, rings >= 1 and segments >= 3");
  TriangleMesh mesh;
  mesh.vertices_model_m.emplace_back(0.0f, 0.0f, static_cast<float>(radius_m)); // pole
  for (int ring = 1; ring <= rings; ++ring) {
    const double theta = 0.5 * M_PI * ring / rings;
    for (int segment = 0; segment < segments; ++segment) {
      const double phi = 2.0 * M_PI * segment / segments;
      mesh.vertices_model_m.emplace_back(static_cast<float>(radius_m * std::sin(theta) * std::cos(phi)),
                                         static_cast<float>(radius_m * std::sin(theta) * std::sin(phi)),
                                         static_cast<float>(radius_m * std::cos(theta)));
    }
  }
  const int centre = static_cast<int>(mesh.vertices_model_m.size());
  mesh.vertices_model_m.emplace_back(0.0f, 0.0f, 0.0f); // centre of the base disc
  auto ring_vertex = [segments](int ring, int segment) { return 1 + (ring - 1) * segments + segment % segments; };
  for (int segment = 0; segment < segments; ++segment) {
    mesh.triangles.emplace_back(0, ring_vertex(1, segment), ring_vertex(1, segment + 1));
    mesh.triangles.emplace_back(centre, ring_vertex(rings, segment + 1), ring_vertex(rings, segment));
  }
  for (int ring = 1; ring < rings; ++ring)
    for (int segment = 0; segment < segments; ++segment) {
      const int a = ring_vertex(ring, segment), b = ring_vertex(ring, segment + 1);
      const int c = ring_vertex(ring + 1, segment + 1), d = ring_vertex(ring + 1, segment);
      mesh.triangles.emplace_back(a, d, c);
      mesh.triangles.emplace_back(a, c, b);
    }
  return mesh;
}

TriangleMesh
makeCylinderMesh(double radius_m, double height_m, int segments)
{
  if (!(radius_m > 0.0) || !(height_m > 0.0) || segments < 3)
    throw std::invalid_argument("makeCylinderMesh: need a positive radius and height and segments >= 3");
  TriangleMesh mesh;
  for (int segment = 0; segment < segments; ++segment) {
    const double phi = 2.0 * M_PI * segment / segments;
    const float x = static_cast<float>(radius_m * std::cos(phi)), y = static_cast<float>(radius_m * std::sin(phi));
    mesh.vertices_model_m.emplace_back(x, y, 0.0f);
    mesh.vertices_model_m.emplace_back(x, y, static_cast<float>(height_m));
  }
  const int bottom = static_cast<int>(mesh.vertices_model_m.size());
  mesh.vertices_model_m.emplace_back(0.0f, 0.0f, 0.0f);
  mesh.vertices_model_m.emplace_back(0.0f, 0.0f, static_cast<float>(height_m));
  const int top = bottom + 1;
  for (int segment = 0; segment < segments; ++segment) {
    const int a = 2 * segment, b = 2 * ((segment + 1) % segments);
    mesh.triangles.emplace_back(a, b, b + 1);
    mesh.triangles.emplace_back(a, b + 1, a + 1);
    mesh.triangles.emplace_back(bottom, b, a);
    mesh.triangles.emplace_back(top, a + 1, b + 1);
  }
  return mesh;
}

TriangleMesh
makeTorusMesh(double ring_radius_m, double tube_radius_m, int ring_segments, int tube_segments)
{
  if (!(ring_radius_m > tube_radius_m) || !(tube_radius_m > 0.0) || ring_segments < 3 || tube_segments < 3)
    throw std::invalid_argument("makeTorusMesh: need ring radius > tube radius > 0 and at least 3 segments each");
  TriangleMesh mesh;
  for (int i = 0; i < ring_segments; ++i) {
    const double phi = 2.0 * M_PI * i / ring_segments;
    for (int j = 0; j < tube_segments; ++j) {
      const double psi = 2.0 * M_PI * j / tube_segments;
      const double r = ring_radius_m + tube_radius_m * std::cos(psi);
      mesh.vertices_model_m.emplace_back(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
                                         static_cast<float>(tube_radius_m * std::sin(psi)));
    }
  }
  auto vertex = [&](int i, int j) { return (i % ring_segments) * tube_segments + j % tube_segments; };
  for (int i = 0; i < ring_segments; ++i)
    for (int j = 0; j < tube_segments; ++j) {
      mesh.triangles.emplace_back(vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1));
      mesh.triangles.emplace_back(vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1));
    }
  return mesh;
}

TriangleMesh
makeExtrudedProfileMesh(const std::vector<Eigen::Vector2d>& profile_xy_m, double height_m)
{
  if (profile_xy_m.size() < 2 || !(height_m > 0.0))
    throw std::invalid_argument("makeExtrudedProfileMesh: need at least two profile points and a positive height");
  TriangleMesh mesh;
  for (const Eigen::Vector2d& point : profile_xy_m) {
    if (!point.allFinite())
      throw std::invalid_argument("makeExtrudedProfileMesh: profile point is not finite");
    mesh.vertices_model_m.emplace_back(static_cast<float>(point.x()), static_cast<float>(point.y()), 0.0f);
    mesh.vertices_model_m.emplace_back(static_cast<float>(point.x()), static_cast<float>(point.y()),
                                       static_cast<float>(height_m));
  }
  for (int k = 0; k + 1 < static_cast<int>(profile_xy_m.size()); ++k) {
    const int a = 2 * k, b = 2 * (k + 1);
    mesh.triangles.emplace_back(a, b, b + 1);
    mesh.triangles.emplace_back(a, b + 1, a + 1);
  }
  return mesh;
}

} // namespace cad_tracking
} // namespace pcl
