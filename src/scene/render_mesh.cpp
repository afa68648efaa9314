#include "scene/render_mesh.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.h"
#include "core/strings.h"
#include "io/ply.h"

namespace jr {
namespace fs = std::filesystem;

size_t RenderMesh::NumTriangles() const {
  size_t n = 0;
  for (const auto& p : parts) n += p.positions.size() / 3;
  return n;
}

Mesh RenderMesh::ToMesh() const {
  Mesh m;
  for (const auto& p : parts) {
    for (size_t i = 0; i < p.positions.size(); ++i) {
      m.vertices.push_back(p.positions[i]);
      std::array<uint8_t, 3> c;
      if (!p.texture.empty() && i < p.uvs.size()) {
        const float u = p.uvs[i].x() - std::floor(p.uvs[i].x());
        const float v = p.uvs[i].y() - std::floor(p.uvs[i].y());
        const int x = std::min(p.texture.cols - 1, static_cast<int>(u * p.texture.cols));
        const int y = std::min(p.texture.rows - 1, static_cast<int>((1.0f - v) * p.texture.rows));
        const cv::Vec3b t = p.texture.at<cv::Vec3b>(std::max(0, y), x);
        c = {t[0], t[1], t[2]};
      } else {
        for (int k = 0; k < 3; ++k)
          c[static_cast<size_t>(k)] = static_cast<uint8_t>(std::clamp(p.color[k], 0.f, 1.f) * 255);
      }
      m.colors.push_back(c);
    }
  }
  // Weld identical positions so the ground-truth model is a proper indexed mesh.
  std::map<std::array<float, 3>, int> index;
  Mesh out;
  std::vector<int> remap(m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const std::array<float, 3> key = {m.vertices[i].x(), m.vertices[i].y(), m.vertices[i].z()};
    auto [it, inserted] = index.emplace(key, static_cast<int>(out.vertices.size()));
    if (inserted) {
      out.vertices.push_back(m.vertices[i]);
      out.colors.push_back(m.colors[i]);
    }
    remap[i] = it->second;
  }
  for (size_t i = 0; i + 2 < m.vertices.size(); i += 3) {
    out.faces.emplace_back(remap[i], remap[i + 1], remap[i + 2]);
  }
  return out;
}

namespace {

void AddTri(RenderPart& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
            const Eigen::Vector3f& c, const Eigen::Vector2f& ta, const Eigen::Vector2f& tb,
            const Eigen::Vector2f& tc) {
  Eigen::Vector3f n = (b - a).cross(c - a);
  if (n.norm() > 0) n.normalize();
  p.positions.insert(p.positions.end(), {a, b, c});
  p.normals.insert(p.normals.end(), {n, n, n});
  p.uvs.insert(p.uvs.end(), {ta, tb, tc});
}

// A rectangle centre c spanned by half-axes ex, ey (normal ex x ey), textured in metres / tile.
void AddRect(RenderPart& p, const Eigen::Vector3f& c, const Eigen::Vector3f& ex,
             const Eigen::Vector3f& ey, float tile, int subdiv = 1) {
  const float lx = 2 * ex.norm() / tile, ly = 2 * ey.norm() / tile;
  for (int i = 0; i < subdiv; ++i) {
    for (int j = 0; j < subdiv; ++j) {
      auto P = [&](int a, int b) {
        return Eigen::Vector3f(c + ex * (2.f * a / subdiv - 1.f) + ey * (2.f * b / subdiv - 1.f));
      };
      auto T = [&](int a, int b) { return Eigen::Vector2f(lx * a / subdiv, ly * b / subdiv); };
      AddTri(p, P(i, j), P(i + 1, j), P(i + 1, j + 1), T(i, j), T(i + 1, j), T(i + 1, j + 1));
      AddTri(p, P(i, j), P(i + 1, j + 1), P(i, j + 1), T(i, j), T(i + 1, j + 1), T(i, j + 1));
    }
  }
}

cv::Mat LoadTextureRgb(const fs::path& path) {
  cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  JR_CHECK(!bgr.empty(), path.string(), ": cannot decode texture image");
  JR_CHECK(bgr.cols <= 8192 && bgr.rows <= 8192, path.string(), ": texture larger than 8192x8192");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

struct ObjMaterial {
  Eigen::Vector3f kd = Eigen::Vector3f::Constant(0.7f);
  fs::path map_kd;
};

std::map<std::string, ObjMaterial> LoadMtl(const fs::path& path) {
  std::map<std::string, ObjMaterial> out;
  std::ifstream in(path);
  JR_CHECK(in.good(), path.string(), ": cannot open material library");
  std::string line, cur;
  while (std::getline(in, line)) {
    auto tok = SplitWhitespace(line);
    if (tok.empty()) continue;
    if (tok[0] == "newmtl" && tok.size() >= 2) {
      cur = std::string(tok[1]);
      out[cur];
    } else if (tok[0] == "Kd" && tok.size() >= 4 && !cur.empty()) {
      for (int k = 0; k < 3; ++k) {
        double v = 0.7;
        ParseDouble(tok[static_cast<size_t>(k) + 1], &v);
        out[cur].kd[k] = static_cast<float>(v);
      }
    } else if (tok[0] == "map_Kd" && tok.size() >= 2 && !cur.empty()) {
      const fs::path tex = (path.parent_path() / std::string(tok.back())).lexically_normal();
      JR_CHECK(fs::exists(tex), path.string(), ": texture '", tex.string(), "' does not exist");
      JR_CHECK(tex.lexically_relative(path.parent_path()).begin()->string() != "..", path.string(),
               ": texture path escapes the mesh folder");
      out[cur].map_kd = tex;
    }
  }
  return out;
}

RenderMesh LoadObj(const fs::path& path) {
  std::ifstream in(path);
  JR_CHECK(in.good(), path.string(), ": cannot open mesh");
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector2f> vt;
  std::map<std::string, ObjMaterial> mtl;
  std::map<std::string, size_t> part_of;
  RenderMesh mesh;
  size_t cur = 0;
  auto part_for = [&](const std::string& name) {
    auto it = part_of.find(name);
    if (it != part_of.end()) return it->second;
    RenderPart p;
    auto m = mtl.find(name);
    if (m != mtl.end()) {
      p.color = m->second.kd;
      if (!m->second.map_kd.empty()) p.texture = LoadTextureRgb(m->second.map_kd);
    }
    mesh.parts.push_back(std::move(p));
    part_of[name] = mesh.parts.size() - 1;
    return mesh.parts.size() - 1;
  };
  cur = part_for("");
  std::string line;
  size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto tok = SplitWhitespace(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    auto num = [&](size_t i) {
      double d;
      JR_CHECK(i < tok.size() && ParseDouble(tok[i], &d), path.string(), ":", lineno,
               ": bad number");
      return static_cast<float>(d);
    };
    if (tok[0] == "v") {
      v.emplace_back(num(1), num(2), num(3));
    } else if (tok[0] == "vt") {
      vt.emplace_back(num(1), num(2));
    } else if (tok[0] == "mtllib" && tok.size() >= 2) {
      const fs::path lib = path.parent_path() / std::string(tok[1]);
      if (fs::exists(lib)) mtl = LoadMtl(lib);
    } else if (tok[0] == "usemtl" && tok.size() >= 2) {
      cur = part_for(std::string(tok[1]));
    } else if (tok[0] == "f") {
      JR_CHECK(tok.size() >= 4, path.string(), ":", lineno, ": face with fewer than 3 vertices");
      std::vector<std::pair<int, int>> corners;
      for (size_t i = 1; i < tok.size(); ++i) {
        const std::string c(tok[i]);
        long long vi = 0, ti = 0;
        const size_t s1 = c.find('/');
        JR_CHECK(ParseInt(c.substr(0, s1), &vi), path.string(), ":", lineno, ": bad face index");
        if (s1 != std::string::npos) {
          const size_t s2 = c.find('/', s1 + 1);
          const std::string t =
              c.substr(s1 + 1, s2 == std::string::npos ? std::string::npos : s2 - s1 - 1);
          if (!t.empty()) JR_CHECK(ParseInt(t, &ti), path.string(), ":", lineno, ": bad uv index");
        }
        if (vi < 0) vi += static_cast<long long>(v.size()) + 1;
        if (ti < 0) ti += static_cast<long long>(vt.size()) + 1;
        JR_CHECK(vi >= 1 && vi <= static_cast<long long>(v.size()), path.string(), ":", lineno,
                 ": vertex index out of range");
        JR_CHECK(ti >= 0 && ti <= static_cast<long long>(vt.size()), path.string(), ":", lineno,
                 ": uv index out of range");
        corners.emplace_back(static_cast<int>(vi - 1), static_cast<int>(ti - 1));
      }
      RenderPart& p = mesh.parts[cur];
      auto uv = [&](int t) { return t >= 0 ? vt[static_cast<size_t>(t)] : Eigen::Vector2f(0, 0); };
      for (size_t k = 2; k < corners.size(); ++k) {
        AddTri(p, v[static_cast<size_t>(corners[0].first)],
               v[static_cast<size_t>(corners[k - 1].first)],
               v[static_cast<size_t>(corners[k].first)], uv(corners[0].second),
               uv(corners[k - 1].second), uv(corners[k].second));
      }
    }
  }
  std::erase_if(mesh.parts, [](const RenderPart& p) { return p.positions.empty(); });
  JR_CHECK(!mesh.parts.empty(), path.string(), ": mesh has no faces");
  return mesh;
}

}  // namespace

RenderMesh LoadMeshFile(const fs::path& path) {
  if (path.extension() == ".obj") return LoadObj(path);
  const Mesh m = ReadPly(path);
  JR_CHECK(!m.faces.empty(), path.string(), ": mesh has no faces");
  RenderMesh rm;
  rm.parts.emplace_back();
  for (const auto& f : m.faces) {
    auto uv = [&](int i) {
      return m.uvs.empty() ? Eigen::Vector2f(0, 0) : m.uvs[static_cast<size_t>(i)];
    };
    AddTri(rm.parts[0], m.vertices[static_cast<size_t>(f[0])],
           m.vertices[static_cast<size_t>(f[1])], m.vertices[static_cast<size_t>(f[2])], uv(f[0]),
           uv(f[1]), uv(f[2]));
  }
  return rm;
}

RenderMesh BuildRenderMesh(const Shape& shape, uint64_t texture_seed) {
  RenderMesh rm;
  const Material& mat = shape.material;
  const float tile_m = static_cast<float>(mat.tile_m);
  const Eigen::Vector3f h = (0.5 * shape.size).cast<float>();
  if (shape.type == Shape::Type::kMesh) {
    rm = LoadMeshFile(shape.mesh);
    const Eigen::Matrix3f R =
        QuatFromRpyDeg(shape.mesh_rpy_deg[0], shape.mesh_rpy_deg[1], shape.mesh_rpy_deg[2])
            .toRotationMatrix()
            .cast<float>();
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
    for (auto& p : rm.parts) {
      for (auto& x : p.positions) {
        x = R * (x * static_cast<float>(shape.mesh_scale));
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
      }
      for (auto& n : p.normals) n = R * n;
    }
    const Eigen::Vector3f c = 0.5f * (lo + hi);  // object frame origin: bounding-box centre
    for (auto& p : rm.parts)
      for (auto& x : p.positions) x -= c;
    if (mat.kind != Material::Kind::kMeshFile) {
      for (auto& p : rm.parts) {
        p.color = mat.color;
        p.texture = mat.kind == Material::Kind::kImage        ? LoadTextureRgb(mat.image)
                    : mat.kind == Material::Kind::kProcedural ? ProceduralTexture(mat, texture_seed)
                                                              : cv::Mat();
      }
    }
    return rm;
  }
  // A procedural texture spans the whole shape (up to kMaxTiles tiles a side) so its pattern
  // does not repeat on the surface: a repeating pattern gives identical features a tile apart and
  // poses a tile off that explain the images as well as the true one.
  constexpr int kMaxTiles = 8;
  float tile = tile_m;
  int tiles = 1;
  if (mat.kind == Material::Kind::kProcedural) {
    const float extent = shape.type == Shape::Type::kCylinder
                             ? std::max(2.f * static_cast<float>(M_PI) * h.x(), 2.f * h.z())
                         : shape.type == Shape::Type::kSphere
                             ? 2.f * static_cast<float>(M_PI) * h.x()
                             : 2.f * h.maxCoeff();
    tiles = std::clamp(static_cast<int>(std::ceil(extent / tile_m - 1e-4f)), 1, kMaxTiles);
    tile = tile_m * static_cast<float>(tiles);
  }
  auto procedural = [&](uint64_t seed) {
    return ProceduralTexture(mat, seed, std::min(2048, 512 * tiles), tiles);
  };
  RenderPart p;
  p.color = mat.color;
  if (mat.kind == Material::Kind::kProcedural) p.texture = procedural(texture_seed);
  if (mat.kind == Material::Kind::kImage) p.texture = LoadTextureRgb(mat.image);
  const Eigen::Vector3f X = Eigen::Vector3f::UnitX(), Y = Eigen::Vector3f::UnitY(),
                        Z = Eigen::Vector3f::UnitZ();
  switch (shape.type) {
    case Shape::Type::kQuad:
      AddRect(p, Eigen::Vector3f::Zero(), X * h.x(), Y * h.y(), tile, 4);
      break;
    case Shape::Type::kBox: {
      // A procedural box gets another texture (seed) on each face: with one texture all faces
      // would show the same pattern and a box would have several equally good poses.
      const Eigen::Vector3f c[6] = {Z * h.z(),  -Z * h.z(), X * h.x(),
                                    -X * h.x(), Y * h.y(),  -Y * h.y()};
      const Eigen::Vector3f ex[6] = {X * h.x(), Y * h.y(), Y * h.y(),
                                     Z * h.z(), Z * h.z(), X * h.x()};
      const Eigen::Vector3f ey[6] = {Y * h.y(), X * h.x(), Z * h.z(),
                                     Y * h.y(), X * h.x(), Z * h.z()};
      for (int face = 0; face < 6; ++face) {
        if (mat.kind == Material::Kind::kProcedural && face > 0) {
          RenderPart q;
          q.color = mat.color;
          q.texture =
              procedural(texture_seed + 0x9E3779B97F4A7C15ull * static_cast<uint64_t>(face));
          AddRect(q, c[face], ex[face], ey[face], tile);
          rm.parts.push_back(std::move(q));
        } else {
          AddRect(p, c[face], ex[face], ey[face], tile);
        }
      }
      break;
    }
    case Shape::Type::kCylinder: {
      const int n = 48;
      const float r = h.x();
      for (int i = 0; i < n; ++i) {
        const float a0 = static_cast<float>(2 * M_PI * i / n),
                    a1 = static_cast<float>(2 * M_PI * (i + 1) / n);
        const Eigen::Vector3f p0(r * std::cos(a0), r * std::sin(a0), 0),
            p1(r * std::cos(a1), r * std::sin(a1), 0);
        const float u0 = a0 * r / tile, u1 = a1 * r / tile, vz = 2 * h.z() / tile;
        const Eigen::Vector3f lo(0, 0, -h.z()), hi(0, 0, h.z());
        const size_t base = p.positions.size();
        AddTri(p, p0 + lo, p1 + lo, p1 + hi, {u0, 0}, {u1, 0}, {u1, vz});
        AddTri(p, p0 + lo, p1 + hi, p0 + hi, {u0, 0}, {u1, vz}, {u0, vz});
        const Eigen::Vector3f n0 = p0.normalized(), n1 = p1.normalized();  // smooth side normals
        const Eigen::Vector3f ns[6] = {n0, n1, n1, n0, n1, n0};
        for (int k = 0; k < 6; ++k) p.normals[base + static_cast<size_t>(k)] = ns[k];
        AddTri(p, hi, p0 + hi, p1 + hi, {0.5f, 0.5f}, {0.5f + p0.x() / tile, 0.5f + p0.y() / tile},
               {0.5f + p1.x() / tile, 0.5f + p1.y() / tile});
        AddTri(p, lo, p1 + lo, p0 + lo, {0.5f, 0.5f}, {0.5f + p1.x() / tile, 0.5f + p1.y() / tile},
               {0.5f + p0.x() / tile, 0.5f + p0.y() / tile});
      }
      break;
    }
    case Shape::Type::kSphere: {
      const int nu = 48, nv = 24;
      const float r = h.x();
      auto P = [&](int i, int j) {
        const double lon = 2 * M_PI * i / nu, lat = M_PI * j / nv - M_PI / 2;
        return Eigen::Vector3f(static_cast<float>(r * std::cos(lat) * std::cos(lon)),
                               static_cast<float>(r * std::cos(lat) * std::sin(lon)),
                               static_cast<float>(r * std::sin(lat)));
      };
      auto T = [&](int i, int j) {
        return Eigen::Vector2f(static_cast<float>(2 * M_PI * r * i / nu / tile),
                               static_cast<float>(M_PI * r * j / nv / tile));
      };
      for (int i = 0; i < nu; ++i) {
        for (int j = 0; j < nv; ++j) {
          const size_t base = p.positions.size();
          AddTri(p, P(i, j), P(i + 1, j), P(i + 1, j + 1), T(i, j), T(i + 1, j), T(i + 1, j + 1));
          AddTri(p, P(i, j), P(i + 1, j + 1), P(i, j + 1), T(i, j), T(i + 1, j + 1), T(i, j + 1));
          for (size_t k = base; k < p.positions.size(); ++k)
            p.normals[k] = p.positions[k].normalized();
        }
      }
      break;
    }
    case Shape::Type::kMesh:
      break;
  }
  rm.parts.push_back(std::move(p));
  return rm;
}

}  // namespace jr
