// The DNN path (ERSOW's SSD through cv::dnn) on a network this test writes itself, as Caffe
// files: a prototxt (text) and a caffemodel (protobuf's binary encoding, written by the few
// lines below). The network is no trained L-corner model (none is available here, and none
// could be trained honestly in a test): it pools the 300 x 300 blob into a 10 x 10 grid,
// scores each cell "bright" by a 1 x 1 convolution whose weights the test sets, predicts no
// box offsets (zero weights), and ends in the SSD layers (PriorBox, Softmax, DetectionOutput)
// that a real SSD-MobileNet ends in. So the test knows exactly what must come out: one
// detection at confidence above 0.5 for each bright cell, with its prior's box, in the
// frame's pixels, and nothing for cells that are not bright.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "touchline/vision/ssd_detector.hpp"

namespace hal = touchline::hal;
namespace vision = touchline::vision;

namespace {

// Protocol buffers' wire format: what a caffemodel is.
struct Proto {
  std::string bytes;
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      bytes.push_back(static_cast<char>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    bytes.push_back(static_cast<char>(v));
  }
  void key(int field, int wire) { varint(static_cast<std::uint64_t>(field) << 3 | static_cast<std::uint64_t>(wire)); }
  void message(int field, const std::string& body) {  // also strings
    key(field, 2);
    varint(body.size());
    bytes += body;
  }
  void packed_floats(int field, const std::vector<float>& v) {
    std::string body(v.size() * 4, '\0');
    std::memcpy(body.data(), v.data(), body.size());  // little-endian, as the format is
    message(field, body);
  }
  void packed_varints(int field, const std::vector<std::int64_t>& v) {
    Proto p;
    for (auto x : v) p.varint(static_cast<std::uint64_t>(x));
    message(field, p.bytes);
  }
};

// caffe.proto: BlobShape.dim = 1; BlobProto.shape = 7, .data = 5; LayerParameter.name = 1,
// .blobs = 7; NetParameter.layer = 100.
std::string blob(const std::vector<std::int64_t>& shape, const std::vector<float>& data) {
  Proto s, b;
  s.packed_varints(1, shape);
  b.message(7, s.bytes);
  b.packed_floats(5, data);
  return b.bytes;
}

std::string layer(const std::string& name, const std::vector<std::string>& blobs) {
  Proto l;
  l.message(1, name);
  for (const auto& b : blobs) l.message(7, b);
  return l.bytes;
}

const char* kPrototxt = R"(name: "bright_cells_ssd"
input: "data"
input_shape { dim: 1 dim: 3 dim: 300 dim: 300 }
layer { name: "pool" type: "Pooling" bottom: "data" top: "pool"
        pooling_param { pool: AVE kernel_size: 30 stride: 30 } }
layer { name: "conf" type: "Convolution" bottom: "pool" top: "conf"
        convolution_param { num_output: 2 kernel_size: 1 } }
layer { name: "loc" type: "Convolution" bottom: "pool" top: "loc"
        convolution_param { num_output: 4 kernel_size: 1 } }
layer { name: "conf_perm" type: "Permute" bottom: "conf" top: "conf_perm"
        permute_param { order: 0 order: 2 order: 3 order: 1 } }
layer { name: "conf_flat" type: "Flatten" bottom: "conf_perm" top: "conf_flat" flatten_param { axis: 1 } }
layer { name: "conf_reshape" type: "Reshape" bottom: "conf_flat" top: "conf_reshape"
        reshape_param { shape { dim: 0 dim: -1 dim: 2 } } }
layer { name: "conf_softmax" type: "Softmax" bottom: "conf_reshape" top: "conf_softmax" softmax_param { axis: 2 } }
layer { name: "conf_out" type: "Flatten" bottom: "conf_softmax" top: "conf_out" flatten_param { axis: 1 } }
layer { name: "loc_perm" type: "Permute" bottom: "loc" top: "loc_perm"
        permute_param { order: 0 order: 2 order: 3 order: 1 } }
layer { name: "loc_flat" type: "Flatten" bottom: "loc_perm" top: "loc_flat" flatten_param { axis: 1 } }
layer { name: "priors" type: "PriorBox" bottom: "pool" bottom: "data" top: "priors"
        prior_box_param { min_size: 30 clip: false variance: 0.1 variance: 0.1 variance: 0.2 variance: 0.2
                          step: 30 offset: 0.5 } }
layer { name: "detection_out" type: "DetectionOutput" bottom: "loc_flat" bottom: "conf_out" bottom: "priors"
        top: "detection_out"
        detection_output_param { num_classes: 2 share_location: true background_label_id: 0
                                 nms_param { nms_threshold: 0.45 top_k: 100 } code_type: CENTER_SIZE
                                 keep_top_k: 100 confidence_threshold: 0.01 } }
)";

struct Model {
  std::string prototxt, caffemodel;
  void remove() const { std::filesystem::remove_all(std::filesystem::path(prototxt).parent_path()); }
};

