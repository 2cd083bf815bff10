// The examples' command lines: strict numbers with a validated range, named choices, output and
// input paths checked before any work, and one run() that turns every error into a message and an
// exit code. CLI11 (Debian libcli11-dev; the examples' dependency only, never the library's) does
// the parsing behind `CommandLine`, in examples/cli.cpp, compiled once for all examples: CLI11 is
// header-only and costs ~7 s of compile in every file that includes it (docs/architecture.md,
// "Build time", session 18), so no example includes it.
//
//   exit 0   success, or --help
//   exit 1   the run failed (an exception from the library, a write that failed, a safety stop)
//   exit 2   a usage error: unknown or misspelt flag, a value out of range or not a number of the
//            flag's type, an unknown choice, an output path that cannot be written, a missing or
//            unreadable input file (every message names the flag)
//
// Numbers are parsed with std::from_chars (the whole text must be a number of the flag's type:
// `--tau 0,005`, `--seconds 3x`, `--seed -1`, `99999999999` for an int, NaN are errors) and then
// checked against the flag's interval; the value stored is exactly from_chars' result.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace rlmpc_examples {

// A usage error found after parsing (an unwritable output, a missing input): exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline constexpr int kUsageError = 2;
inline constexpr int kRunFailed = 1;

enum class Infinity { Rejected, Allowed };

// An interval of a numeric flag: [lo, hi] with either end open.
template <typename T>
struct Interval {
  T lo;
  T hi;
  bool lo_open = false;
  bool hi_open = false;
};
template <typename T>
Interval<T> closed(T lo, T hi) { return {lo, hi, false, false}; }
template <typename T>
Interval<T> left_open(T lo, T hi) { return {lo, hi, true, false}; }  // (lo, hi]

// Shortest text that reads back as `value` ("0.005", "1e-05", "inf").
template <typename T>
std::string number_text(T value) {
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  }
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return error == std::errc() ? std::string(buffer, end) : std::string("?");
}

template <typename T>
std::string interval_text(const Interval<T>& r) {
  return std::string(r.lo_open ? "(" : "[") + number_text(r.lo) + ", " + number_text(r.hi) +
         (r.hi_open ? ")" : "]");
}

// Parses the whole of `text` as a T; an empty string on success, else what is wrong.
template <typename T>
std::string parse_number(const std::string& text, T& value, Infinity infinity = Infinity::Rejected) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, "parse_number reads numbers");
  const char* begin = text.data();
  const char* end = begin + text.size();
  const auto [stop, error] = std::from_chars(begin, end, value);
  bool ok = error == std::errc() && stop == end;  // empty text is an error of from_chars
  if constexpr (std::is_floating_point_v<T>) {
    ok = ok && !std::isnan(value) && (infinity == Infinity::Allowed || std::isfinite(value));
  }
  if (ok) return {};
  return "'" + text + "' is not " +
         (std::is_floating_point_v<T> ? (infinity == Infinity::Allowed ? "a number" : "a finite number")
          : std::is_signed_v<T>       ? "an integer in range"
                                      : "a non-negative integer in range");
}

// Whether `range` is every value of T (then --help shows no range).
template <typename T>
bool full_range(const Interval<T>& r) {
  return !r.lo_open && !r.hi_open && r.lo == std::numeric_limits<T>::lowest() && r.hi == std::numeric_limits<T>::max();
}

template <typename T>
const char* number_type() {
  if constexpr (std::is_floating_point_v<T>) return "NUMBER";
  else if constexpr (std::is_signed_v<T>) return "INT";
  else return "UINT";
}

// A command line with the examples' conventions: defaults shown in --help, ranges and choices in
// the flag's description, "did you mean" for a misspelt flag, exit codes as above.
class CommandLine {
 public:
  CommandLine(const std::string& description, const std::string& name);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  // --name: a switch, true when given.
  void add_flag(const std::string& name, bool& target, const std::string& description);
  // --name VALUE: any text (a path), shown as `type_name` in --help.
  void add_text(const std::string& name, std::string& target, const std::string& description,
                const std::string& type_name);

  // --name VALUE: a number of type T in `range`, stored in `target` (whose value is the default).
  template <typename T>
  void add_number(const std::string& name, T& target, const std::string& description, Interval<T> range,
                  Infinity infinity = Infinity::Rejected) {
    add_value({name, full_range(range) ? description : description + "; range " + interval_text(range),
               number_type<T>(), number_check(range, infinity),
               [&target, infinity](const std::string& text) { return parse_number(text, target, infinity).empty(); },
               [&target] { return number_text(target); }, false});
  }

