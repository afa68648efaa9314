#pragma once
// The sequence loader (io/sequence.h) on corrupted files: a valid 2-frame 32x24 sequence is made
// in a scratch folder; the first input byte chooses which file the rest of the input replaces
// (0: frame 1's rgb PNG, 1: frame 1's depth PNG, 2: sequence.json, 3: rgb.txt, 4: depth.txt),
// then the sequence is opened, every frame loaded and the checksum taken.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_common.h"
#include "io/sequence.h"

namespace jr::fuzz::detail {

inline const std::filesystem::path& Dir() {
  static const std::filesystem::path dir = jr::fuzz::Scratch() / "seq";
  return dir;
}

// The pristine sequence's files, rewritten before every input.
struct Pristine {
  std::string sequence_json, rgb_txt, depth_txt;
  std::vector<uchar> rgb_png, depth_png;
};

inline const Pristine& Original() {
  static const Pristine p = [] {
    Pristine o;
    jr::SequenceInfo info;
    info.intrinsics.width = 32;
    info.intrinsics.height = 24;
    info.intrinsics.fx = info.intrinsics.fy = 30;
    info.intrinsics.cx = 15.5;
    info.intrinsics.cy = 11.5;
    info.has_sequence_json = true;
    o.sequence_json = jr::DumpJson(jr::SequenceInfoToJson(info));
    o.rgb_txt = "# rgb\n0.000000 rgb/0.png\n0.033333 rgb/1.png\n";
    o.depth_txt = "# depth\n0.000000 depth/0.png\n0.033333 depth/1.png\n";
    cv::Mat rgb(24, 32, CV_8UC3, cv::Scalar(10, 120, 200)),
        depth(24, 32, CV_16UC1, cv::Scalar(5000));
    cv::imencode(".png", rgb, o.rgb_png);
    cv::imencode(".png", depth, o.depth_png);
    std::filesystem::create_directories(Dir() / "rgb");
    std::filesystem::create_directories(Dir() / "depth");
    return o;
  }();
  return p;
}

inline void Put(const std::string& rel, const uint8_t* data, size_t size) {
  jr::fuzz::WriteBytes(Dir() / rel, data, size);
}
inline void Put(const std::string& rel, const std::string& s) {
  Put(rel, reinterpret_cast<const uint8_t*>(s.data()), s.size());
}
inline void Put(const std::string& rel, const std::vector<uchar>& v) {
  Put(rel, v.data(), v.size());
}

}  // namespace jr::fuzz::detail

namespace jr::fuzz {
// One input; returns normally unless it found a bug (then it aborts).
inline int FuzzSequenceOne(const uint8_t* data, size_t size) {
  using namespace detail;
  if (size == 0) return 0;
  const Pristine& o = Original();
  Put("sequence.json", o.sequence_json);
  Put("rgb.txt", o.rgb_txt);
  Put("depth.txt", o.depth_txt);
  for (const char* f : {"rgb/0.png", "rgb/1.png"}) Put(f, o.rgb_png);
  for (const char* f : {"depth/0.png", "depth/1.png"}) Put(f, o.depth_png);
  static const char* const kTargets[] = {"rgb/1.png", "depth/1.png", "sequence.json", "rgb.txt",
                                         "depth.txt"};
  Put(kTargets[data[0] % 5], data + 1, size - 1);
  jr::fuzz::ExpectOnlyJrErrors([&] {
    const jr::Sequence seq = jr::Sequence::Open(Dir());
    for (int i = 0; i < seq.NumFrames(); ++i) {
      try {
        const jr::RgbdFrame f = seq.Load(i);
        if (f.rgb.type() != CV_8UC3 || f.depth.type() != CV_32FC1 ||
            f.rgb.cols != seq.info().intrinsics.width ||
            f.depth.rows != seq.info().intrinsics.height) {
          std::fprintf(stderr, "finding: Load returned a frame that breaks its contract\n");
          std::abort();
        }
      } catch (const jr::Error&) {
        // a bad frame: the pipeline marks it lost and goes on (tests/pipeline)
      }
    }
    (void)seq.Checksum();
  });
  return 0;
}

}  // namespace jr::fuzz