Model write_model() {
  const auto dir = std::filesystem::temp_directory_path() / ("touchline_ssd_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Model m{(dir / "net.prototxt").string(), (dir / "net.caffemodel").string()};
  std::ofstream(m.prototxt) << kPrototxt;
  // conf: background's logit 0; "bright"'s 8 * (mean of R, G, B) - 4 on the blob's [-1, 1]
  // values: a white cell scores 4 (softmax 0.98), green (about -0.6) -8.8 (0.0002).
  const float third = 8.0f / 3.0f;
  Proto net;
  net.message(100, layer("conf", {blob({2, 3, 1, 1}, {0, 0, 0, third, third, third}), blob({2}, {0.0f, -4.0f})}));
  net.message(100, layer("loc", {blob({4, 3, 1, 1}, std::vector<float>(12, 0.0f)), blob({4}, {0, 0, 0, 0})}));
  std::ofstream(m.caffemodel, std::ios::binary) << net.bytes;
  return m;
}

// An RGB24 frame, green, with white squares on the given cells of a 10 x 10 grid.
struct Frame {
  int width, height;
  std::vector<std::byte> rgb;
  hal::FrameView view() const {
    hal::FrameView v;
    v.data = rgb;
    v.width = static_cast<std::uint32_t>(width);
    v.height = static_cast<std::uint32_t>(height);
    v.stride_bytes = static_cast<std::uint32_t>(width * 3);
    v.pixel_format = hal::PixelFormat::rgb24;
    return v;
  }
};

// Grey cells (185 in each channel) score 8 * 0.451 - 4 = -0.39: softmax 0.40, under 0.5.
Frame frame_with(int width, int height, const std::vector<std::pair<int, int>>& cells,
                 const std::vector<std::pair<int, int>>& grey_cells = {}) {
  Frame f{width, height, std::vector<std::byte>(static_cast<std::size_t>(width) * height * 3)};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      bool white = false, grey = false;
      for (const auto& [cu, cv] : cells) white = white || (u * 10 / width == cu && v * 10 / height == cv);
      for (const auto& [cu, cv] : grey_cells) grey = grey || (u * 10 / width == cu && v * 10 / height == cv);
      std::byte* p = &f.rgb[(static_cast<std::size_t>(v) * width + u) * 3];
      p[0] = std::byte{static_cast<std::uint8_t>(white ? 250 : grey ? 185 : 30)};
      p[1] = std::byte{static_cast<std::uint8_t>(white ? 250 : grey ? 185 : 140)};
      p[2] = std::byte{static_cast<std::uint8_t>(white ? 250 : grey ? 185 : 40)};
    }
  }
  return f;
}

TEST(SsdDetector, FindsEachBrightCellWithItsPriorBox) {
  const Model m = write_model();
  vision::SsdDetector detector(m.prototxt, m.caffemodel, {});
  // 640 x 480: the blob resizes to 300 x 300, boxes come back in the frame's pixels.
  const Frame f = frame_with(640, 480, {{2, 3}, {7, 6}});
  std::array<vision::SsdDetection, 8> out;
  const std::size_t n = detector.detect(f.view(), out);
  ASSERT_EQ(n, 2u);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(out[i].class_id, 1);
    EXPECT_GT(out[i].confidence, 0.95f);
  }
  // Each box is its cell: 64 x 48 px.
  auto has_cell = [&](int cu, int cv) {
    for (std::size_t i = 0; i < n; ++i) {
      if (std::abs(out[i].left - cu * 64.0) < 1.0 && std::abs(out[i].right - (cu + 1) * 64.0) < 1.0 &&
          std::abs(out[i].top - cv * 48.0) < 1.0 && std::abs(out[i].bottom - (cv + 1) * 48.0) < 1.0) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(has_cell(2, 3));
  EXPECT_TRUE(has_cell(7, 6));
  m.remove();
}

TEST(SsdDetector, AppliesTheConfidenceThreshold) {
  const Model m = write_model();
  vision::SsdDetector detector(m.prototxt, m.caffemodel, {});
  std::array<vision::SsdDetection, 8> out;
  EXPECT_EQ(detector.detect(frame_with(300, 300, {}).view(), out), 0u);  // all green
  // A white cell and a grey one: at the paper's 0.5 only the white; at 0.3 both, best first.
  const Frame f = frame_with(300, 300, {{1, 1}}, {{5, 8}});
  ASSERT_EQ(detector.detect(f.view(), out), 1u);
  EXPECT_NEAR(out[0].left, 30.0, 1.0);
  vision::SsdDetector lax(m.prototxt, m.caffemodel, {300, 1.0 / 127.5, 127.5, 0.3f});
  ASSERT_EQ(lax.detect(f.view(), out), 2u);
  EXPECT_GT(out[0].confidence, 0.95f);
  EXPECT_NEAR(out[1].confidence, 0.403f, 0.02f);
  EXPECT_NEAR(out[1].left, 150.0, 1.0);
  EXPECT_NEAR(out[1].top, 240.0, 1.0);
  m.remove();
}

TEST(SsdDetector, NamesTheFilesItCannotRead) {
  try {
    vision::SsdDetector d("/nonexistent/net.prototxt", "/nonexistent/net.caffemodel", {});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/net.prototxt"), std::string::npos) << e.what();
  }
}

}  // namespace
