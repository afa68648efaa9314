#include "render/point_render.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/gl_context.h"

namespace jr {

namespace {

// One program for all primitives: `lit` meshes get head-light shading from their face normal
// (abs, so that open meshes and back faces stay visible), points and lines keep their colour.
const char* kVertexShader = R"(#version 330
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 col;
layout(location = 2) in vec3 nrm;
uniform mat4 cam_from_obj;
uniform mat4 proj;
uniform float point_size;
out vec3 v_col;
out vec3 v_n;
out vec3 v_p;
void main() {
  vec4 pc = cam_from_obj * vec4(pos, 1.0);
  v_col = col;
  v_n = mat3(cam_from_obj) * nrm;
  v_p = pc.xyz;
  gl_PointSize = point_size;
  gl_Position = proj * pc;
}
)";

const char* kFragmentShader = R"(#version 330
in vec3 v_col;
in vec3 v_n;
in vec3 v_p;
uniform int lit;
layout(location = 0) out vec4 out_color;
void main() {
  vec3 c = v_col;
  if (lit == 1) {
    float l = abs(dot(normalize(v_n), normalize(v_p)));
    c = c * (0.35 + 0.65 * l);
  }
  out_color = vec4(c, 1.0);
}
)";

GLuint Compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    JR_FAIL("point renderer: shader compilation failed: ", log);
  }
  return s;
}

enum class Kind { kPoints, kLines, kTriangles };

struct Geometry {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
  Kind kind = Kind::kPoints;
};

Eigen::Vector3f Rgb01(const std::array<uint8_t, 3>& c) {
  return Eigen::Vector3f(c[0], c[1], c[2]) / 255.f;
}

}  // namespace

struct PointRenderer::Impl {
  std::unique_ptr<GlContext> ctx;
  Intrinsics K;
  GLuint fbo = 0, rb_color = 0, rb_depth = 0, program = 0;
  std::vector<Geometry> geometries;
  Eigen::Matrix4f proj;

  // Interleaved pos, colour, normal (9 floats per vertex).
  int Upload(const std::vector<float>& data, Kind kind) {
    Geometry g;
    g.kind = kind;
    g.count = static_cast<GLsizei>(data.size() / 9);
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)),
                 data.empty() ? nullptr : data.data(), GL_STATIC_DRAW);
    for (GLuint a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float),
                            reinterpret_cast<void*>(static_cast<uintptr_t>(a * 3 * sizeof(float))));
    }
    glBindVertexArray(0);
    geometries.push_back(g);
    return static_cast<int>(geometries.size()) - 1;
  }
};

PointRenderer::PointRenderer(const Intrinsics& K, double near_m, double far_m) : impl_(new Impl) {
  JR_CHECK(K.width > 0 && K.height > 0 && K.fx > 0 && K.fy > 0, "point renderer: bad intrinsics ",
           K.width, "x", K.height);
  JR_CHECK(near_m > 0 && far_m > near_m, "point renderer: need 0 < near_m < far_m");
  Impl& m = *impl_;
  m.ctx = GlContext::CreateHeadless();
  m.K = K;
  const int W = K.width, H = K.height;
  GLint max_rb = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  JR_CHECK(W <= max_rb && H <= max_rb, "point renderer: ", W, "x", H,
           " exceeds GL_MAX_RENDERBUFFER_SIZE ", max_rb);
  glGenFramebuffers(1, &m.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  glGenRenderbuffers(1, &m.rb_color);
  glBindRenderbuffer(GL_RENDERBUFFER, m.rb_color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, W, H);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m.rb_color);
  glGenRenderbuffers(1, &m.rb_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, m.rb_depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, W, H);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m.rb_depth);
  JR_CHECK(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE,
           "point renderer: framebuffer incomplete");
  const GLenum buf = GL_COLOR_ATTACHMENT0;
  glDrawBuffers(1, &buf);
  m.program = glCreateProgram();
  const GLuint vs = Compile(GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs = Compile(GL_FRAGMENT_SHADER, kFragmentShader);
  glAttachShader(m.program, vs);
  glAttachShader(m.program, fs);
  glLinkProgram(m.program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(m.program, GL_LINK_STATUS, &ok);
  JR_CHECK(ok, "point renderer: shader program failed to link");
  // The projection of renderer.cpp: camera.h pixel centres, image row 0 read back first.
  const double n = near_m, f = far_m;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2 * K.fx / W;
  P(0, 2) = 2 * (K.cx + 0.5) / W - 1;
  P(1, 1) = 2 * K.fy / H;
  P(1, 2) = 2 * (K.cy + 0.5) / H - 1;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = 1;
  m.proj = P.cast<float>();
  glViewport(0, 0, W, H);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
}

PointRenderer::~PointRenderer() {
  for (auto& g : impl_->geometries) {
    glDeleteBuffers(1, &g.vbo);
    glDeleteVertexArrays(1, &g.vao);
  }
  glDeleteFramebuffers(1, &impl_->fbo);
  GLuint rbs[2] = {impl_->rb_color, impl_->rb_depth};
  glDeleteRenderbuffers(2, rbs);
  glDeleteProgram(impl_->program);
}

const Intrinsics& PointRenderer::intrinsics() const { return impl_->K; }

int PointRenderer::AddPoints(const std::vector<Eigen::Vector3f>& points,
                             const std::vector<std::array<uint8_t, 3>>& rgb) {
  JR_CHECK(rgb.size() == points.size() || rgb.size() == 1,
           "point renderer: need one colour per point or a single colour (", points.size(),
           " points, ", rgb.size(), " colours)");
  std::vector<float> data;
  data.reserve(points.size() * 9);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f c = Rgb01(rgb.size() == 1 ? rgb[0] : rgb[i]);
    const auto& p = points[i];
    data.insert(data.end(), {p.x(), p.y(), p.z(), c.x(), c.y(), c.z(), 0.f, 0.f, 1.f});
  }
  return impl_->Upload(data, Kind::kPoints);
}

