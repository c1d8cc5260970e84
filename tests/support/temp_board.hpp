#pragma once
// Board files written to a fresh temporary folder for a test, beside a copy of the
// repository's fields/ folder, so that `field = "ballblaster"` resolves as in boards/.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace touchline::testing {

inline std::filesystem::path source_dir() { return TOUCHLINE_SOURCE_DIR; }

class TempBoardDir {
 public:
  TempBoardDir() {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() /
           ("touchline-test-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
    std::filesystem::copy(source_dir() / "boards" / "fields", dir_ / "fields");
  }
  ~TempBoardDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempBoardDir(const TempBoardDir&) = delete;
  TempBoardDir& operator=(const TempBoardDir&) = delete;

  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const auto path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// The text of boards/sim.toml, for tests that change one line of a known-good board.
inline std::string sim_board_text() {
  std::ifstream in(source_dir() / "boards" / "sim.toml");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// `text` with the first occurrence of `from` replaced by `to` (which must occur).
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("test board lacks: " + from);
  return text.replace(at, from.size(), to);
}

// The 1-based line of the first occurrence of `needle` in `text`.
inline int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  if (at == std::string::npos) throw std::logic_error("test board lacks: " + needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

}  // namespace touchline::testing
