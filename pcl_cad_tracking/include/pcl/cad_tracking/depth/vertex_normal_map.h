#pragma once

#include <cstddef>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief The vertex map V and normal map N of one depth image (paper Section 3.3), as six row-major float planes.
 *
 * Structure of arrays rather than pcl::PointCloud<pcl::PointNormal>: a PointNormal is 48 bytes of which the ICP reads
 * 24, and a 640 x 480 cloud is 15 MB to write and read again per frame; separate planes are half that, and the loops
 * over them vectorize. The registration's fused path reads these planes in place (FusedProjectiveIcp); PCL-facing
 * code gets the organized cloud from DepthPyramid (DepthPyramidOptions::build_point_clouds).
 *
 * Pixel (u, v) is entry v * width + u of every plane. Points are in the camera frame (x right, y down, z forward),
 * metres, NaN where the depth is missing; normals are unit vectors with n . p < 0, NaN where none was estimated. */
struct VertexNormalMap
{
  int width = 0;
  int height = 0;
  std::vector<float> x_m, y_m, z_m;
  std::vector<float> normal_x, normal_y, normal_z;
  std::size_t num_valid_points = 0; ///< pixels with a finite point

  std::size_t size() const
  {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }

  /** \brief Sets the size; keeps the capacity, so a map of an unchanged size allocates nothing. Contents are
   * unspecified afterwards. */
  void resize(int width_px, int height_px)
  {
    width = width_px;
    height = height_px;
    for (std::vector<float>* plane : {&x_m, &y_m, &z_m, &normal_x, &normal_y, &normal_z})
      plane->resize(size());
  }
};

} // namespace cad_tracking
} // namespace pcl