int PointRenderer::AddPolyline(const std::vector<Eigen::Vector3f>& points,
                               const std::array<uint8_t, 3>& rgb) {
  const Eigen::Vector3f c = Rgb01(rgb);
  std::vector<float> data;
  for (size_t i = 1; i < points.size(); ++i) {
    for (const auto& p : {points[i - 1], points[i]})
      data.insert(data.end(), {p.x(), p.y(), p.z(), c.x(), c.y(), c.z(), 0.f, 0.f, 1.f});
  }
  return impl_->Upload(data, Kind::kLines);
}

int PointRenderer::AddMesh(const Mesh& mesh, const std::array<uint8_t, 3>& rgb) {
  const bool has_colors = mesh.colors.size() == mesh.vertices.size();
  const Eigen::Vector3f flat = Rgb01(rgb);
  std::vector<float> data;
  data.reserve(mesh.faces.size() * 27);
  const int nv = static_cast<int>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    JR_CHECK(f.minCoeff() >= 0 && f.maxCoeff() < nv, "point renderer: face index out of range");
    const Eigen::Vector3f& a = mesh.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3f& b = mesh.vertices[static_cast<size_t>(f[1])];
    const Eigen::Vector3f& c = mesh.vertices[static_cast<size_t>(f[2])];
    Eigen::Vector3f n = (b - a).cross(c - a);
    n = n.norm() > 0 ? n.normalized() : Eigen::Vector3f::UnitZ();
    for (int k = 0; k < 3; ++k) {
      const size_t vi = static_cast<size_t>(f[k]);
      const Eigen::Vector3f& p = mesh.vertices[vi];
      const Eigen::Vector3f col = has_colors ? Rgb01(mesh.colors[vi]) : flat;
      data.insert(data.end(),
                  {p.x(), p.y(), p.z(), col.x(), col.y(), col.z(), n.x(), n.y(), n.z()});
    }
  }
  return impl_->Upload(data, Kind::kTriangles);
}

cv::Mat PointRenderer::Render(const Rigid3& world_from_camera,
                              const std::vector<PointDrawItem>& items,
                              const std::array<uint8_t, 3>& background_rgb) {
  Impl& m = *impl_;
  const int W = m.K.width, H = m.K.height;
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  glViewport(0, 0, W, H);
  const Eigen::Vector3f bg = Rgb01(background_rgb);
  const GLfloat bgc[4] = {bg.x(), bg.y(), bg.z(), 1.f};
  glClearBufferfv(GL_COLOR, 0, bgc);
  glClear(GL_DEPTH_BUFFER_BIT);
  glUseProgram(m.program);
  glUniformMatrix4fv(glGetUniformLocation(m.program, "proj"), 1, GL_FALSE, m.proj.data());
  const GLint u_cam = glGetUniformLocation(m.program, "cam_from_obj");
  const GLint u_lit = glGetUniformLocation(m.program, "lit");
  const GLint u_size = glGetUniformLocation(m.program, "point_size");
  const Rigid3 camera_from_world = world_from_camera.Inverse();
  for (const auto& it : items) {
    JR_CHECK(it.geometry >= 0 && static_cast<size_t>(it.geometry) < m.geometries.size(),
             "point renderer: bad geometry index ", it.geometry);
    const Geometry& g = m.geometries[static_cast<size_t>(it.geometry)];
    if (g.count == 0) continue;
    const Eigen::Matrix4f cam_from_obj =
        (camera_from_world * it.world_from_item).Matrix().cast<float>();
    glUniformMatrix4fv(u_cam, 1, GL_FALSE, cam_from_obj.data());
    glUniform1i(u_lit, g.kind == Kind::kTriangles ? 1 : 0);
    glUniform1f(u_size, std::max(1.f, it.point_size_px));
    glLineWidth(std::max(1.f, it.line_width_px));
    glBindVertexArray(g.vao);
    glDrawArrays(g.kind == Kind::kPoints  ? GL_POINTS
                 : g.kind == Kind::kLines ? GL_LINES
                                          : GL_TRIANGLES,
                 0, g.count);
  }
  glBindVertexArray(0);
  cv::Mat rgba(H, W, CV_8UC4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  const GLenum err = glGetError();
  JR_CHECK(err == GL_NO_ERROR, "point renderer: OpenGL error 0x", std::hex, err);
  return bgr;
}

Rigid3 OrbitView(const Eigen::Vector3d& target, double distance_m, double azimuth_deg,
                 double elevation_deg, const Eigen::Vector3d& up, const Eigen::Vector3d& forward) {
  const Eigen::Vector3d u = up.normalized();
  // Forward made orthogonal to up; the camera sits behind the target along it.
  Eigen::Vector3d f = forward - forward.dot(u) * u;
  if (f.norm() < 1e-9) f = u.unitOrthogonal();
  f.normalize();
  const double az = azimuth_deg * M_PI / 180.0, el = elevation_deg * M_PI / 180.0;
  const Eigen::Vector3d view =
      Eigen::AngleAxisd(az, u) * (std::cos(el) * f - std::sin(el) * u);  // target - eye direction
  const Eigen::Vector3d eye = target - distance_m * view;
  // Looking straight down the up axis leaves no image "up": use forward then.
  const Eigen::Vector3d image_up = std::abs(view.dot(u)) > 0.999 ? f : u;
  return LookAt(eye, target, image_up);
}

}  // namespace jr
