// The examples' command lines (CLI11, header-only, Debian libcli11-dev; the examples' dependency
// only, never the library's): strict numbers with a validated range, named choices, output and
// input paths checked before any work, and one main() wrapper that turns every error into a
// message and an exit code.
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

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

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

// The validator of a numeric flag: a number of type T (parse_number) inside `range`.
template <typename T>
CLI::Validator number_in(Interval<T> range, Infinity infinity = Infinity::Rejected) {
  return CLI::Validator(
      [range, infinity](std::string& text) -> std::string {
        T value{};
        std::string error = parse_number(text, value, infinity);
        if (!error.empty()) return error;
        const bool above_lo = range.lo_open ? value > range.lo : value >= range.lo;
        const bool below_hi = range.hi_open ? value < range.hi : value <= range.hi;
        if (!above_lo || !below_hi) return text + " is outside " + interval_text(range);
        return {};
      },
      "");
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

// --name VALUE: a number of type T in `range`, stored in `target` (whose value is the default).
template <typename T>
CLI::Option* add_number(CLI::App& app, const std::string& name, T& target, const std::string& description,
                        Interval<T> range, Infinity infinity = Infinity::Rejected) {
  CLI::Option* option = app.add_option_function<std::string>(
      name,
      [&target, infinity](const std::string& text) {
        if (!parse_number(text, target, infinity).empty()) throw CLI::ConversionError(text, "a number");
      },
      full_range(range) ? description : description + "; range " + interval_text(range));
  return option->check(number_in(range, infinity))
      ->type_name(number_type<T>())
      ->default_function([&target] { return number_text(target); })
      ->capture_default_str();
}

// --name VALUE, repeatable: every value a number of type T in `range`, appended to `target`.
template <typename T>
CLI::Option* add_numbers(CLI::App& app, const std::string& name, std::vector<T>& target,
                         const std::string& description, Interval<T> range) {
  CLI::Option* option = app.add_option_function<std::vector<std::string>>(
      name,
      [&target](const std::vector<std::string>& texts) {
        for (const std::string& text : texts) {
          T value{};
          if (!parse_number(text, value).empty()) throw CLI::ConversionError(text, "a number");
          target.push_back(value);
        }
      },
      description + "; range " + interval_text(range));
  return option->check(number_in(range))->type_name(number_type<T>())->allow_extra_args(false);
}

// --name CHOICE: one of the names of `choices`, its value stored in `target` (the default).
template <typename T>
CLI::Option* add_choice(CLI::App& app, const std::string& name, T& target,
                        std::vector<std::pair<std::string, T>> choices, const std::string& description) {
  std::string names;
  for (const auto& choice : choices) names += (names.empty() ? "" : "|") + choice.first;
  CLI::Option* option = app.add_option_function<std::string>(
      name,
      [&target, choices](const std::string& text) {
        for (const auto& [candidate, value] : choices) {
          if (candidate == text) target = value;
        }
      },
      description);
  auto check = CLI::Validator(
      [choices, names](std::string& text) -> std::string {
        for (const auto& choice : choices) {
          if (choice.first == text) return {};
        }
        return "'" + text + "' is not one of " + names;
      },
      "");
  return option->check(check)->type_name(names)->default_function([&target, choices] {
    for (const auto& [text, value] : choices) {
      if (value == target) return text;
    }
    return std::string();
  })->capture_default_str();
}

// The settings as a TOML config file (readable by --config): every option's current value, the
// defaults refreshed from their targets (so that values derived after parsing show).
inline std::string settings_text(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) option->capture_default_str();
  return app.config_to_str(true, false);
}

// ---- paths -----------------------------------------------------------------------------------

inline std::string errno_text(int error) { return std::generic_category().message(error); }

// Creates and removes a file `probe` (which must not exist); throws UsageError naming `flag` and
// `what` if that fails.
inline void probe_create(const std::filesystem::path& probe, const std::string& flag,
                         const std::filesystem::path& what) {
  std::FILE* f = std::fopen(probe.c_str(), "wx");
  if (f == nullptr) {
    const int error = errno;
    throw UsageError(flag + " " + what.string() + ": cannot write there (" + errno_text(error) + ")");
  }
  std::fclose(f);
  std::error_code ignored;
  std::filesystem::remove(probe, ignored);
}

enum class Parents { MustExist, Create };

// An output directory: created if missing (its parent must exist, or with every missing parent for
// Parents::Create: the examples' defaults under build/), and a file can be created in it.
inline void require_output_directory(const std::filesystem::path& dir, const std::string& flag,
                                     Parents parents = Parents::MustExist) {
  namespace fs = std::filesystem;
  if (dir.empty()) throw UsageError(flag + ": empty path");
  std::error_code error;
  const fs::file_status status = fs::status(dir, error);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) throw UsageError(flag + " " + dir.string() + ": exists and is not a directory");
  } else {
    const fs::path parent = dir.lexically_normal().has_parent_path() ? dir.lexically_normal().parent_path() : fs::path(".");
    if (parents == Parents::MustExist && !fs::is_directory(parent, error)) {
      throw UsageError(flag + " " + dir.string() + ": its parent " + parent.string() +
                       (fs::exists(parent, error) ? " is not a directory" : " does not exist"));
    }
    fs::create_directories(dir, error);
    if (error || !fs::is_directory(dir)) {
      throw UsageError(flag + " " + dir.string() + ": cannot create the directory (" +
                       (error ? error.message() : std::string("not created")) + ")");
    }
  }
  probe_create(dir / (".rlmpc-write-probe-" + std::to_string(::getpid())), flag, dir);
}

