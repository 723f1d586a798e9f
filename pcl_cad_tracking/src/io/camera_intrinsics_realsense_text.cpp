// RealSense: the text rs-enumerate-devices -c prints.

#include "camera_intrinsics_realsense.h"

#include "../common/text_parsing.h"

#include <sstream>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

namespace {

struct RealSenseTextField
{
  std::string key;
  std::string value;
  int line = 0;
};

struct RealSenseTextBlock
{
  std::string stream;
  int width = 0;
  int height = 0;
  int line = 0; ///< of the "Intrinsic of" header
  bool available = true;
  std::vector<RealSenseTextField> fields;

  const RealSenseTextField* find(const std::string& key) const
  {
    for (const RealSenseTextField& field : fields)
      if (field.key == key)
        return &field;
    return nullptr;
  }

  bool sameValues(const RealSenseTextBlock& other) const
  {
    if (available != other.available || fields.size() != other.fields.size())
      return false;
    for (std::size_t i = 0; i < fields.size(); ++i)
      if (fields[i].key != other.fields[i].key || fields[i].value != other.fields[i].value)
        return false;
    return true;
  }
};

/** Header ` Intrinsic of "Depth" / 640x480 / {Z16}` (formats joined by '/'). */
RealSenseTextBlock
parseRealSenseHeader(const std::string& path, const std::string& text, int line)
{
  RealSenseTextBlock block;
  block.line = line;
  const std::size_t close = text.find('"', realsense_text_header.size());
  if (close == std::string::npos)
    throw InputError(path, line, "unterminated stream name in '" + excerpt(text) + "'");
  block.stream = text.substr(realsense_text_header.size(), close - realsense_text_header.size());
  std::string rest = detail::trimmed(text.substr(close + 1));
  if (rest.empty() || rest[0] != '/')
    throw InputError(path, line, "expected ' / WIDTHxHEIGHT / {FORMATS}' after the stream name");
  rest = detail::trimmed(rest.substr(1));
  const std::string size = detail::trimmed(rest.substr(0, rest.find('/')));
  const std::size_t x = size.find('x');
  if (x == std::string::npos || !detail::parseInt(size.substr(0, x), block.width) ||
      !detail::parseInt(size.substr(x + 1), block.height))
    throw InputError(path, line, "expected the stream size as WIDTHxHEIGHT, got '" + excerpt(size) + "'");
  return block;
}

std::vector<RealSenseTextBlock>
parseRealSenseText(const std::string& path, const std::string& content)
{
  std::vector<RealSenseTextBlock> blocks;
  std::istringstream stream(content);
  std::string raw;
  int line = 0;
  bool in_block = false;
  while (std::getline(stream, raw)) {
    ++line;
    const std::string text = detail::trimmed(raw);
    if (text.empty()) {
      in_block = false; // print() ends every block with a blank line
      continue;
    }
    if (text.compare(0, realsense_text_header.size(), realsense_text_header) == 0) {
      blocks.push_back(parseRealSenseHeader(path, text, line));
      in_block = true;
      continue;
    }
    if (!in_block)
      continue;
    if (text == "Intrinsic NOT available!") {
      blocks.back().available = false;
      in_block = false;
      continue;
    }
    const std::size_t colon = text.find(':');
    if (colon == std::string::npos) {
      in_block = false;
      continue;
    }
    RealSenseTextField field{detail::trimmed(text.substr(0, colon)), detail::trimmed(text.substr(colon + 1)), line};
    if (blocks.back().find(field.key) != nullptr)
      throw InputError(path, line,
                       "duplicate '" + excerpt(field.key) + ":' in the block of line " +
                           std::to_string(blocks.back().line));
    blocks.back().fields.push_back(std::move(field));
  }
  return blocks;
}

std::string
listRealSenseSizes(const std::vector<const RealSenseTextBlock*>& blocks)
{
  std::string sizes;
  for (const RealSenseTextBlock* block : blocks)
    sizes += (sizes.empty() ? "" : ", ") + sizeText(block->width, block->height) + " (line " +
             std::to_string(block->line) + ")";
  return sizes;
}

class RealSenseTextReader
{
public:
  RealSenseTextReader(std::string path, const RealSenseTextBlock& block)
      : path_(std::move(path))
      , block_(block)
  {}

