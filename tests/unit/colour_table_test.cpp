// The colour lookup table: conversions, tables from H,S boxes and from EM training,
// judged against rendered frames whose every pixel's class is known, the file format and
// its errors, and that classifying a frame allocates nothing.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "heap_counter.hpp"
#include "sim_fixtures.hpp"
#include "touchline/executive/virtual_clock.hpp"
#include "touchline/mocks/sim_camera.hpp"
#include "touchline/hal/geometry.hpp"
#include "touchline/vision/colour_space.hpp"
#include "touchline/vision/colour_table.hpp"
#include "vision_frames.hpp"

namespace vision = touchline::vision;
namespace hal = touchline::hal;
namespace mocks = touchline::mocks;
namespace tt = touchline::testing;
using ::testing::HasSubstr;

namespace {

using touchline::testing::cls;
using tt::frames_of;
using tt::judge;
using tt::labelled;
using tt::training_shots;

const std::vector<tt::Shot> kTestShots = {
    {{0.1, 0.1, hal::deg_to_rad(10.0)}, 0.0, -0.3, {0.6, 0.0}},
    {{-0.2, -0.1, hal::deg_to_rad(200.0)}, 0.0, -0.28, {-0.55, -0.2}},
};

}  // namespace

TEST(ColourSpace, YuvRoundTripsAndHsiOfPrimaries) {
  for (const auto& name : touchline::field::color_names()) {
    const auto c = *touchline::field::named_color(name);
    const auto back = vision::yuv_to_rgb(vision::rgb_to_yuv({c.r, c.g, c.b}));
    EXPECT_NEAR(back.r, c.r, 3) << name;
    EXPECT_NEAR(back.g, c.g, 3) << name;
    EXPECT_NEAR(back.b, c.b, 3) << name;
  }
  EXPECT_NEAR(vision::rgb_to_hsi({255, 0, 0}).h_deg, 0.0, 1e-9);
  EXPECT_NEAR(vision::rgb_to_hsi({0, 255, 0}).h_deg, 120.0, 1e-6);
  EXPECT_NEAR(vision::rgb_to_hsi({0, 0, 255}).h_deg, 240.0, 1e-6);
  EXPECT_NEAR(vision::rgb_to_hsi({0, 0, 255}).s, 1.0, 1e-9);
  EXPECT_NEAR(vision::rgb_to_hsi({100, 100, 100}).s, 0.0, 1e-9);
  EXPECT_NEAR(vision::rgb_to_hsi({90, 90, 90}).i, 90.0 / 255.0, 1e-9);
}

TEST(ColourSpace, YuyvPairsShareTheirMeanChroma) {
  const std::vector<std::uint8_t> rgb = {250, 120, 20, 250, 120, 20, 30, 140, 50, 30, 80, 200};
  std::vector<std::uint8_t> yuyv(8);
  vision::encode_yuyv(rgb, 4, 1, yuyv);
  const auto orange = vision::rgb_to_yuv({250, 120, 20});
  EXPECT_EQ(yuyv[0], orange.y);
  EXPECT_NEAR(yuyv[1], orange.u, 1);
  EXPECT_NEAR(yuyv[3], orange.v, 1);
  EXPECT_EQ(yuyv[6], vision::rgb_to_yuv({30, 80, 200}).y);
}

// The tests' frames are encoded as the simulated camera encodes its own: byte for byte the
// same YUYV, so what holds for them holds for SimCamera frames.
TEST(ColourSpace, EncodeYuyvIsTheSimulatedCamerasEncoding) {
  using namespace std::chrono_literals;
  touchline::executive::VirtualClock clock;
  auto wc = tt::quiet_world(1.83, 1.22, true);
  wc.robot.start = {-0.3, 0.1, 0.2};
  wc.ball.start_m = {0.1, 0.1};
  mocks::SimWorld world(wc);
  mocks::SimCameraConfig c;
  c.format = {320, 240, hal::PixelFormat::yuyv, 15.0};
  c.intrinsics = hal::CameraIntrinsics::from_fov(320, 240, hal::deg_to_rad(60.0));
  c.mount = {0.0, 0.12};
  c.on_head = false;
  c.fixed_tilt_rad = -0.3;
  c.noise_std = 0.0;
  c.motion_blur = false;
  mocks::SimCamera camera("head_camera", world, clock, tt::ballblaster_field(), c);
  ASSERT_TRUE(camera.configure().ok());
  ASSERT_TRUE(camera.start().ok());
  auto frame = camera.acquire(100ms);
  ASSERT_TRUE(frame.ok());
  std::vector<std::uint8_t> rgb;
  camera.render_clean(world.robot_pose(), 0.0, -0.3, rgb);
  std::vector<std::uint8_t> yuyv(320 * 240 * 2);
  vision::encode_yuyv(rgb, 320, 240, yuyv);
  ASSERT_EQ(frame->stride_bytes, 640U);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < yuyv.size(); ++i) differ += std::to_integer<std::uint8_t>(frame->data[i]) != yuyv[i];
  EXPECT_EQ(differ, 0U);
  // And the table reads the camera's frame in place.
  vision::ColourTable table;
  for (std::size_t i = 0; i < vision::kTableCells; ++i) table.set_cell(i, static_cast<vision::ColourClass>(i % 9));
  vision::ClassImage img(320, 240);
  const vision::YuyvView view(*frame);
  table.classify(view, img);
  EXPECT_EQ(img.at(101, 200), table.classify(vision::YuyvView(yuyv.data(), 320, 240, 640).at(101, 200)));
  camera.release(*frame);
}

