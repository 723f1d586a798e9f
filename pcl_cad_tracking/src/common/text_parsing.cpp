#include "text_parsing.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

bool
isBlank(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/** Drops one leading '+' unless another sign follows (from_chars takes no '+', and "+-1" is no number). */
std::string_view
withoutPlusSign(std::string_view token)
{
  if (token.size() > 1 && token.front() == '+' && token[1] != '-' && token[1] != '+')
    token.remove_prefix(1);
  return token;
}

} // namespace

std::string
trimmed(std::string_view text)
{
  while (!text.empty() && isBlank(text.front()))
    text.remove_prefix(1);
  while (!text.empty() && isBlank(text.back()))
    text.remove_suffix(1);
  return std::string(text);
}

std::string
lowerCase(std::string text)
{
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::vector<std::string>
splitWords(std::string_view text)
{
  std::vector<std::string> words;
  std::size_t begin = 0;
  while (begin < text.size()) {
    while (begin < text.size() && std::isspace(static_cast<unsigned char>(text[begin])))
      ++begin;
    std::size_t end = begin;
    while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end])))
      ++end;
    if (end > begin)
      words.emplace_back(text.substr(begin, end - begin));
    begin = end;
  }
  return words;
}

std::string
lowerCaseExtension(const std::string& path)
{
  const auto slash = path.find_last_of("/\\");
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return {};
  return lowerCase(path.substr(dot));
}

bool
parseFiniteDouble(std::string_view token, double& value)
{
  token = withoutPlusSign(token);
  if (token.empty())
    return false;
  const char* const end = token.data() + token.size();
  const std::from_chars_result result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end && std::isfinite(value);
}

std::vector<double>
parseNumberList(const std::string& text, const std::string& what)
{
  std::string separated = text;
  for (char& c : separated)
    if (c == ',' || c == ';')
      c = ' ';
  std::vector<double> values;
  for (const std::string& token : splitWords(separated)) {
    double value = 0.0;
    if (!parseFiniteDouble(token, value))
      throw std::invalid_argument(what + ": '" + token + "' is not a finite number");
    values.push_back(value);
  }
  return values;
}

bool
parseInt(std::string_view token, int& value)
{
  token = withoutPlusSign(token);
  if (token.empty())
    return false;
  const char* const end = token.data() + token.size();
  const std::from_chars_result result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
