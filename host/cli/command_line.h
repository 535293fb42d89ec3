#pragma once
// The command lines of semfuse and its tools, declared with CLI11: a
// program (or each of its commands) declares every option once on a
// CLI::App, with its type, range, default and help text, and CommandLine
// parses argv against the declarations. `--help` is generated from them
// (a usage line, the program's paragraphs, the options with their ranges
// and defaults); a usage error is one line on stderr and exit status 2:
//
//   semfuse reconstruct: --voxel-size: 0.5 not in range 0.005 .. 0.1 (see --help)
//
// Declaring an option (the variable's value at declaration is its default):
//
//   cmd.add_option("--voxel-size", tsdf.voxel_size, "voxel edge in metres")
//       ->type_name("M")->check(in_range(0.005f, 0.1f));
//
// Values with a grammar of their own (a memory size, START:END:STEP) are
// string options checked by their parser (parsed_by) and parsed again by
// the command, which then cannot fail.

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace semfuse::host {

// A usage error only the command itself can find (a --semantics SPEC the
// scan cannot serve, a class set the labels cannot use): one line naming
// the command, exit status 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// f(), with its std::invalid_argument turned into a UsageError: for values
// that are checked against the input rather than while parsing.
template <typename F>
decltype(auto) usage_checked(F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

class CommandLine {
 public:
  // A command's work, once its options are parsed: the exit status.
  using Body = std::function<int()>;

  // `program` names the program in the usage line and in messages;
  // `about` is the text --help prints under the usage line.
  CommandLine(const std::string& program, const std::string& about);

  // Where a program without commands declares its options.
  CLI::App& app() { return app_; }

  // A command (`semfuse reconstruct`): `summary` is its line in the
  // program's --help, `about` the text under its own usage line; options
  // are declared on the App returned. `body` runs when it is chosen.
  CLI::App& add_command(const std::string& name, const std::string& summary, const std::string& about, Body body);

  // Parses argv. An exit status when the program is done: 0 after --help
  // (printed to stdout) or --version, 2 after a usage error (one line on
  // stderr); nothing when it should go on.
  std::optional<int> parse(int argc, char** argv);

  // parse(), then the chosen command's body: its exit status, or 2 (one
  // line) when it throws a UsageError. Other exceptions pass through.
  // Without arguments the program's help goes to stderr, status 2.
  int run(int argc, char** argv);

 private:
  // "semfuse reconstruct", or the program alone before a command is chosen.
  std::string chosen_name() const;
  int usage_error(const std::string& message) const;

  CLI::App app_;
  std::map<const CLI::App*, Body> bodies_;
};

// --- Validators, for ->check(...). Each has a description, which --help
// shows beside the option's default.

namespace detail {

template <typename T>
std::string number_text(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    char text[64];
    return std::string(text, std::to_chars(text, text + sizeof(text), v).ptr);
  } else {
    return std::to_string(v);
  }
}

// "" when `text` is a whole number in [lo, hi], else why not (`range`
// follows the number). Decimal only, without a sign for positive numbers
// or leading zeros: CLI11 then reads the same number (it would take "010"
// as octal).
template <typename T>
std::string check_whole(const std::string& text, T lo, T hi, const std::string& range) {
  const bool negative = !text.empty() && text[0] == '-';
  const std::string digits = text.substr(negative ? 1 : 0);
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) {
    return "'" + text + "' is not a whole number";
  }
  if (digits.size() > 1 && digits[0] == '0') return "'" + text + "': write the number without leading zeros";
  unsigned long long magnitude = 0;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), magnitude);
  bool inside = error == std::errc();
  if (inside && negative) {
    constexpr unsigned long long kMostNegative = 1ull << 63;
    const long long value =
        magnitude == kMostNegative ? std::numeric_limits<long long>::min() : -static_cast<long long>(magnitude);
    inside = magnitude <= kMostNegative && std::cmp_greater_equal(value, lo) && std::cmp_less_equal(value, hi);
  } else if (inside) {
    inside = std::cmp_greater_equal(magnitude, lo) && std::cmp_less_equal(magnitude, hi);
  }
  return inside ? std::string() : text + " " + range;
}

// "" when `text` is a finite number within the bounds (above `lo` when
// `open_low`), else why not. Read as CLI11 reads it.
template <typename T>
std::string check_real(const std::string& text, T lo, bool open_low, T hi, const std::string& range) {
  T v{};
  if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
  const bool inside = std::isfinite(v) && (open_low ? v > lo : v >= lo) && v <= hi;
  return inside ? std::string() : text + " " + range;
}

// `range` follows a refused number in messages ("not in range 0 .. 16");
// `description` is what --help shows.
template <typename T>
CLI::Validator number_validator(T lo, bool open_low, T hi, std::string range, const std::string& description) {
  return CLI::Validator(
      [=](std::string& text) {
        if constexpr (std::is_integral_v<T>) {
          return check_whole(text, lo, hi, range);
        } else {
          return check_real(text, lo, open_low, hi, range);
        }
      },
      description);
}

}  // namespace detail

// Numbers from lo to hi, both included: "0.005 .. 0.1". Integral types
// take whole numbers only ("1e20", "2.5" and "-1" for an unsigned one are
// errors, not wrapped), floating-point ones refuse NaN and infinities.
template <typename T>
CLI::Validator in_range(T lo, T hi) {
  const std::string range = detail::number_text(lo) + " .. " + detail::number_text(hi);
  return detail::number_validator(lo, false, hi, "not in range " + range, range);
}

// Any whole number the type holds (a seed): as in_range, without bounds
// worth showing.
template <typename T>
CLI::Validator whole_number() {
  static_assert(std::is_integral_v<T>);
  return detail::number_validator(std::numeric_limits<T>::min(), false, std::numeric_limits<T>::max(),
                                  "is out of range", "a whole number");
}

// Numbers above lo, up to hi: "(0, 10]".
template <typename T>
CLI::Validator above(T lo, T hi) {
  static_assert(std::is_floating_point_v<T>, "above() is for real numbers; in_range(lo + 1, hi) for whole ones");
  const std::string range = "(" + detail::number_text(lo) + ", " + detail::number_text(hi) + "]";
  return detail::number_validator(lo, true, hi, "not in range " + range, range);
}

// Numbers above lo, with no upper bound but the type's: "above 0".
template <typename T>
CLI::Validator above(T lo) {
  static_assert(std::is_floating_point_v<T>, "above() is for real numbers; in_range(lo + 1, hi) for whole ones");
  const std::string range = "above " + detail::number_text(lo);
  return detail::number_validator(lo, true, std::numeric_limits<T>::max(), "is not " + range, range);
}

// `text` as a whole number from lo to hi; throws std::invalid_argument
// saying why not, as in_range does.
template <typename T>
T parse_whole(const std::string& text, T lo, T hi) {
  static_assert(std::is_integral_v<T>);
  const std::string why =
      detail::check_whole(text, lo, hi, "not in range " + detail::number_text(lo) + " .. " + detail::number_text(hi));
  if (!why.empty()) throw std::invalid_argument(why);
  T value{};
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

// Text that `parse` accepts: it throws std::invalid_argument, whose message
// is the error, for text it does not. `description` is what --help shows
// (empty: nothing).
CLI::Validator parsed_by(std::function<void(const std::string&)> parse, const std::string& description = "");

// "512M", "4G", "1.5G" (K, M, G, T: powers of 1024) or a plain number of
// MiB, in bytes; throws std::invalid_argument for anything else and for
// sizes that are not positive.
uint64_t parse_memory_size(const std::string& text);

}  // namespace semfuse::host