TEST(ColourTable, IndexesByTheTopFiveBitsOfYuv) {
  EXPECT_EQ(vision::table_index(0, 0, 0), 0U);
  EXPECT_EQ(vision::table_index(255, 255, 255), vision::kTableCells - 1);
  EXPECT_EQ(vision::table_index(8, 16, 31), (1U << 10) | (2U << 5) | 3U);
  const auto c = vision::table_cell_centre(vision::table_index(8, 16, 31));
  EXPECT_EQ(c.y, 12);
  EXPECT_EQ(c.u, 20);
  EXPECT_EQ(c.v, 28);
}

// The AVBSLS way: classes as boxes in H and S (white and black by intensity as well).
TEST(ColourTable, HsBoxesClassifyARenderedFrame) {
  const std::vector<vision::HsBox> boxes = {
      {cls("orange"), 10.0, 35.0, 0.6, 1.0},
      {cls("yellow"), 40.0, 70.0, 0.5, 1.0},
      {cls("green"), 100.0, 160.0, 0.4, 1.0},
      {cls("blue"), 200.0, 250.0, 0.5, 1.0},
      {cls("white"), 0.0, 360.0, 0.0, 0.12, 0.8, 1.0},
  };
  const auto table = vision::ColourTable::from_hs_boxes(boxes);
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({250, 120, 20})), cls("orange"));
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({30, 140, 50})), cls("green"));
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({235, 235, 235})), cls("white"));
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({128, 128, 128})), vision::kUnknown);  // grey: no box
  // Brightness does not matter to H and S: a darker orange is still orange.
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({160, 77, 13})), cls("orange"));

  const auto c = judge(table, frames_of(kTestShots, 50));
  for (const char* name : {"orange", "green", "white", "blue", "yellow"}) {
    EXPECT_GT(c.recall(cls(name)), 0.9) << name;
    EXPECT_GT(c.precision(cls(name)), 0.9) << name;
  }
}

TEST(ColourTable, TrainedTableClassifiesFramesItWasNotTrainedOn) {
  const auto train = frames_of(training_shots(), 1);
  vision::TrainOptions options;
  options.components = 2;
  const auto table = vision::ColourTable::train(labelled(train), options);
  const auto c = judge(table, frames_of(kTestShots, 100));
  for (const char* name : {"orange", "green", "white", "blue", "yellow"}) {
    EXPECT_GT(c.recall(cls(name)), 0.95) << name;
    EXPECT_GT(c.precision(cls(name)), 0.95) << name;
  }
  // A colour no class is near stays unknown: the sky, grey, pink.
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({175, 180, 190})), vision::kUnknown);
  EXPECT_EQ(table.classify(vision::rgb_to_yuv({240, 100, 180})), vision::kUnknown);
}

TEST(ColourTable, ALowerBallPriorShrinksTheBallsCells) {
  auto pixels = labelled(frames_of(training_shots(), 1));
  // Red pixels next to the orange: colours between them are decided by the priors.
  for (int i = 0; i < 3000; ++i) {
    pixels.push_back({vision::rgb_to_yuv({static_cast<std::uint8_t>(215 + i % 7), static_cast<std::uint8_t>(60 + i % 11),
                                          static_cast<std::uint8_t>(30 + i % 5)}),
                      cls("red")});
  }
  auto count = [](const vision::ColourTable& t, vision::ColourClass c) {
    std::size_t n = 0;
    for (auto x : t.cells()) n += x == c;
    return n;
  };
  vision::TrainOptions options;
  const auto plain = vision::ColourTable::train(pixels, options);
  options.prior_scale[cls("orange")] = 0.01;
  const auto cautious = vision::ColourTable::train(pixels, options);
  EXPECT_GT(count(plain, cls("orange")), 0U);
  EXPECT_LT(count(cautious, cls("orange")), count(plain, cls("orange")));
  EXPECT_GE(count(cautious, cls("red")), count(plain, cls("red")));
  // The ball is still the ball, only less of its fringe.
  const auto frames = frames_of(kTestShots, 100);
  const auto c_plain = judge(plain, frames), c_cautious = judge(cautious, frames);
  EXPECT_GT(c_cautious.recall(cls("orange")), 0.7);
  EXPECT_LE(c_cautious.recall(cls("orange")), c_plain.recall(cls("orange")));
  EXPECT_GE(c_cautious.precision(cls("orange")), c_plain.precision(cls("orange")));

  options.prior_scale[cls("orange")] = 1.0;
  options.min_posterior = 0.999;
  const auto strict = vision::ColourTable::train(pixels, options);
  EXPECT_GT(count(strict, vision::kUnknown), count(plain, vision::kUnknown));
}

