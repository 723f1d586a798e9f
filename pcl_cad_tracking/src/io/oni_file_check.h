#pragma once

// Private to the ONI reader: a structural check of an ONI recording before OpenNI2's OniFile driver reads it.
//
// Debian's libOniFile (OpenNI 2.2) trusts the file: it allocates per-node tables from the header's node count, reads a
// record's fields into its 5.76 MB buffer by the record's own size (fields size - header size, unsigned, so a small
// size wraps), adds fields and payload sizes in 32 bits before comparing them with that buffer, dereferences a null
// codec for data of a node recorded without compression id, indexes the 16zT value table with unchecked indices and
// reads a compressed frame past its end when the stream ends inside a code (Source/Drivers/OniFile: PlayerNode.cpp,
// Formats/XnStreamCompression.cpp). It does all this in its own player thread, where no error handling of ours can
// reach: a bad file is a crash or a frame that never arrives. So the whole file is walked here first, the way OniFile
// walks it, and every size, node id, string and compressed frame is checked against the file and the limits OniFile
// assumes.

#include <cstdint>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief One node (stream) of an ONI recording, as checkOniRecording() found it. */
struct OniNodeSummary
{
  std::uint32_t id = 0;
  std::string name;             ///< e.g. "Depth"
  std::uint32_t node_type = 0;  ///< OpenNI 1 production node type: 2 depth, 3 image, 5 IR
  std::string codec;            ///< four characters: "16zT", "16zP", "NONE", "JPEG", "Im8z"
  std::uint32_t frames = 0;     ///< frames the recording holds for this node (counted, equal to the stated number)
  std::uint32_t width_px = 0;   ///< of the last frame (its xnMapOutputMode, or its cropping window when enabled)
  std::uint32_t height_px = 0;
};

/** \brief What checkOniRecording() found: the file's format version and its nodes. */
struct OniRecordingSummary
{
  std::string version; ///< e.g. "1.0.1.0"
  std::vector<OniNodeSummary> nodes;
};

/** \brief The largest uncompressed frame OniFile can hold (its DATA_MAX_SIZE: 1600 x 1200 x 3 bytes). */
constexpr std::uint64_t oni_max_frame_bytes = 1600ull * 1200ull * 3ull;

/** \brief The most nodes a recording may declare (OniFile allocates a table entry per possible node id; a real
 * recording has one to three). */
constexpr std::uint32_t oni_max_node_count = 64;

/** \brief Walks the ONI recording at `path` from its header to its END record, as OniFile will, and checks:
 * the NI10 header and a format version OniFile reads (1.0.0.4 to 1.0.1.0); every record's "NIR" magic, type, node id
 * (within the header's count, of a node added and not removed), field and payload sizes (within OniFile's buffer and
 * the file); strings (length within the fields, NUL-terminated, node names under 80 characters); that frames belong
 * to a depth, image or IR node with a codec OniFile can decode, come after the node is ready, are numbered 1, 2, ...
 * up to the number the node states, and decode (16zP, 16zT, Im8z, NONE; JPEG by its start marker) to no more than
 * OniFile's buffer, a depth frame to exactly its width x height x 2 bytes; and that a seek table, where the node
 * has one, holds one entry per frame plus one.
 * Reads the file once (each compressed frame is decoded once, without keeping it).
 * \throws InputError naming the file, the byte offset of the record and the problem. */
OniRecordingSummary checkOniRecording(const std::string& path);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
