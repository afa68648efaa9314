#include "scene/scene_check.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "scene/render_mesh.h"

namespace jr {

void SceneCheckOptions::Check() const {
  JR_CHECK(tolerance_m > 0.0, "scene check: tolerance_m must be > 0, got ", tolerance_m);
  JR_CHECK(sample_spacing_m > 0.0, "scene check: sample_spacing_m must be > 0, got ",
           sample_spacing_m);
}

namespace {

// A solid in its own frame: what it is (for the inside test) and points of it (for the other
// solid's inside test).
struct Solid {
  std::string name;
  Shape::Type type = Shape::Type::kBox;
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  // half extents (box), r, r, h/2 (cylinder), r
  bool primitive = false;                          // box, cylinder or sphere: has an inside test
  std::vector<Eigen::Vector3d> samples;
  double radius = 0.0;  // bounding sphere about the frame origin
};

// Signed depth of p inside a primitive in its own frame (> 0 inside, by the distance to the
// nearest face).
double DepthInside(const Solid& s, const Eigen::Vector3d& p) {
  switch (s.type) {
    case Shape::Type::kBox:
      return (s.half - p.cwiseAbs()).minCoeff();
    case Shape::Type::kCylinder:
      return std::min(s.half.x() - std::hypot(p.x(), p.y()), s.half.z() - std::abs(p.z()));
    case Shape::Type::kSphere:
      return s.half.x() - p.norm();
    default:
      return -1.0;
  }
}

Solid MakeSolid(const Shape& shape, std::string name, double spacing) {
  Solid s;
  s.name = std::move(name);
  s.type = shape.type;
  if (shape.type == Shape::Type::kMesh) {
    Shape plain = shape;  // the geometry only: no procedural texture to synthesise
    if (plain.material.kind != Material::Kind::kMeshFile)
      plain.material.kind = Material::Kind::kColor;
    const RenderMesh rm = BuildRenderMesh(plain, 1);
    for (const RenderPart& part : rm.parts) {
      for (const Eigen::Vector3f& x : part.positions) s.samples.push_back(x.cast<double>());
    }
    std::sort(s.samples.begin(), s.samples.end(), [](const auto& a, const auto& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    s.samples.erase(std::unique(s.samples.begin(), s.samples.end()), s.samples.end());
  } else {
    s.primitive = true;
    s.half = 0.5 * shape.size;
    if (shape.type == Shape::Type::kSphere)
      s.half = Eigen::Vector3d::Constant(0.5 * shape.size.x());
    int n[3];
    for (int a = 0; a < 3; ++a) {
      n[a] = std::clamp(static_cast<int>(std::ceil(2.0 * s.half[a] / spacing)) + 1, 2, 64);
    }
    for (int i = 0; i < n[0]; ++i) {
      for (int j = 0; j < n[1]; ++j) {
        for (int k = 0; k < n[2]; ++k) {
          const Eigen::Vector3d p(s.half.x() * (2.0 * i / (n[0] - 1) - 1.0),
                                  s.half.y() * (2.0 * j / (n[1] - 1) - 1.0),
                                  s.half.z() * (2.0 * k / (n[2] - 1) - 1.0));
          if (DepthInside(s, p) >= -1e-12) s.samples.push_back(p);
        }
      }
    }
  }
  for (const Eigen::Vector3d& p : s.samples) s.radius = std::max(s.radius, p.norm());
  return s;
}

// Deepest sample of `a` (pose world_from_a) inside primitive `b` (pose world_from_b).
double MaxDepth(const Solid& a, const Rigid3& world_from_a, const Solid& b,
                const Rigid3& world_from_b) {
  const Rigid3 b_from_a = world_from_b.Inverse() * world_from_a;
  double best = -1.0;
  for (const Eigen::Vector3d& p : a.samples) best = std::max(best, DepthInside(b, b_from_a * p));
  return best;
}

}  // namespace

SceneCheckResult CheckInterpenetration(const Scene& scene, const SceneCheckOptions& options) {
  options.Check();
  const double spacing = options.sample_spacing_m;
  std::vector<Solid> statics;
  std::vector<Rigid3> static_poses;
  for (size_t j = 0; j < scene.statics.size(); ++j) {
    const Shape& shape = scene.statics[j].shape;
    if (shape.type == Shape::Type::kQuad) continue;  // a surface: nothing can be inside it
    static const char* kNames[] = {"quad", "box", "cylinder", "sphere", "mesh"};
    statics.push_back(MakeSolid(
        shape, "static[" + std::to_string(j) + "] " + kNames[static_cast<int>(shape.type)],
        spacing));
    static_poses.push_back(scene.statics[j].world_from_item);
  }
  std::vector<Solid> objects;
  for (const ObjectInstance& o : scene.objects) {
    const auto it = scene.models.find(o.model);
    JR_CHECK(it != scene.models.end(), scene.file.string(), ": object ", o.id, " uses model '",
             o.model, "', which the scene does not define");
    objects.push_back(MakeSolid(it->second,
                                "object " + std::to_string(o.id) +
                                    (o.name.empty() ? "" : " " + o.name) + " (model " + o.model +
                                    ")",
                                spacing));
  }

  // Every object's pose in every frame, once: each pair below reads them frame by frame.
  std::vector<std::vector<Rigid3>> object_poses(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    object_poses[i].reserve(static_cast<size_t>(std::max(scene.frames, 0)));
    for (int f = 0; f < scene.frames; ++f)
      object_poses[i].push_back(scene.objects[i].trajectory.At(f));
  }

  SceneCheckResult result;
  // Object i against a partner solid: static k (partner_is_object false) or object k.
  auto test_pair = [&](size_t i, const Solid& partner, bool partner_is_object, size_t k) {
    const Solid& a = objects[i];
    if (!a.primitive && !partner.primitive) {
      ++result.pairs_unchecked;
      return;
    }
    ++result.pairs_checked;
    Interpenetration hit;
    hit.a = a.name;
    hit.b = partner.name;
    for (int f = 0; f < scene.frames; ++f) {
      const Rigid3& pa = object_poses[i][static_cast<size_t>(f)];
      const Rigid3& pb =
          partner_is_object ? object_poses[k][static_cast<size_t>(f)] : static_poses[k];
      if ((pa.translation - pb.translation).norm() > a.radius + partner.radius) continue;
      double depth = -1.0;
      if (partner.primitive) depth = std::max(depth, MaxDepth(a, pa, partner, pb));
      if (a.primitive) depth = std::max(depth, MaxDepth(partner, pb, a, pa));
      if (depth <= options.tolerance_m) continue;
      if (hit.first_frame < 0) hit.first_frame = f;
      hit.last_frame = f;
      ++hit.frames;
      if (depth > hit.max_depth_m) {
        hit.max_depth_m = depth;
        hit.worst_frame = f;
      }
    }
    if (hit.frames > 0) result.overlaps.push_back(hit);
  };
  for (size_t i = 0; i < objects.size(); ++i) {
    for (size_t j = 0; j < statics.size(); ++j) test_pair(i, statics[j], false, j);
    for (size_t k = i + 1; k < objects.size(); ++k) test_pair(i, objects[k], true, k);
  }
  return result;
}

}  // namespace jr
