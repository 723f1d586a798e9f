#pragma once

// The example programs' command-line parser. pcl::console's find_switch / parse_argument accept what they should
// refuse: an unknown option (a typo) is ignored, "5cm" is read as 5, "abc" leaves the default, a list of the wrong
// length passes unseen, and the program exits 0 having done something else than asked. Here every argument must be
// claimed by an option the program asked for, and every value must read completely:
//
// - The program asks for each option it knows: flag(), value(), list(), text(), texts(), choice(). Each marks the
//   tokens it consumed; finish() then refuses whatever is left: an unknown option (with the nearest known one as a
//   suggestion), a stray argument.
// - A token that starts with '-' and a letter is an option (except -inf and -nan, which are refused as numbers),
//   anything else a value: "-3" and "-0.1,0.2" are values. So a value never starts with '-' and a letter, and an
//   option followed by another option is missing its value (a file named "-x" is given as "./-x").
// - An option given twice is an error (except texts(), for options that repeat, such as -model).
// - Numbers are read completely with std::from_chars: "abc", "5cm", "1e", "" and non-finite values are refused with
//   a message naming the option, the text and the unit expected; integers refuse fractions; ranges are checked.
// - Usage errors throw UsageError; main() catches it and returns reportUsageError(), which prints
//   "PROGRAM: message" and "run PROGRAM -h for the options" on stderr and returns 2.
//
// Header-only and free of PCL, so that tests can include it as well.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

/** \brief A command line the program cannot run with; reported as "PROGRAM: message", exit status 2. */
class UsageError : public std::invalid_argument
{
public:
  using std::invalid_argument::invalid_argument;
};

/** \brief What a number on the command line stands for, in messages, and the range it must lie in. */
struct Quantity
{
  std::string what{};    ///< the unit or meaning, e.g. "metres", "the number of frames"
  std::string example{}; ///< a valid value for messages, e.g. "0.05"; may be empty
  double lowest = -std::numeric_limits<double>::infinity();
  bool lowest_included = true;
  double highest = std::numeric_limits<double>::infinity();
  bool highest_included = true;

  Quantity atLeast(double value) const
  {
    Quantity q = *this;
    q.lowest = value;
    q.lowest_included = true;
    return q;
  }
  Quantity above(double value) const
  {
    Quantity q = *this;
    q.lowest = value;
    q.lowest_included = false;
    return q;
  }
  Quantity atMost(double value) const
  {
    Quantity q = *this;
    q.highest = value;
    q.highest_included = true;
    return q;
  }
  Quantity below(double value) const
  {
    Quantity q = *this;
    q.highest = value;
    q.highest_included = false;
    return q;
  }
};

/** \brief How many items a comma-separated list holds, and what they are, for messages. */
struct ListShape
{
  std::size_t min_items = 1;
  std::size_t max_items = std::numeric_limits<std::size_t>::max();
  std::string items;       ///< plural noun: "counts", "numbers"
  std::string description; ///< e.g. "coarsest first (the 3 pyramid levels)"; may be empty

  /** Exactly `count` items. */
  static ListShape exactly(std::size_t count, std::string items, std::string description = "")
  {
    return {count, count, std::move(items), std::move(description)};
  }
  /** At least `count` items. */
  static ListShape atLeast(std::size_t count, std::string items, std::string description = "")
  {
    return {count, std::numeric_limits<std::size_t>::max(), std::move(items), std::move(description)};
  }
};

namespace detail {

inline bool
isOptionToken(const std::string& token)
{
  if (token.size() < 2 || token[0] != '-')
    return false;
  if (token[1] == '-')
    return token.size() > 2; // "--help", "--sequence"; "--" alone is a stray argument
  if (!std::isalpha(static_cast<unsigned char>(token[1])))
    return false; // "-3", "-0.1,0.2", "-.5": negative numbers
  std::string lower;
  for (const char c : token)
    lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  // Values that a number option refuses with a message of its own rather than an "unknown option".
  return lower != "-inf" && lower != "-infinity" && lower != "-nan";
}

/** Optimal string alignment distance (Levenshtein plus transpositions of neighbours), for "did you mean". */
inline std::size_t
editDistance(const std::string& a, const std::string& b)
{
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1, 0));
  for (std::size_t i = 0; i <= a.size(); ++i)
    d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j)
    d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

