#pragma once

#include <pcl/memory.h>
#include <memory>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief An X display for VTK's offscreen rendering.
 *
 * Debian's VTK 9.1 creates its OpenGL context through GLX, so even offscreen rendering needs an X server. When the
 * process has a DISPLAY, acquire() uses it. When it has none (CI, ssh, containers), acquire() starts a private
 * `Xvfb` on a free display number (chosen by Xvfb itself through -displayfd, so parallel test processes do not
 * collide), sets DISPLAY for this process, and stops that server and restores the environment when the last holder
 * releases it. Every renderer holds one, so tests and tools need no wrapper script. The server is also tied to the
 * thread that started it (Linux PR_SET_PDEATHSIG): a tool killed before it can clean up leaves no Xvfb behind, but
 * a renderer created on a short-lived worker thread should not be the first holder while other threads render. */
class OffscreenDisplay
{
public:
  using Ptr = pcl::shared_ptr<OffscreenDisplay>;
  using ConstPtr = pcl::shared_ptr<const OffscreenDisplay>;

  /** \brief Returns the process-wide display, starting Xvfb if there is no DISPLAY and no live one.
   * \throws std::runtime_error naming the problem if Xvfb is missing or does not come up within 10 s. */
  static Ptr acquire();

  ~OffscreenDisplay();
  OffscreenDisplay(const OffscreenDisplay&) = delete;
  OffscreenDisplay& operator=(const OffscreenDisplay&) = delete;

  /** \brief The DISPLAY value in use, e.g. ":0" or ":99". */
  const std::string& name() const
  {
    return name_;
  }

  /** \brief True when this object started (and will stop) an Xvfb server. */
  bool ownsServer() const
  {
    return xvfb_pid_ > 0;
  }

private:
  OffscreenDisplay() = default;

  std::string name_;
  int xvfb_pid_ = -1;
};

} // namespace cad_tracking
} // namespace pcl
