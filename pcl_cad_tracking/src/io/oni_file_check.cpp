#include "oni_file_check.h"

#include "../common/file_checks.h"
#include "../common/little_endian.h"

#include <pcl/cad_tracking/common/input_error.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

// The ONI layout, as OpenNI 2.2's OniFile reads it (Source/Drivers/OniFile/DataRecords.h): a 24-byte header
// ("NI10", version as 2 x u8 + u16 + u32, u64 largest timestamp, u32 largest node id), then records, all
// little-endian. A record is a header (u32 magic "NIR\0", type, node id, fields size (header included), payload size,
// undo position: u64, or u32 before format 1.0.1.0), its fields, then its payload.
constexpr std::uint64_t file_header_bytes = 24;
constexpr std::uint32_t record_magic = 0x0052494E;
enum RecordType : std::uint32_t
{
  node_added_1_0_0_4 = 0x02,
  int_property = 0x03,
  real_property = 0x04,
  string_property = 0x05,
  general_property = 0x06,
  node_removed = 0x07,
  node_data_begin = 0x08,
  node_state_ready = 0x09,
  new_data = 0x0A,
  end_of_recording = 0x0B,
  node_added_1_0_0_5 = 0x0C,
  node_added_current = 0x0D,
  seek_table = 0x0E,
};
// OniFile's record buffer (RECORD_MAX_SIZE): the largest new-data record header (28-byte header, an 80-character
// name with its NUL, u64 timestamp, u32 frame number) plus the largest frame.
constexpr std::uint64_t record_max_bytes = 28 + 81 + 8 + 4 + oni_max_frame_bytes;
constexpr std::uint32_t max_name_bytes = 80; // XN_MAX_NAME_LENGTH, NUL included
constexpr std::uint32_t max_property_name_bytes = 256;
// OpenNI 1 production node types that produce frames (OniFile's IsTypeGenerator).
constexpr std::uint32_t node_type_depth = 2;
constexpr std::uint32_t node_type_image = 3;
constexpr std::uint32_t node_type_ir = 5;