/** Shortest text that reads back as `value` ("0.05", not "0.050000"). */
inline std::string
formatNumber(double value)
{
  char buffer[64];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

inline std::string
rangeText(const Quantity& q)
{
  const bool has_lowest = std::isfinite(q.lowest);
  const bool has_highest = std::isfinite(q.highest);
  if (has_lowest && has_highest && q.lowest_included && q.highest_included)
    return "between " + formatNumber(q.lowest) + " and " + formatNumber(q.highest);
  std::string text;
  if (has_lowest)
    text = (q.lowest_included ? "at least " : "more than ") + formatNumber(q.lowest);
  if (has_highest)
    text += (text.empty() ? "" : " and ") + std::string(q.highest_included ? "at most " : "less than ") +
            formatNumber(q.highest);
  return text;
}

inline bool
inRange(double value, const Quantity& q)
{
  const bool low_ok = q.lowest_included ? value >= q.lowest : value > q.lowest;
  const bool high_ok = q.highest_included ? value <= q.highest : value < q.highest;
  return low_ok && high_ok;
}

/** How a number's text reads: all of it as a finite double, or why not. */
enum class NumberText { number, not_a_number, not_finite, out_of_range };

/** Reads all of `text` as a finite double (a leading '+' is allowed; no spaces, no hexadecimal). */
inline NumberText
readDouble(const std::string& text, double& value)
{
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+')
    ++begin;
  if (begin == end || *begin == '+')
    return NumberText::not_a_number;
  double parsed = 0.0;
  const std::from_chars_result result = std::from_chars(begin, end, parsed, std::chars_format::general);
  if (result.ptr != end || (result.ec != std::errc() && result.ec != std::errc::result_out_of_range))
    return NumberText::not_a_number;
  if (result.ec == std::errc::result_out_of_range)
    return NumberText::out_of_range;
  if (!std::isfinite(parsed))
    return NumberText::not_finite;
  value = parsed;
  return NumberText::number;
}

} // namespace detail

/** \brief A program's command line: the options it asks for, checked strictly (see the top of this file). */
class CommandLine
{
public:
  /** \param[in] program the program's name for messages, e.g. "pcl_cad_track" (not argv[0], which may be a path) */
  CommandLine(int argc, const char* const* argv, std::string program)
      : program_(std::move(program))
  {
    for (int i = 1; i < argc; ++i)
      tokens_.emplace_back(argv[i]);
    consumed_.assign(tokens_.size(), false);
    takes_no_value_.assign(tokens_.size(), false);
  }

  const std::string& program() const
  {
    return program_;
  }

  /** \brief True when -h or --help is anywhere on the command line. */
  bool helpRequested() const
  {
    return std::any_of(tokens_.begin(), tokens_.end(),
                       [](const std::string& token) { return token == "-h" || token == "--help"; });
  }

  /** \brief True when no argument at all was given. */
  bool empty() const
  {
    return tokens_.empty();
  }

  /** \brief An option without a value. \return whether it was given */
  bool flag(const std::string& name)
  {
    const std::vector<std::size_t> at = occurrences(name, false);
    if (at.empty())
      return false;
    consumed_[at[0]] = true;
    takes_no_value_[at[0]] = true;
    return true;
  }

  /** \brief An option with one text value (a name, a path), left unchanged when the option is absent.
   * \param[in] what what the value is, for the message when it is missing, e.g. "an output folder" */
  bool text(const std::string& name, std::string& value, const std::string& what)
  {
    const std::vector<std::size_t> at = occurrences(name, false);
    if (at.empty())
      return false;
    value = takeValue(at[0], what);
    return true;
  }

  /** \brief An option that may be repeated, each with a text value, in command-line order. */
  std::vector<std::string> texts(const std::string& name, const std::string& what)
  {
    std::vector<std::string> values;
    for (const std::size_t index : occurrences(name, true))
      values.push_back(takeValue(index, what));
    return values;
  }

  /** \brief An option whose value is one of `choices`. */
  bool choice(const std::string& name, std::string& value, const std::vector<std::string>& choices)
  {
    const std::string expected = joinChoices(choices);
    std::string given;
    if (!text(name, given, expected))
      return false;
    if (std::find(choices.begin(), choices.end(), given) == choices.end()) {
      const std::string nearest = nearestOf(given, choices);
      fail(name + ": '" + given + "' is not one of " + expected +
           (nearest.empty() ? "" : "; did you mean " + nearest + "?"));
    }
    value = given;
    return true;
  }

