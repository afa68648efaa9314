#include "io/ply.h"

#include <cstring>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/strings.h"

namespace jr {
namespace {

struct Prop {
  std::string name, type, list_count_type;
  bool is_list = false;
};
struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Prop> props;
};

size_t TypeSize(const std::string& t, const std::string& where) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  JR_FAIL(where, ": unknown PLY property type '", t, "'");
}

double ReadBinary(const char* p, const std::string& t) {
  if (t == "char" || t == "int8") return static_cast<int8_t>(*p);
  if (t == "uchar" || t == "uint8") return static_cast<uint8_t>(*p);
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  if (t == "short" || t == "int16") return get(int16_t{});
  if (t == "ushort" || t == "uint16") return get(uint16_t{});
  if (t == "int" || t == "int32") return get(int32_t{});
  if (t == "uint" || t == "uint32") return get(uint32_t{});
  if (t == "float" || t == "float32") return get(float{});
  return get(double{});
}

}  // namespace

Mesh ReadPly(const std::filesystem::path& path) {
  const std::string data = ReadFileToString(path);
  const std::string src = path.string();
  const size_t hend = data.find("end_header");
  JR_CHECK(data.rfind("ply", 0) == 0 && hend != std::string::npos, src, ": not a PLY file");
  size_t body = data.find('\n', hend);
  JR_CHECK(body != std::string::npos, src, ": truncated header");
  ++body;
  std::istringstream header(data.substr(0, hend));
  std::string line, format;
  std::vector<Element> elems;
  while (std::getline(header, line)) {
    auto tok = SplitWhitespace(line);
    if (tok.empty()) continue;
    if (tok[0] == "format") {
      JR_CHECK(tok.size() >= 2, src, ": bad format line");
      format = std::string(tok[1]);
    } else if (tok[0] == "element") {
      JR_CHECK(tok.size() == 3, src, ": bad element line");
      long long n;
      JR_CHECK(ParseInt(tok[2], &n) && n >= 0 && n < 100000000, src, ": bad element count");
      elems.push_back({std::string(tok[1]), static_cast<size_t>(n), {}});
    } else if (tok[0] == "property") {
      JR_CHECK(!elems.empty(), src, ": property before element");
      Prop p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        p.list_count_type = std::string(tok[2]);
        p.type = std::string(tok[3]);
        p.name = std::string(tok[4]);
      } else {
        JR_CHECK(tok.size() == 3, src, ": bad property line");
        p.type = std::string(tok[1]);
        p.name = std::string(tok[2]);
      }
      elems.back().props.push_back(p);
    }
  }
  JR_CHECK(format == "ascii" || format == "binary_little_endian", src, ": PLY format '", format,
           "' is not supported (ascii or binary_little_endian)");
  const bool ascii = format == "ascii";
  Mesh mesh;
  std::istringstream asc(ascii ? data.substr(body) : std::string());
  size_t pos = body;
  auto next = [&](const std::string& type) -> double {
    if (ascii) {
      std::string tok;
      JR_CHECK(static_cast<bool>(asc >> tok), src, ": truncated data");
      double v;
      JR_CHECK(ParseDouble(tok, &v), src, ": bad number '", tok, "'");
      return v;
    }
    const size_t n = TypeSize(type, src);
    JR_CHECK(pos + n <= data.size(), src, ": truncated data");
    const double v = ReadBinary(data.data() + pos, type);
    pos += n;
    return v;
  };
  for (const auto& e : elems) {
    for (size_t i = 0; i < e.count; ++i) {
      Eigen::Vector3f xyz = Eigen::Vector3f::Zero();
      std::array<uint8_t, 3> rgb{0, 0, 0};
      Eigen::Vector2f uv = Eigen::Vector2f::Zero();
      bool has_rgb = false, has_uv = false;
      for (const auto& p : e.props) {
        if (p.is_list) {
          const double cnt = next(p.list_count_type);
          JR_CHECK(cnt >= 0 && cnt < 1000, src, ": bad list length");
          std::vector<int> idx;
          for (int k = 0; k < static_cast<int>(cnt); ++k)
            idx.push_back(static_cast<int>(next(p.type)));
          if (e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index")) {
            for (size_t k = 2; k < idx.size(); ++k)
              mesh.faces.emplace_back(idx[0], idx[k - 1], idx[k]);
          }
          continue;
        }
        const double v = next(p.type);
        if (e.name != "vertex") continue;
        if (p.name == "x")
          xyz.x() = static_cast<float>(v);
        else if (p.name == "y")
          xyz.y() = static_cast<float>(v);
        else if (p.name == "z")
          xyz.z() = static_cast<float>(v);
        else if (p.name == "red")
          rgb[0] = static_cast<uint8_t>(v), has_rgb = true;
        else if (p.name == "green")
          rgb[1] = static_cast<uint8_t>(v);
        else if (p.name == "blue")
          rgb[2] = static_cast<uint8_t>(v);
        else if (p.name == "u" || p.name == "s" || p.name == "texture_u")
          uv.x() = static_cast<float>(v), has_uv = true;
        else if (p.name == "v" || p.name == "t" || p.name == "texture_v")
          uv.y() = static_cast<float>(v);
      }
      if (e.name == "vertex") {
        mesh.vertices.push_back(xyz);
        if (has_rgb) mesh.colors.push_back(rgb);
        if (has_uv) mesh.uvs.push_back(uv);
      }
    }
  }
  const int nv = static_cast<int>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    JR_CHECK(f.minCoeff() >= 0 && f.maxCoeff() < nv, src, ": face index out of range");
  }
  if (mesh.colors.size() != mesh.vertices.size()) mesh.colors.clear();
  if (mesh.uvs.size() != mesh.vertices.size()) mesh.uvs.clear();
  return mesh;
}

void WritePly(const std::filesystem::path& path, const Mesh& mesh) {
  const bool color = !mesh.colors.empty() && mesh.colors.size() == mesh.vertices.size();
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment jointrecon\nelement vertex "
    << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (color) h << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h << "element face " << mesh.faces.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string out = h.str();
  out.reserve(out.size() + mesh.vertices.size() * 15 + mesh.faces.size() * 13);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    out.append(reinterpret_cast<const char*>(mesh.vertices[i].data()), 12);
    if (color) out.append(reinterpret_cast<const char*>(mesh.colors[i].data()), 3);
  }
  for (const auto& f : mesh.faces) {
    out.push_back(3);
    const int32_t idx[3] = {f[0], f[1], f[2]};
    out.append(reinterpret_cast<const char*>(idx), 12);
  }
  WriteFileAtomic(path, out);
}

}  // namespace jr
