#pragma once
// Scene descriptions (scenes/*.json, format documented in docs/scene-format.md): static geometry,
// object models, object instances and keyframed trajectories for the camera and each object, plus
// the sensor model. World frame: any right-handed frame, z up by convention of the shipped scenes.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"

namespace jr {

struct Material {
  enum class Kind { kColor, kProcedural, kImage, kMeshFile };  // kMeshFile: as the OBJ's MTL says
  Kind kind = Kind::kProcedural;
  Eigen::Vector3f color = Eigen::Vector3f(0.7f, 0.7f, 0.7f);  // RGB in [0, 1]
  std::string pattern = "blobs";                              // procedural: blobs | checker | noise
  uint64_t seed = 1;            // procedural texture seed (mixed with the scene seed)
  double tile_m = 0.5;          // metres per texture repeat, for primitives
  std::filesystem::path image;  // kImage: resolved path
};

struct Shape {
  enum class Type { kQuad, kBox, kCylinder, kSphere, kMesh };
  Type type = Type::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Ones();  // quad: x, y; box: x, y, z; cylinder: 2r, 2r, h;
                                                   // sphere: 2r (metres)
  std::filesystem::path mesh;                      // kMesh: resolved OBJ or PLY path
  double mesh_scale = 1.0;                         // multiplies mesh coordinates (0.01 for cm)
  Eigen::Vector3d mesh_rpy_deg = Eigen::Vector3d::Zero();  // rotation applied to the mesh first
  Material material;
};

enum class Interp { kJump, kLinear, kSmooth };

// Pose keys at frame indices; each key says how the pose travels from the previous key to it:
// jump (holds the previous pose until the key's frame, then jumps: abrupt, discrete motion),
// linear (linear translation + slerp), smooth (the same with smoothstep easing).
struct PoseKey {
  int frame = 0;
  Rigid3 pose;  // world_from_camera or world_from_object
  Interp interp = Interp::kLinear;
};

struct Trajectory {
  std::vector<PoseKey> keys;  // sorted by frame, at least one
  Rigid3 At(int frame) const;
};

struct StaticItem {
  Shape shape;
  Rigid3 world_from_item;
};

struct ObjectInstance {
  int id = 1;  // mask id, 1..65534
  std::string name;
  std::string model;
  Trajectory trajectory;  // world_from_object; the object frame is the model's bounding-box centre
};

struct SensorModel {
  Intrinsics intrinsics;
  double depth_min_m = 0.4;
  double depth_max_m = 6.0;
  double depth_scale = 5000.0;     // PNG units per metre
  bool noise = true;               // false: exact depth (quantised to depth_scale), no dropout
  double depth_noise_scale = 1.0;  // multiplies sigma_Z = 1.425e-3 Z^2
  double dropout_prob = 0.5;       // chance a pixel at a depth discontinuity reads 0
  double dropout_jump_m = 0.05;  // discontinuity: 4-neighbour depth jump above max(this, 4 sigma_Z)
  double color_noise = 2.0;      // std of additive colour noise, 8-bit units
};

struct Scene {
  std::string name;
  std::filesystem::path file;  // the scene file
  uint64_t seed = 1;
  int frames = 60;
  double fps = 30.0;
  SensorModel sensor;
  Eigen::Vector3d light_dir =
      Eigen::Vector3d(0.3, 0.5, 1.0).normalized();  // towards the light, world
  double ambient = 0.45;
  Trajectory camera;  // world_from_camera (optical frame)
  std::vector<StaticItem> statics;
  std::map<std::string, Shape> models;
  std::vector<ObjectInstance> objects;
};

// Loads and validates a scene file. Every error names the file and the field (unknown keys, wrong
// types, missing or escaping asset paths, absurd sizes).
Scene LoadScene(const std::filesystem::path& file);
Scene ParseScene(const std::string& json_text, const std::filesystem::path& file);

// First frame at which an instance's pose differs from its frame-0 pose (frames if never).
int FirstMovingFrame(const ObjectInstance& obj, int frames);

}  // namespace jr
