// The AVBSLS BPN (paper 000, sec. 3.6, 4.6): trained on calibration samples it corrects what
// IBDMS gets wrong, its gradient is its derivative, and its weights file round-trips and
// refuses bad files with the file, the line and what was expected.

#include "touchline/localization/avbsls_bpn.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

#include "heap_counter.hpp"
#include "touchline/localization/avbsls.hpp"
#include "touchline/vision/ibdms.hpp"

namespace tl = touchline::localization;
namespace vision = touchline::vision;

namespace {

const double kFocal = 160.0 / std::tan(30.0 * M_PI / 180.0);

// A pinhole's F_H of the 20 cm pole, a cylinder: its silhouette spans 2 asin(R / d), so
// F_H = 2 f R / sqrt(d^2 - R^2), which IBDMS's F proportional to 1 / (D_K + D_OP) gets wrong
// near the pole (the least-squares IBDMS fit of it is 0.15 cm RMS off, 0.4 cm at worst).
double cylinder_f_h(double d_cm) { return 2.0 * kFocal * 10.0 / std::sqrt(d_cm * d_cm - 100.0); }

struct Calibrated {
  vision::IbdmsAxis axis;
  std::vector<tl::BpnSample> train, held_out;
};

Calibrated near_calibration() {
  Calibrated c;
  std::vector<vision::IbdmsSample> s;
  for (int d = 30; d <= 190; d += 2) s.push_back({double(d), cylinder_f_h(d)});
  c.axis = vision::ibdms_axis_fit(s, 320.0, 20.0);
  for (const auto& x : s) c.train.push_back({x.length_px, c.axis.distance_cm(x.length_px, c.axis.d_op_cm), x.distance_cm});
  for (int d = 31; d < 190; d += 2) {
    const double f = cylinder_f_h(d);
    c.held_out.push_back({f, c.axis.distance_cm(f, c.axis.d_op_cm), double(d)});
  }
  return c;
}

double ibdms_rms(const std::vector<tl::BpnSample>& s) {
  double sum = 0.0;
  for (const auto& x : s) sum += std::pow(x.first_cm - x.true_cm, 2);
  return std::sqrt(sum / static_cast<double>(s.size()));
}

std::string temp_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("avbsls_bpn_test_" + name + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST(AvbslsBpn, LearnsWhatIbdmsGetsWrongOnHeldOutDistances) {
  const auto c = near_calibration();
  const auto net = tl::AvbslsBpn::train(c.train, 20000, 0.1, 1);
  const double before = ibdms_rms(c.held_out), after = net.rms_cm(c.held_out);
  std::printf("near mode, cylinder pole: IBDMS RMS %.3f cm on held-out distances, with the BPN %.3f cm (training %.3f)\n",
              before, after, net.rms_cm(c.train));
  EXPECT_GT(before, 0.1);
  EXPECT_LT(after, before / 4.0);
}

TEST(AvbslsBpn, TheGradientIsTheDerivative) {
  const auto c = near_calibration();
  const auto net = tl::AvbslsBpn::train(c.train, 2000, 0.1, 2);
  for (const auto& s : c.held_out) {
    const auto g = net.gradient(s.length_px, s.first_cm);
    const double h0 = 1e-4, h1 = 1e-3;
    const double n0 = (net.refine(s.length_px + h0, s.first_cm) - net.refine(s.length_px - h0, s.first_cm)) / (2 * h0);
    const double n1 = (net.refine(s.length_px, s.first_cm + h1) - net.refine(s.length_px, s.first_cm - h1)) / (2 * h1);
    EXPECT_NEAR(g[0], n0, 1e-6 + 1e-6 * std::abs(n0));
    EXPECT_NEAR(g[1], n1, 1e-6 + 1e-6 * std::abs(n1));
  }
}

TEST(AvbslsBpn, RefinesTheFixAndItsCovarianceFollows) {
  const auto c = near_calibration();
  tl::AvbslsTables tables;
  tables.pan_offset_deg = tl::LookupTable1D::constant(0.0);
  tl::AvbslsCamera camera;
  camera.horizontal = c.axis;
  camera.vertical = c.axis;  // unused: near mode only
  tl::Avbsls plain(tables, camera, {0.5, 0.5, 0.005});
  tl::Avbsls refined(tables, camera, {0.5, 0.5, 0.005});
  tl::AvbslsBpns bpns;
  bpns.near = tl::AvbslsBpn::train(c.train, 20000, 0.1, 1);
  refined.set_refinement(bpns);
  double worst_plain = 0.0, worst_refined = 0.0;
  for (int d = 35; d <= 185; d += 10) {
    tl::AvbslsInput in;
    in.f_h_px = cylinder_f_h(d);
    in.x_c_px = 160.0;
    in.landmark = {0.0, 0.0};
    in.heading_rad = 0.0;  // the pole straight ahead, along +x
    const auto a = plain.locate(in);
    const std::uint64_t before = touchline::testing::heap_allocations();
    const auto b = refined.locate(in);
    EXPECT_EQ(touchline::testing::heap_allocations(), before) << "locate with the BPN allocates";
    ASSERT_TRUE(a.valid && b.valid);
    EXPECT_EQ(b.mode, tl::AvbslsMode::near);
    worst_plain = std::max(worst_plain, std::abs(-a.estimate.pose.x_m * 100.0 - d));
    worst_refined = std::max(worst_refined, std::abs(-b.estimate.pose.x_m * 100.0 - d));
    // Along the line of sight the variance is (dD/dF sigma)^2: the network's slope, not IBDMS's.
    const double h = 1e-3;
    const double slope = (bpns.near->refine(in.f_h_px + h, c.axis.distance_cm(in.f_h_px + h, c.axis.d_op_cm)) -
                          bpns.near->refine(in.f_h_px - h, c.axis.distance_cm(in.f_h_px - h, c.axis.d_op_cm))) /
                         (2 * h) / 100.0;
    EXPECT_NEAR(std::sqrt(b.estimate.cov(0, 0)), std::abs(slope) * 0.5, 1e-6);
  }
  std::printf("near-mode fixes: worst range error %.2f cm by IBDMS, %.2f cm with the BPN\n", worst_plain, worst_refined);
  EXPECT_LT(worst_refined, worst_plain / 3.0);
}

TEST(AvbslsBpn, TheWeightsFileRoundTripsAndBadFilesAreRefusedClearly) {
  const auto c = near_calibration();
  tl::AvbslsBpns bpns;
  bpns.mid = tl::AvbslsBpn::train(c.train, 50, 0.1, 3);
  const auto path = (std::filesystem::temp_directory_path() / "avbsls_bpn_test_weights.toml").string();
  tl::save_avbsls_bpns(path, bpns, "test");
  const auto back = tl::load_avbsls_bpns(path);
  EXPECT_FALSE(back.near);
  ASSERT_TRUE(back.mid);
  for (const auto& s : c.held_out) EXPECT_DOUBLE_EQ(back.mid->refine(s.length_px, s.first_cm), bpns.mid->refine(s.length_px, s.first_cm));

  const auto expect_error = [](const std::string& name, const std::string& text, const std::string& where) {
    const auto p = temp_file(name, text);
    try {
      (void)tl::load_avbsls_bpns(p);
      ADD_FAILURE() << name << ": no error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(p + ":" + where), std::string::npos) << e.what();
    }
  };
  const std::string head = "[near]\nin_lo = [1, 2]\nin_hi = [3, 4]\nout_range = [-1, 1]\n";
  expect_error("empty", "# nothing\n", "1: expected a [near] or a [mid] network, found neither");
  expect_error("short", "[near]\nin_lo = [1]\n", "2: near.in_lo: expected an array of 2 numbers, found an array of 1");
  expect_error("hidden", head + "hidden = [[1, 2, 3]]\noutput = []\n",
               "5: near.hidden: expected 10 arrays of 3 weights (one per hidden neuron), found an array of 1");
  expect_error("string", "[mid]\nin_lo = [1, \"x\"]\n", "2: mid.in_lo[1]: expected a finite number, found a string");
  expect_error("toml", "[near\n", "1: not valid TOML");

  EXPECT_THROW((void)tl::AvbslsBpn::train(std::span(c.train).first(2), 10), std::invalid_argument);
  EXPECT_THROW((void)tl::AvbslsBpn::train(c.train, 0), std::invalid_argument);
}

// `touchline localize train-bpn` on a calibration CSV: writes weights the method loads, and
// they refine the distances; a bad CSV is a failure (exit 1) naming the file.
TEST(AvbslsBpn, TheTrainBpnCommandWritesWeightsThatRefineTheDistances) {
  const auto dir = std::filesystem::temp_directory_path() / "avbsls_bpn_cli";
  std::filesystem::create_directories(dir);
  const auto csv = dir / "samples.csv";
  {
    std::ofstream f(csv);
    f << "distance_cm,f_h,f_v\n";
    for (int d = 30; d <= 400; d += 5) {
      char line[96];
      if (d <= 190)
        std::snprintf(line, sizeof line, "%d,%.4f,\n", d, cylinder_f_h(d));
      else
        std::snprintf(line, sizeof line, "%d,,%.4f\n", d, kFocal * 60.0 / (d - 10.0));  // the cylinder's front edge
      f << line;
    }
  }
  const auto weights = dir / "bpn.toml";
  std::filesystem::remove(weights);
  const auto run = [&](const std::string& args) {
    const std::string cmd = std::string("'") + TOUCHLINE_BINARY + "' localize train-bpn " + args + " >'" +
                            (dir / "out").string() + "' 2>'" + (dir / "err").string() + "' </dev/null";
    const int raw = std::system(cmd.c_str());
    std::ifstream e(dir / "err");
    return std::pair{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1,
                     std::string(std::istreambuf_iterator<char>(e), std::istreambuf_iterator<char>())};
  };
  const auto [status, err] = run("--samples '" + csv.string() + "' --epochs 5000 --out '" + weights.string() + "'");
  ASSERT_EQ(status, 0) << err;
  const auto bpns = tl::load_avbsls_bpns(weights);
  ASSERT_TRUE(bpns.near);
  ASSERT_TRUE(bpns.mid);
  const auto c = near_calibration();
  EXPECT_LT(bpns.near->rms_cm(c.held_out), ibdms_rms(c.held_out) / 3.0);

  const auto bad = dir / "bad.csv";
  std::ofstream(bad) << "distance_cm,f_h,f_v\n100,abc,\n";
  const auto [bad_status, bad_err] = run("--samples '" + bad.string() + "' --out '" + (dir / "x.toml").string() + "'");
  EXPECT_EQ(bad_status, 1);
  EXPECT_NE(bad_err.find(bad.string()), std::string::npos) << bad_err;
  EXPECT_EQ(run("--samples '" + csv.string() + "' --rate 0").first, 2);
}