  CameraIntrinsics read() const
  {
    if (!block_.available)
      throw InputError(path_, block_.line,
                       "rs-enumerate-devices printed 'Intrinsic NOT available!' for \"" + block_.stream + "\" " +
                           sizeText(block_.width, block_.height));
    CameraIntrinsics intrinsics;
    intrinsics.width = integer("Width");
    intrinsics.height = integer("Height");
    if (intrinsics.width != block_.width || intrinsics.height != block_.height)
      throw InputError(path_, field("Width").line,
                       "Width and Height " + sizeText(intrinsics.width, intrinsics.height) +
                           " contradict the block's header " + sizeText(block_.width, block_.height));
    intrinsics.cx = number("PPX", field("PPX").value);
    intrinsics.cy = number("PPY", field("PPY").value);
    intrinsics.fx = number("Fx", field("Fx").value);
    intrinsics.fy = number("Fy", field("Fy").value);

    const RealSenseTextField& model_field = field("Distortion");
    const std::optional<RealSenseModel> model = realSenseModelFromName(model_field.value);
    if (!model)
      throw InputError(path_, model_field.line, "unknown distortion model '" + excerpt(model_field.value) + "'");
    const RealSenseTextField& coeffs_field = field("Coeffs");
    std::istringstream stream(coeffs_field.value);
    std::vector<double> coeffs;
    std::string token;
    while (stream >> token)
      coeffs.push_back(number("Coeffs", token));
    if (coeffs.size() != 5)
      throw InputError(path_, coeffs_field.line,
                       "'Coeffs:' must hold 5 numbers (rs2_intrinsics::coeffs), got " + std::to_string(coeffs.size()));
    intrinsics.distortion = realSenseDistortion(path_, model_field.line, *model, coeffs);
    return intrinsics;
  }

private:
  const RealSenseTextField& field(const std::string& key) const
  {
    if (const RealSenseTextField* found = block_.find(key))
      return *found;
    throw InputError(path_, block_.line,
                     "missing '" + key + ":' in the block 'Intrinsic of \"" + block_.stream + "\" / " +
                         std::to_string(block_.width) + "x" + std::to_string(block_.height) + "'");
  }

  int integer(const std::string& key) const
  {
    const RealSenseTextField& found = field(key);
    int value = 0;
    if (!detail::parseInt(found.value, value))
      throw InputError(path_, found.line, "'" + key + ":' must be an integer, got '" + excerpt(found.value) + "'");
    return value;
  }

  double number(const std::string& key, const std::string& text) const
  {
    double value = 0.0;
    if (!detail::parseFiniteDouble(text, value))
      throw InputError(path_, field(key).line, "'" + key + ":' must be a finite number, got '" + excerpt(text) + "'");
    return value;
  }

  std::string path_;
  const RealSenseTextBlock& block_;
};

} // namespace

CameraIntrinsics
fromRealSenseText(const std::string& path, const std::string& content, int width, int height,
                  const std::string& stream_name)
{
  const std::vector<RealSenseTextBlock> blocks = parseRealSenseText(path, content);
  if (blocks.empty())
    throw InputError(path, 0, "no 'Intrinsic of \"...\"' block: expected the text that rs-enumerate-devices -c prints");
  std::vector<const RealSenseTextBlock*> of_stream;
  std::string streams;
  for (const RealSenseTextBlock& block : blocks) {
    if (block.stream == stream_name)
      of_stream.push_back(&block);
    else if (streams.find("\"" + block.stream + "\"") == std::string::npos)
      streams += (streams.empty() ? "\"" : ", \"") + block.stream + "\"";
  }
  if (of_stream.empty())
    throw InputError(path, 0, "no intrinsics of stream \"" + stream_name + "\" (the file has " + streams + ")");

  std::vector<const RealSenseTextBlock*> matching;
  for (const RealSenseTextBlock* block : of_stream)
    if ((width == 0 || block->width == width) && (height == 0 || block->height == height))
      matching.push_back(block);
  if (matching.empty())
    throw InputError(path, 0,
                     "no \"" + stream_name + "\" intrinsics for " + sizeText(width, height) + " (the file has " +
                         listRealSenseSizes(of_stream) + ")");
  // rs-enumerate-devices prints one block per distinct intrinsics; identical repeats (several devices of one model)
  // are harmless, anything else is a choice this reader will not make.
  for (const RealSenseTextBlock* block : matching)
    if (!block->sameValues(*matching.front()))
      throw InputError(path, 0,
                       "several different \"" + stream_name + "\" intrinsics fit: " + listRealSenseSizes(matching) +
                           (width == 0 || height == 0 ? "; pass the image width and height to pick one"
                                                      : "; the file must describe one camera"));
  const CameraIntrinsics intrinsics = RealSenseTextReader(path, *matching.front()).read();
  validateOrThrow(path, intrinsics);
  return intrinsics;
}

} // namespace intrinsics_io
} // namespace detail

} // namespace cad_tracking
} // namespace pcl