  // --name VALUE, repeatable: every value a number of type T in `range`, appended to `target`.
  template <typename T>
  void add_numbers(const std::string& name, std::vector<T>& target, const std::string& description,
                   Interval<T> range) {
    add_value({name, description + "; range " + interval_text(range), number_type<T>(),
               number_check(range, Infinity::Rejected),
               [&target](const std::string& text) {
                 T value{};
                 if (!parse_number(text, value).empty()) return false;
                 target.push_back(value);
                 return true;
               },
               nullptr, true});
  }

  // --name CHOICE: one of the names of `choices`, its value stored in `target` (the default).
  template <typename T>
  void add_choice(const std::string& name, T& target, std::vector<std::pair<std::string, T>> choices,
                  const std::string& description) {
    std::string names;
    for (const auto& choice : choices) names += (names.empty() ? "" : "|") + choice.first;
    add_value({name, description, names,
               [choices, names](const std::string& text) -> std::string {
                 for (const auto& choice : choices) {
                   if (choice.first == text) return {};
                 }
                 return "'" + text + "' is not one of " + names;
               },
               [&target, choices](const std::string& text) {
                 for (const auto& [candidate, value] : choices) {
                   if (candidate == text) target = value;
                 }
                 return true;
               },
               [&target, choices] {
                 for (const auto& [text, value] : choices) {
                   if (value == target) return text;
                 }
                 return std::string();
               },
               false});
  }

  // --name FILE: read the other flags from a TOML/INI file (key = value, the flag names without
  // --); the command line wins, an unknown key is an error.
  void add_config_file(const std::string& name, const std::string& description);
  // The flag is neither read from a config file nor written by settings_text().
  void not_configurable(const std::string& name);
  // Flags `a` and `b` cannot be given together ("--a excludes --b").
  void excludes(const std::string& a, const std::string& b);
  // settings_text() writes `name` with an empty value.
  void clear_default(const std::string& name);
  // Width of --help's flag column (34 unless set).
  void set_column_width(std::size_t width);

  // How often `name` was given (0: its default stands).
  std::size_t count(const std::string& name) const;

  // The settings as a TOML config file (readable by the config flag): every flag's current value,
  // the defaults refreshed from their targets (so that values derived after parsing show).
  std::string settings_text();

  // Parses argv and runs `work` (returning the exit code). --help: the usage, exit 0. A parse
  // error or a UsageError: the message on stderr, exit 2. Any other exception: the message on
  // stderr, exit 1. Nothing escapes to main's caller.
  int run(int argc, char** argv, const std::function<int()>& work);

 private:
  // A flag with a value, every kind above reduced to text: `check` returns what is wrong with a
  // value (empty: nothing), `store` parses a checked value into the target, `default_text` shows
  // the target's value (null: no default), `repeatable` appends each occurrence.
  struct Value {
    std::string name, description, type_name;
    std::function<std::string(const std::string&)> check;
    std::function<bool(const std::string&)> store;
    std::function<std::string()> default_text;
    bool repeatable;
  };
  void add_value(Value value);

  template <typename T>
  static std::function<std::string(const std::string&)> number_check(Interval<T> range, Infinity infinity) {
    return [range, infinity](const std::string& text) -> std::string {
      T value{};
      std::string error = parse_number(text, value, infinity);
      if (!error.empty()) return error;
      const bool above_lo = range.lo_open ? value > range.lo : value >= range.lo;
      const bool below_hi = range.hi_open ? value < range.hi : value <= range.hi;
      if (!above_lo || !below_hi) return text + " is outside " + interval_text(range);
      return {};
    };
  }

  struct Parser;  // CLI11's App, in cli.cpp
  std::unique_ptr<Parser> parser_;
};

// ---- paths ---------------------------------------------------------------------------------
// (cli.cpp; each throws UsageError naming `flag`)

enum class Parents { MustExist, Create };

// An output directory: created if missing (its parent must exist, or with every missing parent for
// Parents::Create: the examples' defaults under build/), and a file can be created in it.
void require_output_directory(const std::filesystem::path& dir, const std::string& flag,
                              Parents parents = Parents::MustExist);

// The output directory of `flag`: a path given on the command line must have an existing parent;
// the default (under build/) is created with its parents.
void require_output_directory(const CommandLine& cli, const std::string& flag, const std::filesystem::path& dir);

// An output file: its directory exists and the file can be created (a new file is created and
// removed again) or, if it exists, is a regular file that can be opened for writing (unchanged).
void require_output_file(const std::filesystem::path& file, const std::string& flag);

// An input file: exists, is a regular file and can be opened for reading.
void require_input_file(const std::filesystem::path& file, const std::string& flag);

}  // namespace rlmpc_examples
