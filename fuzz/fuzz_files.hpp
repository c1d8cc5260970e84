#pragma once
// For fuzzers whose parser reads a file by name (board, field and log files): one
// directory per process, with the board folder's fields/, calibration/ and paths/ linked
// in (so that a board naming "fields/ballblaster.toml" finds it), and each input written
// to the same file in it.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace touchline::fuzz {

class FuzzFiles {
 public:
  FuzzFiles() : dir_(std::filesystem::temp_directory_path() / ("touchline-fuzz-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
#ifdef TOUCHLINE_SOURCE_DIR
    const std::filesystem::path boards = std::filesystem::path(TOUCHLINE_SOURCE_DIR) / "boards";
    for (const char* sub : {"fields", "calibration", "paths"}) {
      std::error_code ignored;
      std::filesystem::create_directory_symlink(boards / sub, dir_ / sub, ignored);
    }
#endif
  }
  ~FuzzFiles() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  FuzzFiles(const FuzzFiles&) = delete;
  FuzzFiles& operator=(const FuzzFiles&) = delete;

  // Writes the input to `name` in the directory, replacing what was there.
  std::filesystem::path write(const std::string& name, const std::uint8_t* data, std::size_t size) const {
    const auto path = dir_ / name;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path;
  }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// Says what went wrong on stderr, then traps (libFuzzer saves the input).
inline void fail_with(const char* format, const char* expected, const char* what) {
  std::fprintf(stderr, format, expected, what);
  std::fputc('\n', stderr);
  __builtin_trap();
}

// __builtin_trap() unless `condition`: libFuzzer reports it as a crash, with the input.
inline void check(bool condition) {
  if (!condition) __builtin_trap();
}

}  // namespace touchline::fuzz
