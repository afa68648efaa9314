#include "scene/scene.h"

#include <algorithm>

#include "core/error.h"
#include "core/fs.h"
#include "io/json.h"

namespace jr {
namespace fs = std::filesystem;

namespace {

constexpr const char* kSceneFormat = "jointrecon-scene/1";

Eigen::Vector3d Vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// Resolves a path relative to the scene folder and refuses one that leaves it.
fs::path ResolveAsset(const std::string& rel, const fs::path& scene_dir, const std::string& where) {
  const fs::path p(rel);
  JR_CHECK(!rel.empty(), where, ": empty path");
  JR_CHECK(!p.is_absolute(), where, ": '", rel, "' must be relative to the scene folder");
  const fs::path full = (scene_dir / p).lexically_normal();
  const fs::path relnorm = full.lexically_relative(scene_dir.lexically_normal());
  JR_CHECK(!relnorm.empty() && *relnorm.begin() != "..", where, ": '", rel,
           "' escapes the scene folder ", scene_dir.string());
  JR_CHECK(fs::exists(full), where, ": file '", full.string(), "' does not exist");
  // Symlinks pointing outside are refused too.
  const fs::path canon = fs::weakly_canonical(full);
  const fs::path canon_dir = fs::weakly_canonical(scene_dir);
  const fs::path crel = canon.lexically_relative(canon_dir);
  JR_CHECK(!crel.empty() && *crel.begin() != "..", where, ": '", rel,
           "' resolves outside the scene folder");
  return full;
}

Interp ParseInterp(const std::string& s, const std::string& where) {
  if (s == "jump" || s == "hold") return Interp::kJump;
  if (s == "linear" || s == "slerp") return Interp::kLinear;
  if (s == "smooth") return Interp::kSmooth;
  JR_FAIL(where, ": '", s, "' is not one of jump, linear, smooth");
}

Material ParseMaterial(JsonFields f, const fs::path& dir, bool is_mesh) {
  Material m;
  const std::string type = f.String("type", is_mesh ? "mesh" : "procedural");
  if (type == "color") {
    m.kind = Material::Kind::kColor;
  } else if (type == "procedural") {
    m.kind = Material::Kind::kProcedural;
  } else if (type == "image") {
    m.kind = Material::Kind::kImage;
    m.image = ResolveAsset(f.String("path"), dir, f.Where("path"));
  } else if (type == "mesh") {
    JR_CHECK(is_mesh, f.Where("type"), ": 'mesh' material only applies to mesh shapes");
    m.kind = Material::Kind::kMeshFile;
  } else {
    JR_FAIL(f.Where("type"), ": '", type, "' is not one of color, procedural, image, mesh");
  }
  const auto c = f.Numbers("color", 3, {0.7, 0.7, 0.7});
  for (int i = 0; i < 3; ++i) {
    JR_CHECK(c[i] >= 0 && c[i] <= 1, f.Where("color"), ": components must be in [0, 1]");
    m.color[i] = static_cast<float>(c[i]);
  }
  m.pattern = f.String("pattern", "blobs");
  JR_CHECK(m.pattern == "blobs" || m.pattern == "checker" || m.pattern == "noise",
           f.Where("pattern"), ": '", m.pattern, "' is not one of blobs, checker, noise");
  m.seed = static_cast<uint64_t>(f.Int("seed", 1));
  m.tile_m = f.Number("tile_m", 0.5);
  JR_CHECK(m.tile_m > 1e-3 && m.tile_m < 100, f.Where("tile_m"), ": must be in (0.001, 100) m");
  f.Finish();
  return m;
}

double PositiveSize(double v, const std::string& where) {
  JR_CHECK(v > 1e-4 && v <= 100.0, where, ": size ", v, " m is outside (0.0001, 100]");
  return v;
}

// Parses the shape fields of f (the caller reads pose fields first). Leaves f unfinished.
Shape ParseShape(JsonFields& f, const fs::path& dir) {
  Shape s;
  const std::string type = f.String("type");
  if (type == "quad") {
    s.type = Shape::Type::kQuad;
    const auto v = f.Numbers("size", 2);
    s.size = {PositiveSize(v[0], f.Where("size")), PositiveSize(v[1], f.Where("size")), 0.0};
  } else if (type == "box") {
    s.type = Shape::Type::kBox;
    const auto v = f.Numbers("size", 3);
    for (int i = 0; i < 3; ++i)
      s.size[i] = PositiveSize(v[static_cast<size_t>(i)], f.Where("size"));
  } else if (type == "cylinder") {
    s.type = Shape::Type::kCylinder;
    const double r = PositiveSize(f.Number("radius"), f.Where("radius"));
    s.size = {2 * r, 2 * r, PositiveSize(f.Number("height"), f.Where("height"))};
  } else if (type == "sphere") {
    s.type = Shape::Type::kSphere;
    const double r = PositiveSize(f.Number("radius"), f.Where("radius"));
    s.size = {2 * r, 2 * r, 2 * r};
  } else if (type == "mesh") {
    s.type = Shape::Type::kMesh;
    s.mesh = ResolveAsset(f.String("path"), dir, f.Where("path"));
    const std::string ext = s.mesh.extension().string();
    JR_CHECK(ext == ".obj" || ext == ".ply", f.Where("path"), ": mesh must be .obj or .ply");
    s.mesh_scale = f.Number("scale", 1.0);
    JR_CHECK(s.mesh_scale > 0 && s.mesh_scale < 1000, f.Where("scale"), ": must be in (0, 1000)");
    s.mesh_rpy_deg = Vec3(f.Numbers("rpy_deg", 3, {0, 0, 0}));
  } else {
    JR_FAIL(f.Where("type"), ": '", type, "' is not one of quad, box, cylinder, sphere, mesh");
  }
  if (f.Has("material")) {
    s.material = ParseMaterial(f.Object("material"), dir, s.type == Shape::Type::kMesh);
  } else if (s.type == Shape::Type::kMesh) {
    s.material.kind = Material::Kind::kMeshFile;
  }
  return s;
}

Rigid3 ParsePose(JsonFields& f) {
  const Eigen::Vector3d t = Vec3(f.Numbers("position", 3, {0, 0, 0}));
  const auto rpy = f.Numbers("rpy_deg", 3, {0, 0, 0});
  return Rigid3(QuatFromRpyDeg(rpy[0], rpy[1], rpy[2]), t);
}

Trajectory ParseKeys(const Json& keys, const std::string& where, int frames, bool camera) {
  JR_CHECK(keys.is_array() && !keys.empty(), where, ": expected a non-empty array of keys");
  Trajectory tr;
  for (size_t i = 0; i < keys.size(); ++i) {
    JsonFields k(keys[i], where + "[" + std::to_string(i) + "]");
    PoseKey key;
    key.frame = static_cast<int>(k.Int("frame"));
    JR_CHECK(key.frame >= 0 && key.frame < frames, k.Where("frame"), ": ", key.frame,
             " is outside [0, frames)");
    JR_CHECK(tr.keys.empty() || key.frame > tr.keys.back().frame, k.Where("frame"),
             ": key frames must increase strictly");
    key.interp = ParseInterp(k.String("interp", "linear"), k.Where("interp"));
    if (k.Has("hold")) {
      JR_CHECK(k.Bool("hold", false) && !tr.keys.empty(), k.Where("hold"),
               ": 'hold': true repeats the previous key's pose (not allowed on the first key)");
      key.pose = tr.keys.back().pose;
    } else if (camera && k.Has("eye")) {
      const Eigen::Vector3d eye = Vec3(k.Numbers("eye", 3));
      const Eigen::Vector3d target = Vec3(k.Numbers("target", 3));
      const Eigen::Vector3d up = Vec3(k.Numbers("up", 3, {0, 0, 1}));
      JR_CHECK((target - eye).norm() > 1e-6, k.Where("target"), ": equals eye");
      JR_CHECK((target - eye).normalized().cross(up.normalized()).norm() > 1e-3, k.Where("up"),
               ": parallel to the viewing direction");
      key.pose = LookAt(eye, target, up);
    } else {
      key.pose = ParsePose(k);
    }
    k.Finish();
    tr.keys.push_back(key);
  }
  return tr;
}

}  // namespace

Rigid3 Trajectory::At(int frame) const {
  if (frame <= keys.front().frame) return keys.front().pose;
  for (size_t i = 1; i < keys.size(); ++i) {
    const PoseKey& b = keys[i];
    if (frame >= b.frame) continue;
    const PoseKey& a = keys[i - 1];
    const double s = static_cast<double>(frame - a.frame) / (b.frame - a.frame);
    switch (b.interp) {
      case Interp::kJump:
        return a.pose;
      case Interp::kLinear:
        return Interpolate(a.pose, b.pose, s);
      case Interp::kSmooth:
        return Interpolate(a.pose, b.pose, s * s * (3.0 - 2.0 * s));
    }
  }
  return keys.back().pose;
}

int FirstMovingFrame(const ObjectInstance& obj, int frames) {
  const Rigid3 p0 = obj.trajectory.At(0);
  for (int f = 1; f < frames; ++f) {
    const Rigid3 p = obj.trajectory.At(f);
    if ((p.translation - p0.translation).norm() > 1e-9 ||
        p.rotation.angularDistance(p0.rotation) > 1e-9)
      return f;
  }
  return frames;
}

Scene ParseScene(const std::string& json_text, const fs::path& file) {
  const std::string src = file.string();
  const Json j = ParseJsonText(json_text, src);
  JsonFields f(j, src);
  Scene s;
  s.file = file;
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  const std::string format = f.String("format");
  JR_CHECK(format == kSceneFormat, f.Where("format"), ": '", format, "' is not '", kSceneFormat,
           "'");
  s.name = f.String("name", file.stem().string());
  s.seed = static_cast<uint64_t>(f.Int("seed", 1));
  s.frames = static_cast<int>(f.Int("frames"));
  JR_CHECK(s.frames >= 1 && s.frames <= 100000, f.Where("frames"), ": ", s.frames,
           " is outside [1, 100000]");
  s.fps = f.Number("fps", 30.0);
  JR_CHECK(s.fps > 0 && s.fps <= 1000, f.Where("fps"), ": must be in (0, 1000]");
  if (f.Has("sensor")) {
    JsonFields sf = f.Object("sensor");
    SensorModel& m = s.sensor;
    if (sf.Has("intrinsics")) {
      JsonFields k = sf.Object("intrinsics");
      m.intrinsics.width = static_cast<int>(k.Int("width", 640));
      m.intrinsics.height = static_cast<int>(k.Int("height", 480));
      JR_CHECK(m.intrinsics.width >= 8 && m.intrinsics.width <= 4096, k.Where("width"), ": ",
               m.intrinsics.width, " is outside [8, 4096] pixels");
      JR_CHECK(m.intrinsics.height >= 8 && m.intrinsics.height <= 4096, k.Where("height"), ": ",
               m.intrinsics.height, " is outside [8, 4096] pixels");
      m.intrinsics.fx = k.Number("fx", 525.0);
      m.intrinsics.fy = k.Number("fy", 525.0);
      m.intrinsics.cx = k.Number("cx", (m.intrinsics.width - 1) / 2.0);
      m.intrinsics.cy = k.Number("cy", (m.intrinsics.height - 1) / 2.0);
      JR_CHECK(m.intrinsics.fx > 1 && m.intrinsics.fy > 1 && m.intrinsics.fx < 1e5 &&
                   m.intrinsics.fy < 1e5,
               k.where(), ": fx, fy must be in (1, 1e5) px");
      k.Finish();
    }
    m.depth_min_m = sf.Number("depth_min_m", m.depth_min_m);
    m.depth_max_m = sf.Number("depth_max_m", m.depth_max_m);
    JR_CHECK(m.depth_min_m > 0.01 && m.depth_max_m > m.depth_min_m && m.depth_max_m <= 12.0,
             sf.where(), ": need 0.01 < depth_min_m < depth_max_m <= 12 m");
    m.depth_scale = sf.Number("depth_scale", m.depth_scale);
    JR_CHECK(m.depth_scale > 0 && m.depth_scale * m.depth_max_m < 65535, sf.Where("depth_scale"),
             ": depth_scale * depth_max_m must fit in 16 bits");
    m.noise = sf.Bool("noise", m.noise);
    m.depth_noise_scale = sf.Number("depth_noise_scale", m.depth_noise_scale);
    m.dropout_prob = sf.Number("dropout_prob", m.dropout_prob);
    JR_CHECK(m.dropout_prob >= 0 && m.dropout_prob <= 1, sf.Where("dropout_prob"),
             ": must be in [0, 1]");
    m.dropout_jump_m = sf.Number("dropout_jump_m", m.dropout_jump_m);
    m.color_noise = sf.Number("color_noise", m.color_noise);
    JR_CHECK(m.color_noise >= 0 && m.color_noise <= 64, sf.Where("color_noise"),
             ": must be in [0, 64]");
    sf.Finish();
  }
  if (f.Has("lighting")) {
    JsonFields lf = f.Object("lighting");
    s.light_dir = Vec3(lf.Numbers("direction", 3, {0.3, 0.5, 1.0}));
    JR_CHECK(s.light_dir.norm() > 1e-6, lf.Where("direction"), ": must not be zero");
    s.light_dir.normalize();
    s.ambient = lf.Number("ambient", s.ambient);
    lf.Finish();
  }
  {
    JsonFields cf = f.Object("camera");
    s.camera = ParseKeys(cf.Raw("keys"), cf.Where("keys"), s.frames, true);
    cf.Finish();
  }
  if (f.Has("static")) {
    const Json& arr = f.Raw("static");
    JR_CHECK(arr.is_array(), f.Where("static"), ": expected an array");
    JR_CHECK(arr.size() <= 10000, f.Where("static"), ": too many items (", arr.size(), ")");
    for (size_t i = 0; i < arr.size(); ++i) {
      JsonFields it(arr[i], f.Where("static") + "[" + std::to_string(i) + "]");
      StaticItem item;
      item.world_from_item = ParsePose(it);
      item.shape = ParseShape(it, dir);
      it.Finish();
      s.statics.push_back(item);
    }
  }
  if (f.Has("models")) {
    const Json& obj = f.Raw("models");
    JR_CHECK(obj.is_object(), f.Where("models"), ": expected an object of named models");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      const std::string where = f.Where("models") + "." + it.key();
      JR_CHECK(!it.key().empty() && it.key().find_first_of("/\\. ") == std::string::npos, where,
               ": model names may not contain '/', '\\', '.' or spaces");
      JsonFields mf(it.value(), where);
      s.models[it.key()] = ParseShape(mf, dir);
      mf.Finish();
    }
  }
  if (f.Has("objects")) {
    const Json& arr = f.Raw("objects");
    JR_CHECK(arr.is_array(), f.Where("objects"), ": expected an array");
    for (size_t i = 0; i < arr.size(); ++i) {
      JsonFields of(arr[i], f.Where("objects") + "[" + std::to_string(i) + "]");
      ObjectInstance o;
      o.id = static_cast<int>(of.Int("id"));
      JR_CHECK(o.id >= 1 && o.id <= 65534, of.Where("id"), ": must be in [1, 65534]");
      for (const auto& prev : s.objects)
        JR_CHECK(prev.id != o.id, of.Where("id"), ": duplicate id ", o.id);
      o.name = of.String("name", "object" + std::to_string(o.id));
      o.model = of.String("model");
      JR_CHECK(s.models.count(o.model), of.Where("model"), ": no model named '", o.model,
               "' in models");
      o.trajectory = ParseKeys(of.Raw("keys"), of.Where("keys"), s.frames, false);
      of.Finish();
      s.objects.push_back(o);
    }
  }
  f.Finish();
  return s;
}

Scene LoadScene(const fs::path& file) {
  JR_CHECK(fs::exists(file), file.string(), ": scene file does not exist");
  return ParseScene(ReadFileToString(file), file);
}

}  // namespace jr
