#include <cstdio>

#include "cli/args.h"
#include "io/groundtruth.h"
#include "io/sequence.h"

namespace jr::cli {

const char* CmdInfoSummary() {
  return "print what a sequence folder holds (frames, intrinsics, ground truth)";
}

int CmdInfo(int argc, char** argv) {
  ArgParser p("info", "SEQ",
              "Prints the frames, intrinsics and ground truth a sequence folder holds.");
  p.Positional("SEQ", "sequence folder (jointrecon or plain TUM RGB-D layout)");
  if (!p.Parse(argc, argv)) return 0;
  const Sequence seq = Sequence::Open(p.positionals()[0]);
  const GroundTruth gt = LoadGroundTruth(seq);
  const Intrinsics& k = seq.info().intrinsics;
  int with_pose = 0;
  for (const auto& pose : gt.world_from_camera) with_pose += pose.has_value();
  std::printf(
      "sequence   %s\nformat     %s\nframes     %d\nintrinsics fx=%g fy=%g cx=%g cy=%g %dx%d\n"
      "depth      scale %g per metre\ncamera gt  %d/%d frames\nmasks      %s\nobjects    %zu\n",
      seq.dir().c_str(), seq.info().has_sequence_json ? "jointrecon-sequence/1" : "plain TUM",
      seq.NumFrames(), k.fx, k.fy, k.cx, k.cy, k.width, k.height, seq.info().depth_scale, with_pose,
      seq.NumFrames(), gt.HasMasks() ? "yes" : "no", seq.info().objects.size());
  for (const auto& o : seq.info().objects) {
    std::printf("  object %d %s model=%s moves_from_frame=%d\n", o.id, o.name.c_str(),
                o.model.c_str(), o.moves_from_frame);
  }
  return 0;
}

}  // namespace jr::cli