TEST(ColourTable, TrainingWithTooFewPixelsIsAClearError) {
  std::vector<vision::LabelledPixel> pixels(5, {{100, 100, 100}, cls("grey")});
  vision::TrainOptions options;
  options.components = 3;
  try {
    (void)vision::ColourTable::train(pixels, options);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("grey"));
    EXPECT_THAT(e.what(), HasSubstr("5 pixels"));
  }
  EXPECT_THROW((void)vision::ColourTable::train({}, options), std::invalid_argument);
}

TEST(ColourTable, ClassifyingAFrameAllocatesNothingAndChecksSizes) {
  const auto frames = frames_of({kTestShots[0]}, 7);
  const auto& f = frames[0];
  vision::ColourTable table;
  for (std::size_t i = 0; i < vision::kTableCells; ++i) table.set_cell(i, static_cast<vision::ColourClass>(i % 5));
  vision::ClassImage img(f.width, f.height);
  const vision::YuyvView view(f.yuyv.data(), f.width, f.height, static_cast<std::size_t>(f.width) * 2);
  const auto before = tt::heap_allocations();
  table.classify(view, img);
  EXPECT_EQ(tt::heap_allocations(), before);
  for (int v : {0, 17, 239})
    for (int u : {0, 1, 100, 319}) EXPECT_EQ(img.at(u, v), table.classify(view.at(u, v)));
  vision::ClassImage wrong(10, 10);
  EXPECT_THROW(table.classify(view, wrong), std::invalid_argument);
}

class ColourTableFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("colour_table_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void spit(const std::filesystem::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }
  std::string load_error(const std::filesystem::path& p) {
    try {
      (void)vision::ColourTable::load(p);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path dir_;
};

TEST_F(ColourTableFile, SavesAndLoadsEveryCell) {
  vision::ColourTable table;
  for (std::size_t i = 0; i < vision::kTableCells; ++i) table.set_cell(i, static_cast<vision::ColourClass>((i * 7) % 10));
  const auto file = dir_ / "t.lut";
  table.save(file);
  const auto text = slurp(file);
  EXPECT_EQ(text.rfind("touchline-colour-table 1\nclasses ", 0), 0U);
  EXPECT_THAT(text, HasSubstr(" green white yellow blue orange"));
  const auto back = vision::ColourTable::load(file);
  EXPECT_EQ(back.cells(), table.cells());
}

TEST_F(ColourTableFile, ABadFileIsAnErrorNamingIt) {
  vision::ColourTable table;
  table.set_cell(5, cls("orange"));
  const auto good = dir_ / "good.lut";
  table.save(good);
  const std::string text = slurp(good);

  const auto truncated = dir_ / "truncated.lut";
  spit(truncated, text.substr(0, text.size() - 100));
  EXPECT_THAT(load_error(truncated), HasSubstr(truncated.string() + ": truncated"));

  const auto other = dir_ / "other.lut";
  spit(other, "P6\n320 240\n255\n");
  EXPECT_THAT(load_error(other), HasSubstr("not a colour table"));

  const auto version = dir_ / "version.lut";
  spit(version, "touchline-colour-table 7\n" + text.substr(text.find('\n') + 1));
  EXPECT_THAT(load_error(version), HasSubstr("version 7"));

  const auto mauve = dir_ / "mauve.lut";
  std::string renamed = text;
  renamed.replace(renamed.find("green"), 5, "mauve");
  spit(mauve, renamed);
  EXPECT_THAT(load_error(mauve), HasSubstr("\"mauve\", which is not a field colour"));

  const auto bad_cell = dir_ / "bad_cell.lut";
  std::string high = text;
  high[high.size() - 1] = static_cast<char>(200);
  spit(bad_cell, high);
  EXPECT_THAT(load_error(bad_cell), HasSubstr("cell 32767 holds class 200"));

  EXPECT_THAT(load_error(dir_ / "missing.lut"), HasSubstr("missing.lut: cannot be read"));
  EXPECT_EQ(vision::ColourTable::load(good).classify(vision::table_cell_centre(5)), cls("orange"));
}
