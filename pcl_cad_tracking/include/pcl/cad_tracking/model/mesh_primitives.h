#pragma once

#include <pcl/cad_tracking/model/triangle_mesh.h>

#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Analytic shapes with known geometry, for tests, benchmarks and synthetic sequences. All in metres. */

/** \brief The rectangle [-half_x, half_x] x [-half_y, half_y] in the plane z = 0, split into 2 * n * n triangles. */
TriangleMesh makePlaneMesh(double half_x_m, double half_y_m, int subdivisions = 1);

/** \brief The axis-aligned box [min, max] as 12 triangles, faces oriented outwards. */
TriangleMesh makeBoxMesh(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m);

/** \brief A UV sphere centred at the origin with `rings` latitude bands and `segments` longitude bands, i.e.
 * 2 * segments * (rings - 1) triangles; its vertices lie on the sphere, so flat facets are inside it. */
TriangleMesh makeSphereMesh(double radius_m, int rings, int segments);

/** \brief A pyramid on the square base [-half_base, half_base]^2 in the plane z = 0 with its apex at (0, 0, height):
 * 4 side triangles and the base as 2, faces oriented outwards. */
TriangleMesh makePyramidMesh(double half_base_m, double height_m);

/** \brief The upper half (z >= 0) of a sphere centred at the origin, closed by a disc in the plane z = 0:
 * `rings` latitude bands from the pole to the equator and `segments` longitude bands. */
TriangleMesh makeHemisphereMesh(double radius_m, int rings, int segments);

/** \brief A closed cylinder around the z axis from z = 0 to z = height, with `segments` sides. */
TriangleMesh makeCylinderMesh(double radius_m, double height_m, int segments);

/** \brief A torus in the plane z = 0 around the z axis: tube of radius `tube_radius` around a circle of radius
 * `ring_radius` (a steering wheel's rim), `ring_segments` x `tube_segments` quads. */
TriangleMesh makeTorusMesh(double ring_radius_m, double tube_radius_m, int ring_segments, int tube_segments);

/** \brief A surface with no change along z: the polyline `profile_xy_m` (x, y in metres, at least two points) swept
 * from z = 0 to z = height, one quad per profile segment, open at both ends and both sides (a thin curved wall). */
TriangleMesh makeExtrudedProfileMesh(const std::vector<Eigen::Vector2d>& profile_xy_m, double height_m);

} // namespace cad_tracking
} // namespace pcl
