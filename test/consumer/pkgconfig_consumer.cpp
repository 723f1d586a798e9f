// Built with nothing but `pkg-config --cflags --libs pcl_cad_tracking`: the installed .pc file is complete.
#include <pcl/cad_tracking/camera/camera_intrinsics.h>

#include <iostream>

int
main()
{
  pcl::cad_tracking::CameraIntrinsics k;
  k.fx = k.fy = 525.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  k.validate("pkgconfig_consumer");
  const pcl::cad_tracking::CameraIntrinsics half = k.scaledToLevel(1);
  std::cout << "pkg-config consumer: level 1 is " << half.width << " x " << half.height << ", fx " << half.fx << "\n";
  return half.width == 320 && half.height == 240 ? 0 : 1;
}
