// write_file_atomically(path, data, size): the one way the library replaces a file (issue 15,
// "Hardening"; used by save_weights and export_weights_header). The old file, if any, is replaced
// only by a complete new one; on any failure it is left byte-identical and no temporary remains.
//   1. a path that is a directory is refused;
//   2. a temporary `<path>.tmp.<pid>.<n>` is created in the same folder (so that the rename
//      stays inside one file system), exclusively (fopen "wbx": a name that exists is never
//      reused; up to 16 names are tried);
//   3. the bytes are written, flushed, fsync()ed (POSIX only, see below) and the file closed,
//      each step checked;
//   4. the old file's permissions are copied (best effort) and the temporary renamed over path
//      (std::filesystem::rename: an atomic replacement on POSIX).
// Throws std::runtime_error("<path>: <step> <temporary> failed: <system error text> ...").
// Set-up code (allocates, throws). A symbolic link at path is replaced, not followed.
#pragma once

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <system_error>

#if defined(__unix__) || defined(__APPLE__)
// POSIX only: getpid() for the temporary file's name and fsync() so that the renamed file's data
// are on disk before the rename is (without it a crash right after the save can leave an empty
// file on file systems with delayed allocation). Elsewhere a random process tag and no fsync:
// the replacement is still atomic, only not durable across a power cut.
#include <unistd.h>
#define RLMPC_ATOMIC_FILE_POSIX 1
#endif

#include "rlmpc/core/error.hpp"
#include "rlmpc/detail/message.hpp"

namespace rlmpc {
namespace detail {

inline std::string errno_text(int error) { return std::generic_category().message(error); }

// A name for a temporary file next to path, unique on the machine: path + ".tmp.<process>.<n>".
inline std::string temporary_path_for(const std::string& path) {
  static std::atomic<unsigned> counter{0};
#ifdef RLMPC_ATOMIC_FILE_POSIX
  static const long process = static_cast<long>(::getpid());
#else
  static const long process = static_cast<long>(std::random_device{}() & 0x7fffffffu);
#endif
  return message(path, ".tmp.", process, ".", counter.fetch_add(1));
}

}  // namespace detail

// Replaces path by the `size` bytes at `data` (header comment).
inline void write_file_atomically(const std::string& path, const void* data, std::size_t size) {
  namespace fs = std::filesystem;
  const auto error = [&](const std::string& why) { RLMPC_THROW(std::runtime_error, detail::message(path, ": ", why)); };
  std::error_code ec;
  if (fs::is_directory(path, ec)) error("is a directory, cannot write a file over it");

  std::string temporary;
  std::FILE* file = nullptr;
  int open_error = 0;
  for (int attempt = 0; attempt < 16 && file == nullptr; ++attempt) {
    temporary = detail::temporary_path_for(path);
    file = std::fopen(temporary.c_str(), "wbx");
    open_error = errno;
    if (file == nullptr && open_error != EEXIST) break;
  }
  if (file == nullptr) {
    error(detail::message("cannot create the temporary file ", temporary, ": ", detail::errno_text(open_error)));
  }
  const auto fail = [&](const char* step, int code) {
    if (file != nullptr) std::fclose(file);
    std::remove(temporary.c_str());
    error(detail::message(step, " ", temporary, " failed: ", detail::errno_text(code),
                          " (the old file, if any, is untouched)"));
  };
  errno = 0;
  if (std::fwrite(data, 1, size, file) != size) fail("writing", errno);
  if (std::fflush(file) != 0) fail("flushing", errno);
#ifdef RLMPC_ATOMIC_FILE_POSIX
  if (::fsync(::fileno(file)) != 0) fail("syncing", errno);
#endif
  const int closed = std::fclose(file);
  const int close_error = errno;
  file = nullptr;
  if (closed != 0) fail("closing", close_error);
  const fs::file_status old_status = fs::status(path, ec);
  if (!ec && fs::is_regular_file(old_status)) fs::permissions(temporary, old_status.permissions(), ec);
  fs::rename(temporary, path, ec);
  if (ec) {
    std::remove(temporary.c_str());
    error(detail::message("cannot rename the temporary file ", temporary, " over it: ", ec.message(),
                          " (the old file, if any, is untouched)"));
  }
}

}  // namespace rlmpc