  /** \brief An option whose value is `keyword` (such as "all") or a comma-separated list of `choices`, each checked
   * (no empty items, no repeats); the text is kept as given. */
  bool nameList(const std::string& name, std::string& value, const std::vector<std::string>& choices,
                const std::string& keyword)
  {
    const std::string expected = keyword + " or comma-separated names of " + joinList(choices, "");
    std::string given;
    if (!text(name, given, expected))
      return false;
    if (given != keyword) {
      std::vector<std::string> seen;
      for (std::size_t begin = 0;;) {
        const std::size_t comma = given.find(',', begin);
        const std::string item = given.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
        if (item.empty())
          fail(name + ": '" + given + "' has an empty name; separate names by single commas, without spaces");
        if (std::find(choices.begin(), choices.end(), item) == choices.end()) {
          const std::string nearest = nearestOf(item, choices);
          fail(name + ": '" + item + "' is not one of " + joinList(choices, "or") + " (or " + keyword + ")" +
               (nearest.empty() ? "" : "; did you mean " + nearest + "?"));
        }
        if (std::find(seen.begin(), seen.end(), item) != seen.end())
          fail(name + ": '" + item + "' is named twice in " + given);
        seen.push_back(item);
        if (comma == std::string::npos)
          break;
        begin = comma + 1;
      }
    }
    value = given;
    return true;
  }

  /** \brief An option with one number (int, float or double), read completely and range-checked. */
  template <typename Number> bool value(const std::string& name, Number& value, const Quantity& quantity)
  {
    static_assert(std::is_arithmetic<Number>::value, "value() reads numbers; use text() for text");
    const std::vector<std::size_t> at = occurrences(name, false);
    if (at.empty())
      return false;
    const std::string given = takeValue(at[0], numberDescription<Number>(quantity));
    value = readNumber<Number>(name, given, quantity, "");
    return true;
  }

  /** \brief An option with a comma-separated list of numbers ("10,5,4"), each read as value() reads one. */
  template <typename Number>
  bool list(const std::string& name, std::vector<Number>& values, const ListShape& shape, const Quantity& item)
  {
    const std::vector<std::size_t> at = occurrences(name, false);
    if (at.empty())
      return false;
    const std::string given = takeValue(at[0], countText(shape) + " separated by commas");
    values = readList<Number>(name, given, shape, item);
    return true;
  }

