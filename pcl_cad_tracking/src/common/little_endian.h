#pragma once

// Private to the readers of binary files: unsigned integers stored least significant byte first (ViSP's .bin depth
// header, PCD's binary_compressed preamble, OniFile's records). Decoded byte by byte, so that the result depends
// neither on the host's byte order nor on the alignment of the bytes in the buffer.

#include <cstddef>
#include <cstdint>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief The unsigned integer of `size` bytes (at most 8) at `bytes`, least significant byte first. */
inline std::uint64_t
littleEndian(const unsigned char* bytes, std::size_t size)
{
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < size; ++i)
    value |= static_cast<std::uint64_t>(bytes[i]) << (8 * i);
  return value;
}

/** \brief The 32-bit unsigned integer at `bytes` (4 bytes), least significant byte first. */
inline std::uint32_t
littleEndian32(const unsigned char* bytes)
{
  return static_cast<std::uint32_t>(littleEndian(bytes, 4));
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
