// jointrecon vocab: trains a VLAD vocabulary (k-means over SIFT descriptors) from sequences or
// from seeded procedural images (docs/frontend.md, "Vocabulary").
#include <algorithm>
#include <cstdio>
#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "cli/args.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/timer.h"
#include "frontend/points.h"
#include "frontend/procedural.h"
#include "frontend/vlad.h"
#include "io/sequence.h"

namespace jr::cli {

const char* CmdVocabSummary() {
  return "train a VLAD vocabulary from sequences or procedural images";
}

int CmdVocab(int argc, char** argv) {
  ArgParser p("vocab",
              "--out FILE [SEQ...] [--frames-per-seq N] [--synthetic N] [--k K] [--seed S]",
              "Trains a VLAD vocabulary (seeded k-means++ and Lloyd iterations) from the SIFT\n"
              "descriptors of evenly spaced frames of the given sequences and/or of N seeded\n"
              "procedural images. Train on sequences that are NOT the ones you score on.");
  p.Positional("SEQ", "sequence folders (any number)", false, true);
  p.Option("out", "FILE", "vocabulary file to write");
  p.Option("frames-per-seq", "N", "frames used per sequence, evenly spaced (default 20)");
  p.Option("synthetic", "N", "also use N procedural 640x480 images (default 0)");
  p.Option("k", "K", "vocabulary size (default 64)");
  p.Option("seed", "S", "k-means and procedural-image seed (default 1)");
  p.Option("max-samples", "N", "descriptors used by k-means at most (default 50000)");
  p.Option("iterations", "N", "Lloyd iterations at most (default 50)");
  p.Option("max-features", "N", "SIFT keypoints per image (default 1000)");
  p.Option("detector", "NAME", "sift (default) or orb: the front end's points.detector");
  p.Flag("root-sift", "train on RootSIFT descriptors (the front end must use points.root_sift)");
  p.Flag("quiet", "no progress output");
  if (!p.Parse(argc, argv)) return 0;
  const auto out = p.Get("out");
  if (!out) throw UsageError("--out FILE is required");
  const int frames_per_seq = static_cast<int>(p.GetInt("frames-per-seq", 20));
  const int synthetic = static_cast<int>(p.GetInt("synthetic", 0));
  if (frames_per_seq < 1) throw UsageError("--frames-per-seq must be >= 1");
  if (synthetic < 0) throw UsageError("--synthetic must be >= 0");
  if (p.positionals().empty() && synthetic == 0) {
    throw UsageError("give at least one SEQ or --synthetic N");
  }
  KMeansOptions km;
  km.k = static_cast<int>(p.GetInt("k", 64));
  km.seed = static_cast<uint64_t>(p.GetInt("seed", 1));
  km.max_samples = static_cast<int>(p.GetInt("max-samples", 50000));
  km.max_iterations = static_cast<int>(p.GetInt("iterations", 50));
  km.Check();
  PointOptions po;
  po.max_features = static_cast<int>(p.GetInt("max-features", 1000));
  po.root_sift = p.Has("root-sift");
  po.detector = p.GetOr("detector", "sift");
  po.Check();
  const bool quiet = p.Has("quiet");

  Timer timer;
  cv::Mat all(0, po.DescriptorDim(), CV_32F);
  std::string source;
  for (const std::string& dir : p.positionals()) {
    const Sequence seq = Sequence::Open(dir);
    const int n = seq.NumFrames();
    const int use = std::min(n, frames_per_seq);
    for (int i = 0; i < use; ++i) {
      const int frame =
          use == 1 ? 0 : static_cast<int>(static_cast<long long>(i) * (n - 1) / (use - 1));
      const RgbdFrame f = seq.Load(frame);
      all.push_back(ExtractPoints(f.rgb, cv::Mat(), seq.info().intrinsics, po).descriptors);
    }
    source += (source.empty() ? "" : ", ") + seq.dir().filename().string() + " (" +
              std::to_string(use) + " frames)";
    if (!quiet)
      std::fprintf(stderr, "vocab: %s: %d frames, %d descriptors so far\n", dir.c_str(), use,
                   all.rows);
  }
  for (int i = 0; i < synthetic; ++i) {
    const cv::Mat image =
        MakeProceduralImage(640, 480, DeriveSeed(km.seed, static_cast<uint64_t>(i)));
    all.push_back(ExtractPoints(image, cv::Mat(), Intrinsics(), po).descriptors);
  }
  if (synthetic > 0) {
    source += (source.empty() ? "" : ", ") + std::string("procedural images: ") +
              std::to_string(synthetic) + " (frontend/procedural.h, seed " +
              std::to_string(km.seed) + ")";
  }
  if (all.rows < km.k) {
    JR_FAIL("only ", all.rows, " descriptors found, fewer than k = ", km.k);
  }
  if (!quiet)
    std::fprintf(stderr, "vocab: k-means k=%d on %d descriptors...\n", km.k,
                 std::min(all.rows, km.max_samples));
  const Vocabulary vocab = TrainVocabulary(all, km, po.DescriptorName(), source);
  SaveVocabulary(vocab, *out);
  std::printf("wrote %s: k=%d dim=%d descriptor=%s from %d descriptors (%s) in %.1f s\n",
              out->c_str(), vocab.k(), vocab.dim(), vocab.descriptor.c_str(), all.rows,
              source.c_str(), timer.ElapsedMs() / 1000.0);
  return 0;
}

}  // namespace jr::cli