  /** \brief Reads `given`, the text of option `name`, as list() reads a list (for options whose value is a list or
   * a keyword, read first with text()). */
  template <typename Number>
  std::vector<Number> readList(const std::string& name, const std::string& given, const ListShape& shape,
                               const Quantity& item) const
  {
    std::vector<std::string> items;
    for (std::size_t begin = 0;;) {
      const std::size_t comma = given.find(',', begin);
      items.push_back(given.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
      if (comma == std::string::npos)
        break;
      begin = comma + 1;
    }
    if (items.size() < shape.min_items || items.size() > shape.max_items)
      fail(name + " needs " + countText(shape) + (shape.description.empty() ? "" : ", " + shape.description) +
           ", got " + std::to_string(items.size()) + ": " + given);
    std::vector<Number> parsed;
    for (std::size_t i = 0; i < items.size(); ++i)
      parsed.push_back(readNumber<Number>(
          name, items[i], item, items.size() > 1 ? " (item " + std::to_string(i + 1) + " of " + given + ")" : ""));
    return parsed;
  }

  /** \brief Whether `name` appears on the command line (asked for or not). */
  bool given(const std::string& name) const
  {
    return std::find(tokens_.begin(), tokens_.end(), name) != tokens_.end();
  }

  /** \brief Throws UsageError(message). */
  [[noreturn]] void fail(const std::string& message) const
  {
    throw UsageError(message);
  }

  /** \brief Refuses more than one of `names` together: "give -pose or -pose_file, not both". */
  void atMostOne(const std::vector<std::string>& names) const
  {
    std::vector<std::string> present;
    for (const std::string& name : names)
      if (given(name))
        present.push_back(name);
    if (present.size() > 1)
      fail(joinList(present, "and") + " exclude each other: give " + joinList(names, "or") +
           (names.size() == 2 ? ", not both" : ", only one"));
  }

  /** \brief Refuses some but not all of `names`, naming the missing ones.
   * \param[in] what what the group gives, e.g. "intrinsics as values (pixels)" */
  void allOrNone(const std::vector<std::string>& names, const std::string& what) const
  {
    std::vector<std::string> present, missing;
    for (const std::string& name : names)
      (given(name) ? present : missing).push_back(name);
    if (!present.empty() && !missing.empty())
      fail(joinList(present, "and") + " given without " + joinList(missing, "and") + ": " + what + " need all of " +
           joinList(names, ""));
  }

  /** \brief Runs `function` (a conversion of an option's text, such as parsing a pose) and reports what it throws
   * as a usage error. */
  template <typename Function> auto usage(Function&& function) const -> decltype(function())
  {
    try {
      return function();
    } catch (const UsageError&) {
      throw;
    } catch (const std::exception& error) {
      throw UsageError(error.what());
    }
  }

  /** \brief Refuses every argument no option claimed: unknown options (with the nearest known option as a
   * suggestion) and stray arguments. Call it after asking for every option and before doing any work. */
  void finish() const
  {
    for (std::size_t i = 0; i < tokens_.size(); ++i) {
      if (consumed_[i])
        continue;
      const std::string& token = tokens_[i];
      if (detail::isOptionToken(token))
        fail(unknownOptionMessage(token));
      std::string message = "unexpected argument '" + token + "'";
      if (i > 0 && takes_no_value_[i - 1])
        message += " after " + tokens_[i - 1] + ", which takes no value";
      else if (i == 0 || !consumed_[i - 1])
        message += " (every argument belongs to an option; see -h)";
      else
        message += " (an option takes one value; lists are separated by commas, without spaces)";
      fail(message);
    }
  }

  /** \brief Prints `error` as "PROGRAM: message" and the hint to -h on stderr. \return 2, the exit status */
  int reportUsageError(const std::exception& error) const
  {
    std::fprintf(stderr, "%s: %s\nrun %s -h for the options\n", program_.c_str(), error.what(), program_.c_str());
    return 2;
  }

private:
  /** Indexes of `name` among the option tokens; registers it as known; refuses a second one unless repeatable. */
  std::vector<std::size_t> occurrences(const std::string& name, bool repeatable)
  {
    if (std::find(known_.begin(), known_.end(), name) == known_.end())
      known_.push_back(name);
    std::vector<std::size_t> at;
    for (std::size_t i = 0; i < tokens_.size(); ++i)
      if (tokens_[i] == name)
        at.push_back(i);
    if (at.size() > 1 && !repeatable) {
      std::string values;
      for (const std::size_t index : at)
        if (index + 1 < tokens_.size() && !detail::isOptionToken(tokens_[index + 1]))
          values += (values.empty() ? "" : " and ") + tokens_[index + 1];
      fail(name + " given " + std::to_string(at.size()) + " times" + (values.empty() ? "" : " (" + values + ")") +
           "; give it once");
    }
    return at;
  }

  /** The value after the option at `index`; refuses a missing one. */
  std::string takeValue(std::size_t index, const std::string& what)
  {
    consumed_[index] = true;
    const std::size_t value_index = index + 1;
    if (value_index >= tokens_.size())
      fail(tokens_[index] + " needs a value: " + what);
    if (detail::isOptionToken(tokens_[value_index]))
      fail(tokens_[index] + " needs a value: " + what + " (got the option " + tokens_[value_index] + ")");
    consumed_[value_index] = true;
    return tokens_[value_index];
  }

  template <typename Number> static std::string numberDescription(const Quantity& q)
  {
    return q.what + (std::is_integral<Number>::value ? ", a whole number" : ", a number") +
           (q.example.empty() ? "" : ", e.g. " + q.example);
  }

  template <typename Number>
  Number readNumber(const std::string& name, const std::string& given, const Quantity& q,
                    const std::string& where) const
  {
    const std::string hint = "; give " + q.what +
                             (std::is_integral<Number>::value ? " as a whole number" : " as a plain number") +
                             (q.example.empty() ? "" : ", e.g. " + q.example);
    double number = 0.0;
    switch (detail::readDouble(given, number)) {
    case detail::NumberText::number:
      break;
    case detail::NumberText::not_a_number:
      fail(name + ": '" + given + "'" + where + " is not a number" + hint);
    case detail::NumberText::not_finite:
      fail(name + ": '" + given + "'" + where + " is not a finite number" + hint);
    case detail::NumberText::out_of_range:
      fail(name + ": '" + given + "'" + where + " is too large" + hint);
    }
    Number result{};
    if (std::is_integral<Number>::value) {
      const char* begin = given.data() + (given.size() > 0 && given[0] == '+' ? 1 : 0);
      const char* end = given.data() + given.size();
      long long whole = 0;
      const std::from_chars_result read = std::from_chars(begin, end, whole);
      if (read.ec != std::errc() || read.ptr != end)
        fail(name + ": '" + given + "'" + where + " is not a whole number" + hint);
      if (whole < static_cast<long long>(std::numeric_limits<Number>::min()) ||
          whole > static_cast<long long>(std::numeric_limits<Number>::max()))
        fail(name + ": '" + given + "'" + where + " is too large" + hint);
      result = static_cast<Number>(whole);
    } else {
      if (std::abs(number) > static_cast<double>(std::numeric_limits<Number>::max()))
        fail(name + ": '" + given + "'" + where + " is too large" + hint);
      result = static_cast<Number>(number);
    }
    if (!detail::inRange(static_cast<double>(result), q))
      fail(name + " must be " + detail::rangeText(q) + " (" + q.what + "), got " + given + where);
    return result;
  }

  static std::string countText(const ListShape& shape)
  {
    if (shape.min_items == shape.max_items)
      return std::to_string(shape.min_items) + " " + shape.items;
    if (shape.max_items == std::numeric_limits<std::size_t>::max())
      return "at least " + std::to_string(shape.min_items) + " " + shape.items;
    return std::to_string(shape.min_items) + " to " + std::to_string(shape.max_items) + " " + shape.items;
  }

  static std::string joinList(const std::vector<std::string>& names, const std::string& conjunction)
  {
    std::string text;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (i > 0)
        text += conjunction.empty() ? " " : (i + 1 == names.size() ? " " + conjunction + " " : ", ");
      text += names[i];
    }
    return text;
  }

