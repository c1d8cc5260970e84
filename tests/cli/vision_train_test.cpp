// `touchline vision train` on data the test makes: rendered frames of the Ball Blaster
// field written as PPM, labels made from the renderer's truth (rectangles wholly of one
// class), then the held-out confusion the command prints, and the table it writes judged
// on a frame it never saw. Bad input: exit 2 with the file and line.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "touchline/image/ppm.hpp"
#include "touchline/vision/colour_table.hpp"
#include "vision_frames.hpp"

namespace vision = touchline::vision;
namespace hal = touchline::hal;
namespace tt = touchline::testing;
using ::testing::HasSubstr;

namespace {

struct Outcome {
  int status = -1;
  std::string out;
  std::string err;
};

Outcome run(const std::string& args, const std::filesystem::path& scratch) {
  const auto out_file = scratch / "stdout";
  const auto err_file = scratch / "stderr";
  const std::string command = std::string("'") + TOUCHLINE_BINARY + "' " + args + " >'" + out_file.string() + "' 2>'" +
                              err_file.string() + "' </dev/null";
  const int raw = std::system(command.c_str());
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out_file), slurp(err_file)};
}

touchline::mocks::SceneRenderer renderer() {
  return touchline::mocks::SceneRenderer(tt::ballblaster_field(),
                                         hal::CameraIntrinsics::from_fov(320, 240, hal::deg_to_rad(60.0)));
}

// Rectangles of 6 x 6 pixels wholly of one class (and away from its edges), at most
// `per_class` of each class per frame.
std::string regions_of(const tt::TestFrame& f, int per_class) {
  std::ostringstream out;
  std::array<int, vision::kMaxClasses> used{};
  for (int v = 1; v + 7 < f.height; v += 7)
    for (int u = 2; u + 8 < f.width; u += 7) {
      const auto c = f.truth_at(u, v);
      if (c == vision::kUnknown || used[c] >= per_class) continue;
      bool whole = true;
      for (int dv = 0; dv < 6 && whole; ++dv)
        for (int du = 0; du < 6 && whole; ++du) whole = f.interior(u + du, v + dv) && f.truth_at(u + du, v + dv) == c;
      if (!whole) continue;
      ++used[c];
      out << "[[image.region]]\nclass = \"" << vision::colour_class_name(c) << "\"\nrect = [" << u << ", " << v
          << ", 6, 6]\n";
    }
  return out.str();
}

class VisionTrain : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("vision_train_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_ / "images");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Four frames of both goals and the ball, and their labels.
  void make_data() {
    const auto r = renderer();
    const std::vector<tt::Shot> shots = {
        {{0.0, 0.0, 0.0}, 0.0, -0.3, {0.35, 0.05}},
        {{0.0, 0.0, hal::deg_to_rad(180.0)}, 0.0, -0.25, {-0.5, -0.1}},
        {{-0.3, 0.2, hal::deg_to_rad(-30.0)}, 0.0, -0.35, {0.0, 0.0}},
        {{0.3, -0.2, hal::deg_to_rad(150.0)}, 0.0, -0.2, {-0.1, 0.1}},
    };
    std::ofstream labels(dir_ / "labels.toml");
    labels << "# made by vision_train_test from the renderer's truth\n";
    for (std::size_t i = 0; i < shots.size(); ++i) {
      const auto f = tt::render_frame(r, shots[i], 2.0, 10 + i);
      const std::string name = "frame" + std::to_string(i) + ".ppm";
      ASSERT_EQ(touchline::image::write_ppm(dir_ / "images" / name, f.rgb, 320, 240), "");
      labels << "\n[[image]]\nfile = \"" << name << "\"\n" << regions_of(f, 60);
    }
  }
  std::string train_args(const std::string& extra = "") {
    return "vision train --images '" + (dir_ / "images").string() + "' --labels '" + (dir_ / "labels.toml").string() +
           "' --out '" + (dir_ / "table.lut").string() + "' " + extra;
  }
  std::filesystem::path dir_;
};