std::uint32_t
codecId(const char (&four)[5])
{
  return static_cast<std::uint32_t>(static_cast<unsigned char>(four[0])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(four[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(four[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(four[3])) << 24;
}

std::string
codecName(std::uint32_t id)
{
  std::string name;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((id >> (8 * i)) & 0xFF);
    name += (c >= 0x20 && c < 0x7F) ? c : '?';
  }
  return name;
}

/** A problem found at a byte offset; becomes an InputError with the path. */
struct Problem
{
  std::uint64_t offset;
  std::string what;
};

/** Reads a record's fields (past its header): little-endian integers and OniFile's strings (u32 size, NUL
 * included, then the bytes). */
class FieldReader
{
public:
  FieldReader(const std::vector<unsigned char>& bytes, std::uint64_t record_offset)
      : bytes_(bytes)
      , record_offset_(record_offset)
  {}

  std::uint64_t unsignedInteger(std::size_t size, const char* what)
  {
    need(size, what);
    const std::uint64_t value = littleEndian(bytes_.data() + position_, size);
    position_ += size;
    return value;
  }
  std::uint32_t u32(const char* what)
  {
    return static_cast<std::uint32_t>(unsignedInteger(4, what));
  }
  std::uint64_t u64(const char* what)
  {
    return unsignedInteger(8, what);
  }
  std::string string(const char* what, std::uint32_t max_bytes)
  {
    const std::uint32_t size = u32(what);
    if (size == 0 || size > max_bytes)
      throw Problem{record_offset_, std::string(what) + " has a length of " + std::to_string(size) +
                                        " bytes (1 to " + std::to_string(max_bytes) + " allowed)"};
    need(size, what);
    if (bytes_[position_ + size - 1] != 0 ||
        std::find(bytes_.begin() + static_cast<std::ptrdiff_t>(position_),
                  bytes_.begin() + static_cast<std::ptrdiff_t>(position_ + size - 1), 0) !=
            bytes_.begin() + static_cast<std::ptrdiff_t>(position_ + size - 1))
      throw Problem{record_offset_, std::string(what) + " is not a NUL-terminated string of its stated length"};
    std::string text(reinterpret_cast<const char*>(bytes_.data() + position_), size - 1);
    // Names only (nodes, properties): OniFile files property names in its string hash, which sums the name's chars
    // as signed values and indexes its bins with the sum, so a byte above 0x7F reads outside them (a crash found by
    // fuzz_depth_oni). Recorders write ASCII identifiers.
    if (!std::all_of(text.begin(), text.end(), [](char c) { return c > 0x20 && c < 0x7F; }))
      throw Problem{record_offset_, std::string(what) + " holds a byte that is not printable ASCII"};
    position_ += size;
    return text;
  }
  /** A property's value: u32 size, then that many bytes. */
  std::vector<unsigned char> sizedBytes(const char* what)
  {
    const std::uint32_t size = u32(what);
    need(size, what);
    std::vector<unsigned char> data(bytes_.begin() + static_cast<std::ptrdiff_t>(position_),
                                    bytes_.begin() + static_cast<std::ptrdiff_t>(position_ + size));
    position_ += size;
    return data;
  }

private:
  void need(std::uint64_t size, const char* what) const
  {
    if (size > bytes_.size() - position_)
      throw Problem{record_offset_, std::string(what) + " runs past the record's " + std::to_string(bytes_.size()) +
                                        " bytes of fields"};
  }

  const std::vector<unsigned char>& bytes_;
  std::uint64_t record_offset_;
  std::size_t position_ = 0;
};

/** Decodes OpenNI's 16z stream (Xn16zCodec; with `embedded_table`, 16zT, whose values index a table stored first)
 * without keeping the values: counts them, at most `max_values`, and fails where OniFile would read past the input
 * (a code cut off by the end), index past the table, or write past its output. Returns the count or a message. */
bool
decode16z(const std::vector<unsigned char>& in, bool embedded_table, std::uint64_t max_values, std::uint64_t& count,
          std::string& problem)
{
  count = 0;
  std::size_t i = 0;
  std::uint64_t table_size = std::numeric_limits<std::uint64_t>::max();
  if (embedded_table) {
    if (in.size() < 2) {
      problem = "is too short for its value table";
      return false;
    }
    table_size = littleEndian(in.data(), 2);
    i = 2 + 2 * static_cast<std::size_t>(table_size);
    if (i > in.size()) {
      problem = "states a value table of " + std::to_string(table_size) + " entries, longer than the frame";
      return false;
    }
  }
  if (in.size() - i < 2) {
    problem = "is too short for its first value";
    return false;
  }
  std::uint16_t value = static_cast<std::uint16_t>(littleEndian(in.data() + i, 2));
  i += 2;
  const auto emit = [&](std::uint64_t times) {
    if (value >= table_size) {
      problem = "indexes entry " + std::to_string(value) + " of a value table of " + std::to_string(table_size);
      return false;
    }
    count += times;
    if (count > max_values) {
      problem = "decodes to more than " + std::to_string(max_values) + " values";
      return false;
    }
    return true;
  };
  const auto subtract = [&](int delta) { value = static_cast<std::uint16_t>(value - delta); };
  if (!emit(1))
    return false;
  const std::size_t n = in.size();
  const auto cut = [&] {
    problem = "ends inside a code (byte " + std::to_string(i) + " of " + std::to_string(n) + ")";
    return false;
  };
  // A byte c after an escape: a signed difference (high bit set) or the high byte of a full value.
  const auto escaped = [&](std::size_t at) -> int {
    if (at >= n)
      return -1;
    const unsigned char c = in[at];
    if (c & 0x80) {
      subtract(static_cast<int>(c) - 192);
      return 1;
    }
    if (at + 1 >= n)
      return -1;
    value = static_cast<std::uint16_t>(c << 8 | in[at + 1]);
    return 2;
  };
  while (i < n) {
    const unsigned char b = in[i];
    if (b < 0xE0) {
      subtract((b >> 4) - 6);
      if (!emit(1))
        return false;
      const int low = b & 0x0F;
      if (low != 0x0F) {
        if (low != 0x0D) {
          subtract(low - 6);
          if (!emit(1))
            return false;
        }
        i += 1;
      } else {
        const int used = escaped(i + 1);
        if (used < 0)
          return cut();
        if (!emit(1))
          return false;
        i += 1 + static_cast<std::size_t>(used);
      }
    } else if (b == 0xFF) {
      const int used = escaped(i + 1);
      if (used < 0)
        return cut();
      if (!emit(1))
        return false;
      i += 1 + static_cast<std::size_t>(used);
    } else {
      // 0xE1..0xFE: the last value repeated twice per count (0xE0: none).
      if (!emit(2u * static_cast<unsigned>(b - 0xE0)))
        return false;
      i += 1;
    }
  }
  return true;
}

/** Decodes OpenNI's 8-bit Im8z stream the same way (its decoder in OniFile checks no output bound at all). */
bool
decode8z(const std::vector<unsigned char>& in, std::uint64_t max_bytes, std::uint64_t& count, std::string& problem)
{
  count = 0;
  const std::size_t n = in.size();
  if (n < 1) {
    problem = "is empty";
    return false;
  }
  const auto emit = [&](std::uint64_t times) {
    count += times;
    if (count > max_bytes) {
      problem = "decodes to more than " + std::to_string(max_bytes) + " bytes";
      return false;
    }
    return true;
  };
  std::size_t i = 1;
  if (!emit(1))
    return false;
  while (i < n) {
    const unsigned char b = in[i];
    std::size_t used = 1;
    std::uint64_t values = 0;
    if (b < 0xE0) {
      const int low = b & 0x0F;
      values = low == 0x0F ? 2 : low == 0x0D ? 1 : 2;
      used = low == 0x0F ? 2 : 1;
    } else if (b >= 0xF0) {
      if (i + 1 >= n) {
        problem = "ends inside a code (byte " + std::to_string(i) + " of " + std::to_string(n) + ")";
        return false;
      }
      const int low = in[i + 1] & 0x0F;
      values = low == 0x0D ? 1 : 2;
      used = low == 0x0F ? 3 : 2;
    } else {
      values = 2u * static_cast<unsigned>(b - 0xE0);
    }
    if (i + used > n) {
      problem = "ends inside a code (byte " + std::to_string(i) + " of " + std::to_string(n) + ")";
      return false;
    }
    if (!emit(values))
      return false;
    i += used;
  }
  return true;
}

struct NodeState
{
  bool added = false;
  bool active = false; // added and not yet removed
  bool ready = false;  // NODE_STATE_READY seen: OniFile creates the codec there
  OniNodeSummary summary;
  std::uint32_t codec = 0;
  bool frames_known = false; // the stated frame count: in NODE_ADDED, or (format 1.0.0.4) in NODE_DATA_BEGIN
  std::uint32_t stated_frames = 0;
  std::uint64_t seek_table_position = 0;
  std::uint64_t seek_table_found = 0; // position of this node's SEEK_TABLE record, 0 if none
  std::uint32_t mode_width = 0, mode_height = 0;
  bool cropping_stated = false;
  bool cropping = false;
  std::uint32_t crop_x = 0, crop_y = 0, crop_width = 0, crop_height = 0;
  std::uint64_t required_frame_bytes = 0; // oniRequiredFrameSize, 0 if not stated
};

bool
isGenerator(std::uint32_t node_type)
{
  return node_type == node_type_depth || node_type == node_type_image || node_type == node_type_ir;
}

} // namespace

OniRecordingSummary
checkOniRecording(const std::string& path)
{
  // No size cap: recordings run to gigabytes, and this check reads them by seeking, record by record, never whole.
  requireRegularFile(path, {"ONI recording"});
  std::ifstream file(path, std::ios::binary);
  if (!file)
    throw InputError(path, 0, "cannot open the ONI recording");
  file.seekg(0, std::ios::end);
  const std::streamoff end = file.tellg();
  if (end < 0)
    throw InputError(path, 0, "cannot read the ONI recording's size");
  const std::uint64_t file_bytes = static_cast<std::uint64_t>(end);
  const auto readAt = [&](std::uint64_t offset, unsigned char* into, std::uint64_t size) {
    file.clear();
    file.seekg(static_cast<std::streamoff>(offset));
    file.read(reinterpret_cast<char*>(into), static_cast<std::streamsize>(size));
    if (static_cast<std::uint64_t>(file.gcount()) != size)
      throw Problem{offset, "cannot read " + std::to_string(size) + " bytes here"};
  };

  OniRecordingSummary summary;
  try {
    if (file_bytes < file_header_bytes)
      throw Problem{0, "shorter (" + std::to_string(file_bytes) + " bytes) than an ONI header (24 bytes)"};
    std::array<unsigned char, file_header_bytes> header{};
    readAt(0, header.data(), header.size());
    if (std::memcmp(header.data(), "NI10", 4) != 0)
      throw Problem{0, "not an ONI recording (no NI10 signature)"};
    const unsigned major = header[4], minor = header[5];
    const unsigned maintenance = static_cast<unsigned>(littleEndian(header.data() + 6, 2));
    const std::uint32_t build = static_cast<std::uint32_t>(littleEndian(header.data() + 8, 4));
    summary.version = std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(maintenance) + "." +
                      std::to_string(build);
    // OniFile reads 1.0.0.4 to 1.0.1.0; below 1.0.1.0 the record header's undo position has 32 bits.
    const std::array<std::uint64_t, 4> version = {major, minor, maintenance, build};
    const std::array<std::uint64_t, 4> oldest = {1, 0, 0, 4}, newest = {1, 0, 1, 0}, wide = {1, 0, 1, 0};
    if (version < oldest || version > newest)
      throw Problem{4, "format version " + summary.version + ", which OpenNI2 cannot read (1.0.0.4 to 1.0.1.0)"};
    const bool narrow_header = version < wide;
    const std::uint64_t record_header_bytes = narrow_header ? 24 : 28;
    const std::uint64_t global_max_timestamp = littleEndian(header.data() + 12, 8);
    const std::uint64_t max_node_id = littleEndian(header.data() + 20, 4);
    if (max_node_id >= oni_max_node_count)
      throw Problem{20, "states node ids up to " + std::to_string(max_node_id) + " (at most " +
                            std::to_string(oni_max_node_count - 1) + " accepted; a recording has a few nodes)"};
    std::vector<NodeState> nodes(static_cast<std::size_t>(max_node_id) + 1);

    std::vector<unsigned char> record(record_header_bytes);
    std::vector<unsigned char> fields, payload;
    std::uint64_t position = file_header_bytes;
    for (;;) {
      if (file_bytes - position < record_header_bytes)
        throw Problem{position, "the recording ends without its END record (truncated: an unfinished recording?)"};
      readAt(position, record.data(), record_header_bytes);
      const std::uint32_t magic = static_cast<std::uint32_t>(littleEndian(record.data(), 4));
      const std::uint32_t type = static_cast<std::uint32_t>(littleEndian(record.data() + 4, 4));
      const std::uint32_t node_id = static_cast<std::uint32_t>(littleEndian(record.data() + 8, 4));
      const std::uint64_t fields_bytes = littleEndian(record.data() + 12, 4);
      const std::uint64_t payload_bytes = littleEndian(record.data() + 16, 4);
      const std::string where = "record of type " + std::to_string(type);
      if (magic != record_magic)
        throw Problem{position, "no record starts here (no NIR magic): a damaged recording"};
      if (fields_bytes < record_header_bytes || fields_bytes + payload_bytes > record_max_bytes)
        throw Problem{position, where + " states " + std::to_string(fields_bytes) + " bytes of fields and " +
                                    std::to_string(payload_bytes) + " of payload (OpenNI2 reads " +
                                    std::to_string(record_header_bytes) + " to " + std::to_string(record_max_bytes) +
                                    " bytes in all)"};
      if (fields_bytes + payload_bytes > file_bytes - position)
        throw Problem{position, where + " runs past the end of the file (truncated)"};
      fields.resize(static_cast<std::size_t>(fields_bytes - record_header_bytes));
      if (!fields.empty())
        readAt(position + record_header_bytes, fields.data(), fields.size());
      FieldReader reader(fields, position);

      if (type == end_of_recording)
        break;
      if (node_id >= nodes.size())
        throw Problem{position, where + " is for node " + std::to_string(node_id) + ", beyond the header's largest "
                                                                                     "node id " +
                                    std::to_string(max_node_id)};
      NodeState& node = nodes[node_id];
      const std::string node_name = "node " + std::to_string(node_id);
      const auto requireActive = [&] {
        if (!node.active)
          throw Problem{position, where + " is for " + node_name + ", which is not in the recording at this point"};
      };

      switch (type) {
      case node_added_1_0_0_4:
      case node_added_1_0_0_5:
      case node_added_current: {
        if (node.added)
          throw Problem{position, node_name + " is added a second time"};
        node.added = node.active = true;
        node.summary.id = node_id;
        node.summary.name = reader.string("the node's name", max_name_bytes);
        node.summary.node_type = reader.u32("the node's type");
        node.codec = reader.u32("the node's codec");
        node.summary.codec = codecName(node.codec);
        if (type != node_added_1_0_0_4) {
          node.stated_frames = reader.u32("the node's number of frames");
          node.frames_known = true;
          (void)reader.u64("the node's first timestamp");
          (void)reader.u64("the node's last timestamp");
        }
        if (type == node_added_current)
          node.seek_table_position = reader.unsignedInteger(narrow_header ? 4 : 8, "the node's seek table position");
        if (isGenerator(node.summary.node_type)) {
          const std::uint32_t codec = node.codec;
          const bool sixteen = codec == codecId("16zP") || codec == codecId("16zT");
          const bool known = codec == codecId("NONE") || sixteen ||
                             (node.summary.node_type != node_type_depth &&
                              (codec == codecId("JPEG") || codec == codecId("Im8z")));
          if (!known)
            throw Problem{position, "node '" + node.summary.name + "' is recorded with codec '" + node.summary.codec +
                                        "', which OpenNI2 cannot decode for this kind of stream"};
        }
        break;
      }
      case int_property:
      case real_property:
      case string_property:
      case general_property: {
        requireActive();
        const std::string name = reader.string("the property's name", max_property_name_bytes);
        const std::vector<unsigned char> value = reader.sizedBytes("the property's value");
        if ((type == int_property || type == real_property) && value.size() != 8)
          throw Problem{position, "property " + name + " holds " + std::to_string(value.size()) +
                                      " bytes, not the 8 of a number"};
        // OniFile's handlers of a frame-producing node's properties fail on a resolution or cropping window of
        // another size and on an image pixel format it does not know; a failing record stops its player thread
        // from reading on (the frames then never arrive), so those are errors here.
        const bool generator = isGenerator(node.summary.node_type);
        if (generator && name == "xnMapOutputMode") {
          if (value.size() != 12)
            throw Problem{position, "property xnMapOutputMode holds " + std::to_string(value.size()) +
                                        " bytes, not the 12 of a resolution and frame rate"};
          node.mode_width = static_cast<std::uint32_t>(littleEndian(value.data(), 4));
          node.mode_height = static_cast<std::uint32_t>(littleEndian(value.data() + 4, 4));
        } else if (generator && name == "xnCropping") {
          if (value.size() != 12)
            throw Problem{position, "property xnCropping holds " + std::to_string(value.size()) +
                                        " bytes, not the 12 of a cropping window"};
          node.cropping_stated = true;
          node.cropping = littleEndian(value.data(), 4) != 0;
          node.crop_x = static_cast<std::uint32_t>(littleEndian(value.data() + 4, 2));
          node.crop_y = static_cast<std::uint32_t>(littleEndian(value.data() + 6, 2));
          node.crop_width = static_cast<std::uint32_t>(littleEndian(value.data() + 8, 2));
          node.crop_height = static_cast<std::uint32_t>(littleEndian(value.data() + 10, 2));
        } else if (generator && node.summary.node_type != node_type_depth && name == "xnPixelFormat" &&
                   (littleEndian(value.data(), 8) < 1 || littleEndian(value.data(), 8) > 5)) {
          throw Problem{position, "property xnPixelFormat states pixel format " +
                                      std::to_string(littleEndian(value.data(), 8)) +
                                      ", which OpenNI2 does not know (1 to 5: RGB24, YUV422, GRAY8, GRAY16, MJPEG)"};
        } else if (node.summary.node_type == node_type_depth && name == "oniPixelFormat" &&
                   littleEndian(value.data(), 8) != 100 && littleEndian(value.data(), 8) != 101) {
          // OpenNI2 stores the value in its OniPixelFormat enum unchecked (reading it back is undefined behaviour
          // for a value outside the enum, UBSan found); the reader takes DEPTH_1_MM (100) or DEPTH_100_UM (101).
          throw Problem{position, "property oniPixelFormat states depth pixel format " +
                                      std::to_string(littleEndian(value.data(), 8)) +
                                      ", neither DEPTH_1_MM (100) nor DEPTH_100_UM (101)"};
        } else if (name == "oniRequiredFrameSize") {
          // OpenNI2 allocates every frame buffer of the stream with this size.
          node.required_frame_bytes = littleEndian(value.data(), 8);
          if (node.required_frame_bytes == 0 || node.required_frame_bytes > oni_max_frame_bytes)
            throw Problem{position, "property oniRequiredFrameSize states frames of " +
                                        std::to_string(node.required_frame_bytes) + " bytes (1 to " +
                                        std::to_string(oni_max_frame_bytes) + " accepted)"};
        }
        break;
      }
      case node_removed:
        requireActive();
        node.active = false;
        break;
      case node_state_ready:
        requireActive();
        node.ready = true;
        break;
      case node_data_begin:
        requireActive();
        if (!isGenerator(node.summary.node_type))
          throw Problem{position, "data begins for node '" + node.summary.name + "', which does not produce frames"};
        if (!node.frames_known) { // format 1.0.0.4 states the frame count here
          node.stated_frames = reader.u32("the node's number of frames");
          node.frames_known = true;
        }
        break;
      case new_data: {
        requireActive();
        if (!isGenerator(node.summary.node_type) || !node.ready)
          throw Problem{position, "a frame for node '" + node.summary.name + "', which " +
                                      (node.ready ? "does not produce frames" : "is not ready yet (no codec)")};
        const std::uint64_t timestamp = reader.u64("the frame's timestamp");
        const std::uint32_t frame_number = reader.u32("the frame's number");
        if (!node.frames_known || frame_number != node.summary.frames + 1 || frame_number > node.stated_frames)
          throw Problem{position, "frame number " + std::to_string(frame_number) + " of node '" +
                                      node.summary.name + "' where " + std::to_string(node.summary.frames + 1) +
                                      " was expected, of " + std::to_string(node.stated_frames) + " stated"};
        if (timestamp > global_max_timestamp)
          throw Problem{position, "a frame timestamp beyond the header's largest one"};
        if (payload_bytes == 0)
          throw Problem{position, "frame " + std::to_string(frame_number) + " holds no data"};
        payload.resize(static_cast<std::size_t>(payload_bytes));
        readAt(position + fields_bytes, payload.data(), payload.size());
        const std::string frame = "frame " + std::to_string(frame_number) + " of node '" + node.summary.name + "'";
        std::uint64_t decoded_bytes = payload_bytes;
        std::string problem;
        bool decoded = true;
        if (node.codec == codecId("16zP") || node.codec == codecId("16zT")) {
          std::uint64_t values = 0;
          decoded = decode16z(payload, node.codec == codecId("16zT"), oni_max_frame_bytes / 2, values, problem);
          decoded_bytes = 2 * values;
        } else if (node.codec == codecId("Im8z")) {
          decoded = decode8z(payload, oni_max_frame_bytes, decoded_bytes, problem);
        } else if (node.codec == codecId("JPEG")) {
          if (payload.size() < 4 || payload[0] != 0xFF || payload[1] != 0xD8) {
            decoded = false;
            problem = "does not start with a JPEG start-of-image marker";
          }
          decoded_bytes = 0; // libjpeg's to check, inside OniFile's codec
        }
        if (!decoded)
          throw Problem{position, frame + " (codec " + node.summary.codec + ") " + problem};
        if (decoded_bytes > oni_max_frame_bytes)
          throw Problem{position, frame + " holds " + std::to_string(decoded_bytes) + " bytes, more than OpenNI2's " +
                                      std::to_string(oni_max_frame_bytes)};
        if (node.summary.node_type == node_type_depth) {
          // OniFile hands a frame on only when its stream has a video mode and a cropping state.
          if (node.mode_width == 0 || node.mode_height == 0)
            throw Problem{position, frame + " comes before the node's resolution (xnMapOutputMode)"};
          if (!node.cropping_stated)
            throw Problem{position, frame + " comes before the node's cropping state (xnCropping), without which "
                                            "OpenNI2 drops its frames"};
          std::uint64_t width = node.mode_width, height = node.mode_height;
          if (node.cropping) {
            if (node.crop_width == 0 || node.crop_height == 0 || node.crop_x + node.crop_width > node.mode_width ||
                node.crop_y + node.crop_height > node.mode_height)
              throw Problem{position, frame + ": the cropping window lies outside the " +
                                          std::to_string(node.mode_width) + " x " + std::to_string(node.mode_height) +
                                          " image"};
            width = node.crop_width;
            height = node.crop_height;
          }
          if (decoded_bytes != 2 * width * height)
            throw Problem{position, frame + " holds " + std::to_string(decoded_bytes) + " bytes, not the " +
                                        std::to_string(2 * width * height) + " of a " + std::to_string(width) +
                                        " x " + std::to_string(height) + " depth image"};
          if (node.required_frame_bytes != 0 && node.required_frame_bytes < decoded_bytes)
            throw Problem{position, frame + " holds " + std::to_string(decoded_bytes) +
                                        " bytes, more than the stream's oniRequiredFrameSize (" +
                                        std::to_string(node.required_frame_bytes) + ")"};
          node.summary.width_px = static_cast<std::uint32_t>(width);
          node.summary.height_px = static_cast<std::uint32_t>(height);
        }
        ++node.summary.frames;
        break;
      }
      case seek_table: {
        if (!node.added)
          throw Problem{position, "a seek table for " + node_name + ", which the recording never adds"};
        const std::uint64_t entry_bytes = narrow_header ? 16 : 20;
        if (payload_bytes != (static_cast<std::uint64_t>(node.stated_frames) + 1) * entry_bytes)
          throw Problem{position, "the seek table of node '" + node.summary.name + "' holds " +
                                      std::to_string(payload_bytes) + " bytes, not one entry per frame plus one (" +
                                      std::to_string((static_cast<std::uint64_t>(node.stated_frames) + 1) *
                                                     entry_bytes) +
                                      ")"};
        node.seek_table_found = position;
        break;
      }
      default:
        throw Problem{position, "a record of unknown type " + std::to_string(type)};
      }
      position += fields_bytes + payload_bytes;
    }

    bool any_depth = false;
    for (const NodeState& node : nodes) {
      if (!node.added)
        continue;
      if (isGenerator(node.summary.node_type) && node.summary.frames != node.stated_frames)
        throw Problem{position, "node '" + node.summary.name + "' states " + std::to_string(node.stated_frames) +
                                    " frames but the recording holds " + std::to_string(node.summary.frames)};
      if (node.seek_table_position != 0 && node.seek_table_position != node.seek_table_found)
        throw Problem{position, "node '" + node.summary.name + "' points to a seek table at byte " +
                                    std::to_string(node.seek_table_position) + ", where there is none"};
      any_depth = any_depth || node.summary.node_type == node_type_depth;
      summary.nodes.push_back(node.summary);
    }
    if (!any_depth)
      throw Problem{position, "the recording holds no depth stream"};
  } catch (const Problem& problem) {
    throw InputError(path, 0, "at byte " + std::to_string(problem.offset) + ": " + problem.what);
  }
  return summary;
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
