#pragma once

/** \file
 * The point types the registration classes are compiled for, as Boost.Preprocessor sequences for PCL's
 * PCL_INSTANTIATE / PCL_INSTANTIATE_PRODUCT (pcl/impl/instantiate.hpp). They are PCL's normal point types that carry
 * coordinates (PCL_NORMAL_POINT_TYPES without pcl::Normal), limited to the three PCL's own point-to-plane
 * registration classes are compiled for; any other type works with PCL_NO_PRECOMPILE defined before the headers. */

/** Point types with x, y, z and normal_x, normal_y, normal_z. */
#define PCL_CAD_TRACKING_POINT_NORMAL_TYPES (pcl::PointNormal)(pcl::PointXYZINormal)(pcl::PointXYZRGBNormal)