// The recall and precision the command printed for a class.
std::pair<double, double> printed(const std::string& out, const std::string& name) {
  const std::regex line("\\n" + name + " +[0-9]+ +([0-9.]+) +([0-9.]+)");
  std::smatch m;
  if (!std::regex_search(out, m, line)) return {-1.0, -1.0};
  return {std::stod(m[1]), std::stod(m[2])};
}

}  // namespace

TEST_F(VisionTrain, TrainsATableThatFindsTheBallInAFrameItNeverSaw) {
  make_data();
  const auto r = run(train_args("--holdout 0.25 --seed 3"), dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("held-out confusion:"));
  EXPECT_THAT(r.out, HasSubstr("wrote " + (dir_ / "table.lut").string()));
  for (const char* name : {"orange", "green", "white", "blue", "yellow"}) {
    const auto [recall, precision] = printed(r.out, name);
    EXPECT_GT(recall, 0.95) << name << "\n" << r.out;
    EXPECT_GT(precision, 0.95) << name << "\n" << r.out;
  }

  const auto table = vision::ColourTable::load(dir_ / "table.lut");
  auto f = tt::render_frame(renderer(), {{0.1, 0.1, hal::deg_to_rad(10.0)}, 0.0, -0.3, {0.6, 0.0}}, 2.0, 99);
  f.encode();
  vision::ClassImage img(f.width, f.height);
  table.classify(vision::YuyvView(f.yuyv.data(), f.width, f.height, 640), img);
  tt::Confusion c;
  tt::count(f, img, c);
  const auto orange = *vision::colour_class_named("orange");
  EXPECT_GT(c.recall(orange), 0.9);
  EXPECT_GT(c.precision(orange), 0.9);
}

TEST_F(VisionTrain, BadInputIsAUsageErrorNamingTheFileAndLine) {
  const auto r0 = run("vision train --help", dir_);
  EXPECT_EQ(r0.status, 0);
  EXPECT_THAT(r0.out, HasSubstr("--labels"));

  const std::vector<std::uint8_t> rgb(8 * 4 * 3, 100);
  ASSERT_EQ(touchline::image::write_ppm(dir_ / "images" / "a.ppm", rgb, 8, 4), "");
  std::ofstream(dir_ / "labels.toml") << "[[image]]\nfile = \"a.ppm\"\n[[image.region]]\nclass = \"mauve\"\nrect = [0, 0, 2, 2]\n";
  auto r = run(train_args(), dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("labels.toml:4: class \"mauve\" is not a field colour"));

  std::ofstream(dir_ / "labels.toml", std::ios::trunc)
      << "[[image]]\nfile = \"a.ppm\"\n[[image.region]]\nclass = \"grey\"\nrect = [4, 0, 6, 2]\n";
  r = run(train_args(), dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("labels.toml:5: rect [4, 0, 6, 2] is not inside a.ppm (8 x 4)"));

  std::ofstream(dir_ / "labels.toml", std::ios::trunc)
      << "[[image]]\nfile = \"missing.ppm\"\n[[image.region]]\nclass = \"grey\"\nrect = [0, 0, 2, 2]\n";
  r = run(train_args(), dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("missing.ppm: cannot be read"));

  std::ofstream(dir_ / "labels.toml", std::ios::trunc) << "[[image]\n";
  r = run(train_args(), dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("labels.toml:1:"));

  // Too few pixels for the components: training fails, exit 1.
  std::ofstream(dir_ / "labels.toml", std::ios::trunc)
      << "[[image]]\nfile = \"a.ppm\"\n[[image.region]]\nclass = \"grey\"\nrect = [0, 0, 2, 2]\n";
  r = run(train_args("--holdout 0"), dir_);
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("training failed: class grey has 4 pixels"));

  r = run(train_args("--prior orange"), dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("expected <class>=<number>"));
}
