// Writes a closed-loop log (eval/closed_loop.hpp) as CSV for plotting (the paper's Figure
// "simulationMpc"). Columns: t, x1..xNX, u1..uNU, reference (f_ref of the tracked state at t),
// status (to_string(PolicyStatus)); one row per sample, full double precision.
#pragma once

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"
#include "rlmpc/eval/closed_loop.hpp"

namespace rlmpc {

// Throws std::runtime_error if the file cannot be written. Set-up/reporting code, not hot path.
template <int NX, int NU, typename Scalar>
// Also throws std::invalid_argument (before opening the file) if log.steps does not fit the
// log's storage (a hand-made or resized log).
void write_csv(const ClosedLoopLog<NX, NU, Scalar>& log, const std::filesystem::path& path) {
  if (log.steps < 0 || log.steps > log.capacity() || log.state.cols() < log.steps ||
      log.input.cols() < log.steps || log.reference.cols() < log.steps ||
      log.status.size() < static_cast<std::size_t>(log.steps)) {
    RLMPC_THROW(std::invalid_argument, "write_csv: log.steps exceeds the log's storage");
  }
  std::FILE* file = std::fopen(path.string().c_str(), "w");
  if (file == nullptr) RLMPC_THROW(std::runtime_error, detail::message("write_csv: cannot open ", path.string()));
  std::fprintf(file, "t");
  for (int i = 0; i < NX; ++i) std::fprintf(file, ",x%d", i + 1);
  for (int i = 0; i < NU; ++i) std::fprintf(file, ",u%d", i + 1);
  std::fprintf(file, ",reference,status\n");
  for (int k = 0; k < log.steps; ++k) {
    std::fprintf(file, "%.17g", static_cast<double>(log.time(k)));
    for (int i = 0; i < NX; ++i) std::fprintf(file, ",%.17g", static_cast<double>(log.state(i, k)));
    for (int i = 0; i < NU; ++i) std::fprintf(file, ",%.17g", static_cast<double>(log.input(i, k)));
    std::fprintf(file, ",%.17g,%s\n", static_cast<double>(log.reference(k)),
                 to_string(log.status[static_cast<std::size_t>(k)]));
  }
  const bool ok = std::ferror(file) == 0;
  if (std::fclose(file) != 0 || !ok) {
    RLMPC_THROW(std::runtime_error, detail::message("write_csv: error writing ", path.string()));
  }
}

}  // namespace rlmpc