  static std::string joinChoices(const std::vector<std::string>& choices)
  {
    return joinList(choices, "or");
  }

  /** The nearest of `candidates` to `given` when it is near enough to be a typo; empty otherwise. */
  static std::string nearestOf(const std::string& given, const std::vector<std::string>& candidates)
  {
    std::string best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    for (const std::string& candidate : candidates) {
      const std::size_t distance = detail::editDistance(given, candidate);
      if (distance < best_distance) {
        best = candidate;
        best_distance = distance;
      }
    }
    // A third of the name, at least 1 and at most 3 edits: "-sequense" finds -sequence, "-x" finds nothing.
    const std::size_t allowed = std::clamp<std::size_t>(given.size() / 3, 1, 3);
    return best_distance <= allowed ? best : "";
  }

  std::string unknownOptionMessage(const std::string& token) const
  {
    const std::size_t equals = token.find('=');
    if (equals != std::string::npos) {
      const std::string name = token.substr(0, equals);
      if (std::find(known_.begin(), known_.end(), name) != known_.end())
        return "unknown option " + token + "; write " + name + " " + token.substr(equals + 1) + " (a space, not '=')";
    }
    std::string candidate = token;
    if (token.rfind("--", 0) == 0) {
      const std::string single = token.substr(1);
      if (std::find(known_.begin(), known_.end(), single) != known_.end())
        return "unknown option " + token + "; did you mean " + single + "? (options start with one '-')";
      candidate = single;
    }
    const std::string nearest = nearestOf(candidate, known_);
    return "unknown option " + token + (nearest.empty() ? "" : "; did you mean " + nearest + "?");
  }

  std::string program_;
  std::vector<std::string> tokens_;
  std::vector<bool> consumed_;
  std::vector<bool> takes_no_value_; ///< flags, so that a stray argument after one can be explained
  std::vector<std::string> known_;   ///< every option asked for, for suggestions
};

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
