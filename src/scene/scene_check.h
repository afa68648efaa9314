#pragma once
// Physical plausibility of a scene's motion: does a moving object pass through a static solid or
// through another object? Rendered frames of such a scene show two surfaces meeting without any
// depth step (or with the depth of whichever is nearer), which no real sequence can contain, so a
// front end or tracker scored on them is scored on an impossible input. `jointrecon lint` reports
// these per pair of solids.
#include <string>
#include <vector>

#include "scene/scene.h"

namespace jr {

struct SceneCheckOptions {
  // A sample point of one solid counts as inside another only deeper than this (objects that
  // rest on a table touch it exactly; rounding in a scene file is far below this), > 0.
  double tolerance_m = 0.005;
  double sample_spacing_m = 0.01;  // grid spacing of the volume samples of a primitive, > 0
  void Check() const;
};

// One pair of solids that interpenetrate in at least one frame.
struct Interpenetration {
  std::string a, b;                       // "object 2 can (model can_b)", "static[11] cylinder"
  int first_frame = -1, last_frame = -1;  // first and last frame with an overlap
  int frames = 0;                         // frames with an overlap
  int worst_frame = -1;
  double max_depth_m = 0.0;  // deepest sample of one solid inside the other, a lower bound
};

struct SceneCheckResult {
  std::vector<Interpenetration> overlaps;  // in object, then partner order
  int pairs_checked = 0;                   // pairs of solids tested over all frames
  // Pairs that could not be tested: both solids are meshes (a mesh has surface samples but no
  // inside test); quads are surfaces and never count as solids.
  int pairs_unchecked = 0;
};

// Tests every object against every static solid and every other object at every frame. Samples:
// a volume grid for boxes, cylinders and spheres, the vertices for meshes; a sample is inside a
// box, cylinder or sphere when it is deeper than the tolerance. Throws jr::Error if a mesh file
// cannot be read.
SceneCheckResult CheckInterpenetration(const Scene& scene, const SceneCheckOptions& options = {});

}  // namespace jr
