// The examples' command lines behind rlmpc_examples::CommandLine (cli.hpp): CLI11 in this one
// file, compiled once into the rlmpc_example_cli library that every example links.
#include "cli.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <exception>

#include <unistd.h>

#include <CLI/CLI.hpp>

namespace rlmpc_examples {

namespace {

std::string errno_text(int error) { return std::generic_category().message(error); }

// Creates and removes a file `probe` (which must not exist); throws UsageError naming `flag` and
// `what` if that fails.
void probe_create(const std::filesystem::path& probe, const std::string& flag, const std::filesystem::path& what) {
  std::FILE* f = std::fopen(probe.c_str(), "wx");
  if (f == nullptr) {
    const int error = errno;
    throw UsageError(flag + " " + what.string() + ": cannot write there (" + errno_text(error) + ")");
  }
  std::fclose(f);
  std::error_code ignored;
  std::filesystem::remove(probe, ignored);
}

// Levenshtein distance, for "did you mean" on an unknown flag.
std::size_t edit_distance(const std::string& a, const std::string& b) {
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
void explain_unknown_flags(const CLI::App& app, int argc, char** argv) {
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

}  // namespace

struct CommandLine::Parser {
  CLI::App app;
  Parser(const std::string& description, const std::string& name) : app(description, name) {}
  CLI::Option& option(const std::string& name) { return *app.get_option(name); }  // throws if unknown
};

CommandLine::CommandLine(const std::string& description, const std::string& name)
    : parser_(std::make_unique<Parser>(description, name)) {
  CLI::App& app = parser_->app;
  app.option_defaults()->always_capture_default();
  app.get_formatter()->column_width(34);
  app.footer("Exit codes: 0 success, 1 the run failed, 2 a usage error (the message names the flag).");
}

CommandLine::~CommandLine() = default;

void CommandLine::add_flag(const std::string& name, bool& target, const std::string& description) {
  parser_->app.add_flag(name, target, description);
}

void CommandLine::add_text(const std::string& name, std::string& target, const std::string& description,
                           const std::string& type_name) {
  parser_->app.add_option(name, target, description)->type_name(type_name);
}

void CommandLine::add_value(Value value) {
  CLI::App& app = parser_->app;
  CLI::Option* option = nullptr;
  // The check has run before the store (CLI11 validates, then calls the function), so a store that
  // fails is a value the check let through: a conversion error, not silently ignored.
  if (value.repeatable) {
    option = app.add_option_function<std::vector<std::string>>(
        value.name,
        [store = value.store](const std::vector<std::string>& texts) {
          for (const std::string& text : texts) {
            if (!store(text)) throw CLI::ConversionError(text, "a number");
          }
        },
        value.description);
    option->allow_extra_args(false);
  } else {
    option = app.add_option_function<std::string>(
        value.name,
        [store = value.store](const std::string& text) {
          if (!store(text)) throw CLI::ConversionError(text, "a number");
        },
        value.description);
  }
  option->check(CLI::Validator([check = value.check](std::string& text) { return check(text); }, ""))
      ->type_name(value.type_name);
  if (value.default_text) option->default_function(value.default_text)->capture_default_str();
}

void CommandLine::add_config_file(const std::string& name, const std::string& description) {
  parser_->app.set_config(name, "", description)->type_name("FILE");
  parser_->app.allow_config_extras(CLI::config_extras_mode::error);
}

void CommandLine::not_configurable(const std::string& name) { parser_->option(name).configurable(false); }

void CommandLine::excludes(const std::string& a, const std::string& b) {
  parser_->option(a).excludes(&parser_->option(b));  // both ways: CLI11 records it on b too
}

void CommandLine::clear_default(const std::string& name) {
  parser_->option(name).default_function([] { return std::string(); });
}

void CommandLine::set_column_width(std::size_t width) { parser_->app.get_formatter()->column_width(width); }

std::size_t CommandLine::count(const std::string& name) const { return parser_->app.count(name); }

std::string CommandLine::settings_text() {
  for (CLI::Option* option : parser_->app.get_options()) option->capture_default_str();
  return parser_->app.config_to_str(true, false);
}

int CommandLine::run(int argc, char** argv, const std::function<int()>& work) {
  CLI::App& app = parser_->app;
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
    return work();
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

// ---- paths -----------------------------------------------------------------------------------

// An output directory: created if missing (its parent must exist, or with every missing parent for
// Parents::Create: the examples' defaults under build/), and a file can be created in it.
void require_output_directory(const std::filesystem::path& dir, const std::string& flag, Parents parents) {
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

// An output file: its directory exists and the file can be created (a new file is created and
// removed again) or, if it exists, is a regular file that can be opened for writing (unchanged).
void require_output_file(const std::filesystem::path& file, const std::string& flag) {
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
void require_input_file(const std::filesystem::path& file, const std::string& flag) {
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


void require_output_directory(const CommandLine& cli, const std::string& flag, const std::filesystem::path& dir) {
  require_output_directory(dir, flag, cli.count(flag) > 0 ? Parents::MustExist : Parents::Create);
}

}  // namespace rlmpc_examples
