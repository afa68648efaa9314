#pragma once
// Object model quality (issue 8): how well a reconstructed object model matches the ground-truth
// mesh of its model (SEQ/models/<model>.ply, in the object frame).
//   accuracy     = median distance of the model's points to the mesh (exact point-to-triangle),
//   completeness = fraction of points sampled on the part of the mesh the sensor saw (mask and
//                  depth agree in some frame) that have a model point within `radius_m`.
// The model's points must already be in the ground-truth object frame: the caller applies the
// object-frame offset of docs/run-folder.md (objectmap_from_object fixed at the map's first frame).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "io/groundtruth.h"
#include "io/sequence.h"

namespace jr::eval {

struct SurfaceSample {
  Eigen::Vector3f p_in_object;
  Eigen::Vector3f normal;  // unit face normal (sign as the mesh winding gives it)
};

struct ModelQualityOptions {
  double radius_m = 0.01;           // m, > 0: completeness radius
  double sample_spacing_m = 0.003;  // m, > 0: mean spacing of the surface samples
  int max_samples = 200000;         // >= 100: cap on surface samples (spacing grows to fit)
  int max_model_points = 200000;    // >= 100: model points scored for accuracy (evenly strided)
  int visibility_frames = 60;       // >= 1: frames (evenly spread) tested for surface visibility
  double visibility_tolerance_m = 0.015;  // m, > 0: |sensor depth - sample depth| for "seen"
  uint64_t seed = 0;                      // surface sampling
  void Check() const;
};

// Area-weighted random samples (seeded) on the triangles of the mesh.
std::vector<SurfaceSample> SampleMeshSurface(const Mesh& mesh, const ModelQualityOptions& options);

// Exact distance of points to a triangle mesh, accelerated by a uniform grid of triangles.
class MeshDistance {
 public:
  explicit MeshDistance(const Mesh& mesh);  // throws jr::Error for a mesh without faces
  double Distance(const Eigen::Vector3f& p) const;

 private:
  std::vector<Eigen::Vector3f> a_, b_, c_;  // triangle corners
  Eigen::Vector3f lo_, hi_;
  float cell_ = 0.f;
  Eigen::Vector3i dims_;
  std::vector<std::vector<int>> cells_;
  std::vector<int> TrianglesInCell(const Eigen::Vector3i& c) const;
};

// Marks the samples the sensor saw in some ground-truth frame: the sample projects inside the
// image onto a pixel of this instance's mask whose depth agrees with the sample's depth. Frames
// without a mask, a camera pose or an object pose are skipped. Returns one flag per sample.
std::vector<bool> VisibleSamples(const std::vector<SurfaceSample>& samples, const Sequence& seq,
                                 const GroundTruth& gt, int instance_id,
                                 const ModelQualityOptions& options);

struct ModelQuality {
  bool success = false;       // both numbers computed
  bool has_accuracy = false;  // accuracy computed (completeness may still be missing)
  std::string reason;         // why not, when !success
  double accuracy_m = 0.0;    // median point-to-mesh distance
  double completeness = 0.0;  // in [0, 1]
  long long model_points = 0, surface_samples = 0, visible_samples = 0;
};

// samples/visible as from SampleMeshSurface and VisibleSamples (visible empty: all count).
ModelQuality ScoreModel(const std::vector<Eigen::Vector3f>& model_points_in_object,
                        const Mesh& gt_mesh, const std::vector<SurfaceSample>& samples,
                        const std::vector<bool>& visible, const ModelQualityOptions& options);

}  // namespace jr::eval