// The output directory of `flag`: a path given on the command line must have an existing parent;
// the default (under build/) is created with its parents.
inline void require_output_directory(const CLI::App& app, const std::string& flag, const std::filesystem::path& dir) {
  require_output_directory(dir, flag, app.count(flag) > 0 ? Parents::MustExist : Parents::Create);
}

// An output file: its directory exists and the file can be created (a new file is created and
// removed again) or, if it exists, is a regular file that can be opened for writing (unchanged).
inline void require_output_file(const std::filesystem::path& file, const std::string& flag) {
  namespace fs = std::filesystem;
  if (file.empty()) throw UsageError(flag + ": empty path");
  std::error_code error;
  const fs::file_status status = fs::status(file, error);
  if (fs::exists(status)) {
    if (!fs::is_regular_file(status)) throw UsageError(flag + " " + file.string() + ": exists and is not a regular file");
    std::FILE* f = std::fopen(file.c_str(), "a");  // append mode: the content stays as it is
    if (f == nullptr) {
      const int e = errno;
      throw UsageError(flag + " " + file.string() + ": cannot write there (" + errno_text(e) + ")");
    }
    std::fclose(f);
    return;
  }
  probe_create(file, flag, file);
}

// An input file: exists, is a regular file and can be opened for reading.
inline void require_input_file(const std::filesystem::path& file, const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::file_status status = fs::status(file, error);
  if (!fs::exists(status)) throw UsageError(flag + " " + file.string() + ": no such file");
  if (!fs::is_regular_file(status)) throw UsageError(flag + " " + file.string() + ": not a regular file");
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) {
    const int e = errno;
    throw UsageError(flag + " " + file.string() + ": cannot read it (" + errno_text(e) + ")");
  }
  std::fclose(f);
}

// ---- main --------------------------------------------------------------------------------

// Levenshtein distance, for "did you mean" on an unknown flag.
inline std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// "--strat: unknown flag (did you mean --start?)" for every unknown flag of argv.
inline void explain_unknown_flags(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.size() < 2 || arg[0] != '-' || (arg[1] != '-' && !std::isalpha(static_cast<unsigned char>(arg[1])))) continue;
    arg = arg.substr(0, arg.find('='));
    if (app.get_option_no_throw(arg) != nullptr || arg == "--help" || arg == "-h") continue;
    std::string best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    for (const CLI::Option* option : app.get_options()) {
      for (const std::string& name : option->get_lnames()) {
        const std::size_t d = edit_distance(arg, "--" + name);
        if (d < best_distance) {
          best_distance = d;
          best = "--" + name;
        }
      }
    }
    std::fprintf(stderr, "%s: %s: unknown flag", app.get_name().c_str(), arg.c_str());
    if (!best.empty() && best_distance <= std::max<std::size_t>(2, arg.size() / 3)) {
      std::fprintf(stderr, " (did you mean %s?)", best.c_str());
    }
    std::fprintf(stderr, "\n");
  }
}

// A CLI::App with the examples' conventions: defaults shown in --help, wide enough columns.
inline void configure(CLI::App& app) {
  app.option_defaults()->always_capture_default();
  app.get_formatter()->column_width(34);
  app.footer("Exit codes: 0 success, 1 the run failed, 2 a usage error (the message names the flag).");
}

// Parses argv into `app` and runs `work` (returning the exit code). --help: the usage, exit 0.
// A parse error or a UsageError: the message on stderr, exit 2. Any other exception: the message
// on stderr, exit 1. Nothing escapes to main's caller.
template <typename Work>
int run(CLI::App& app, int argc, char** argv, Work&& work) {
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      std::fputs(app.help().c_str(), stdout);
      return 0;
    } catch (const CLI::ExtrasError& e) {
      std::fprintf(stderr, "%s: %s\n", app.get_name().c_str(), e.what());
      explain_unknown_flags(app, argc, argv);
      std::fprintf(stderr, "Run with --help for the flags.\n");
      return kUsageError;
    } catch (const CLI::ConfigError& e) {
      std::fprintf(stderr, "%s: --config: %s\nRun with --help for the flags (the keys of the file).\n",
                   app.get_name().c_str(), e.what());
      return kUsageError;
    } catch (const CLI::ParseError& e) {
      std::fprintf(stderr, "%s: %s\nRun with --help for the flags.\n", app.get_name().c_str(), e.what());
      return kUsageError;
    }
    return std::forward<Work>(work)();
  } catch (const UsageError& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "%s: %s\n", app.get_name().c_str(), e.what());
    return kUsageError;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "%s: error: %s\n", app.get_name().c_str(), e.what());
    return kRunFailed;
  } catch (...) {
    std::fflush(stdout);
    std::fprintf(stderr, "%s: error: an unknown exception\n", app.get_name().c_str());
    return kRunFailed;
  }
}

}  // namespace rlmpc_examples
