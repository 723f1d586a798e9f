#pragma once

#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief Thrown by DepthSequence::frame() of a sequence without a fixed length (a live camera,
 * openOpenNi2Camera()) when it has no more frames: the camera stopped delivering. Not an error: evaluateTracking()
 * ends the run there, with the frames tracked so far. Distinct from InputError, which flags one unreadable frame and
 * goes on. */
class EndOfSequence : public std::runtime_error
{
public:
  explicit EndOfSequence(const std::string& what)
      : std::runtime_error(what)
  {}
};

} // namespace cad_tracking
} // namespace pcl
