#include "render/renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/gl_context.h"

namespace jr {

namespace {

const char* kVertexShader = R"(#version 330
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 nrm;
layout(location = 2) in vec2 uv;
uniform mat4 cam_from_obj;
uniform mat4 proj;
out vec3 v_n;
out vec2 v_uv;
out float v_z;
void main() {
  vec4 pc = cam_from_obj * vec4(pos, 1.0);
  v_z = pc.z;
  v_n = mat3(cam_from_obj) * nrm;
  v_uv = uv;
  gl_Position = proj * pc;
}
)";

const char* kFragmentShader = R"(#version 330
in vec3 v_n;
in vec2 v_uv;
in float v_z;
uniform sampler2D tex;
uniform int use_tex;
uniform vec3 color;
uniform vec3 light_cam;
uniform float ambient;
uniform uint inst;
layout(location = 0) out vec4 out_color;
layout(location = 1) out float out_z;
layout(location = 2) out uint out_id;
void main() {
  vec3 base = use_tex == 1 ? texture(tex, v_uv).rgb : color;
  float lambert = abs(dot(normalize(v_n), light_cam));
  out_color = vec4(base * (ambient + (1.0 - ambient) * lambert), 1.0);
  out_z = v_z;
  out_id = inst;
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
    JR_FAIL("renderer: shader compilation failed: ", log);
  }
  return s;
}

struct GpuPart {
  GLuint vao = 0, vbo = 0, tex = 0;
  GLsizei count = 0;
  Eigen::Vector3f color;
};

}  // namespace

struct Renderer::Impl {
  std::unique_ptr<GlContext> ctx;
  Intrinsics K;
  double near_m, far_m;
  GLuint fbo = 0, rb_color = 0, rb_z = 0, rb_id = 0, rb_depth = 0, program = 0;
  std::vector<std::vector<GpuPart>> meshes;
  Eigen::Matrix4f proj;
};

Renderer::Renderer(const Intrinsics& K, double near_m, double far_m) : impl_(new Impl) {
  Impl& m = *impl_;
  m.ctx = GlContext::CreateHeadless();
  m.K = K;
  m.near_m = near_m;
  m.far_m = far_m;
  const int W = K.width, H = K.height;
  GLint max_rb = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  JR_CHECK(W <= max_rb && H <= max_rb, "renderer: ", W, "x", H,
           " exceeds GL_MAX_RENDERBUFFER_SIZE ", max_rb);
  glGenFramebuffers(1, &m.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  auto make_rb = [&](GLenum fmt, GLenum attach) {
    GLuint rb;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, fmt, W, H);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, attach, GL_RENDERBUFFER, rb);
    return rb;
  };
  m.rb_color = make_rb(GL_RGBA8, GL_COLOR_ATTACHMENT0);
  m.rb_z = make_rb(GL_R32F, GL_COLOR_ATTACHMENT1);
  m.rb_id = make_rb(GL_R32UI, GL_COLOR_ATTACHMENT2);
  m.rb_depth = make_rb(GL_DEPTH_COMPONENT32F, GL_DEPTH_ATTACHMENT);
  JR_CHECK(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE,
           "renderer: framebuffer incomplete");
  const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glDrawBuffers(3, bufs);
  m.program = glCreateProgram();
  glAttachShader(m.program, Compile(GL_VERTEX_SHADER, kVertexShader));
  glAttachShader(m.program, Compile(GL_FRAGMENT_SHADER, kFragmentShader));
  glLinkProgram(m.program);
  GLint ok = 0;
  glGetProgramiv(m.program, GL_LINK_STATUS, &ok);
  JR_CHECK(ok, "renderer: shader program failed to link");
  // Projection of camera.h: x_ndc = 2 (fx X/Z + cx + 0.5) / W - 1 and likewise for y (not flipped:
  // window row r is image row r, and glReadPixels returns row 0 first).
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
  glDisable(GL_MULTISAMPLE);
  glDisable(GL_DITHER);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
}

Renderer::~Renderer() {
  for (auto& mesh : impl_->meshes) {
    for (auto& p : mesh) {
      glDeleteBuffers(1, &p.vbo);
      glDeleteVertexArrays(1, &p.vao);
      if (p.tex) glDeleteTextures(1, &p.tex);
    }
  }
  glDeleteFramebuffers(1, &impl_->fbo);
  GLuint rbs[4] = {impl_->rb_color, impl_->rb_z, impl_->rb_id, impl_->rb_depth};
  glDeleteRenderbuffers(4, rbs);
  glDeleteProgram(impl_->program);
}

const std::string& Renderer::gl_renderer() const { return impl_->ctx->renderer(); }

int Renderer::AddMesh(const RenderMesh& mesh) {
  std::vector<GpuPart> gpu;
  for (const auto& part : mesh.parts) {
    GpuPart g;
    g.count = static_cast<GLsizei>(part.positions.size());
    g.color = part.color;
    std::vector<float> data;
    data.reserve(part.positions.size() * 8);
    for (size_t i = 0; i < part.positions.size(); ++i) {
      const auto& p = part.positions[i];
      const auto& nn = part.normals[i];
      const Eigen::Vector2f t = i < part.uvs.size() ? part.uvs[i] : Eigen::Vector2f(0, 0);
      data.insert(data.end(), {p.x(), p.y(), p.z(), nn.x(), nn.y(), nn.z(), t.x(), t.y()});
    }
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
                 GL_STATIC_DRAW);
    for (GLuint a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      const GLint comps = a == 2 ? 2 : 3;
      glVertexAttribPointer(a, comps, GL_FLOAT, GL_FALSE, 8 * sizeof(float),
                            reinterpret_cast<void*>(static_cast<uintptr_t>(a * 3 * sizeof(float))));
    }
    if (!part.texture.empty()) {
      // OBJ texture coordinates have v = 0 at the bottom row of the image.
      cv::Mat flipped;
      cv::flip(part.texture, flipped, 0);
      glGenTextures(1, &g.tex);
      glBindTexture(GL_TEXTURE_2D, g.tex);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, flipped.cols, flipped.rows, 0, GL_RGB,
                   GL_UNSIGNED_BYTE, flipped.data);
      glGenerateMipmap(GL_TEXTURE_2D);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    }
    gpu.push_back(g);
  }
  glBindVertexArray(0);
  impl_->meshes.push_back(std::move(gpu));
  return static_cast<int>(impl_->meshes.size()) - 1;
}

RenderedImages Renderer::Render(const Rigid3& world_from_camera, const std::vector<DrawItem>& items,
                                const Eigen::Vector3d& light_dir_world, double ambient) {
  Impl& m = *impl_;
  const int W = m.K.width, H = m.K.height;
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  const GLfloat bg[4] = {0.f, 0.f, 0.f, 1.f}, zero[4] = {0, 0, 0, 0};
  const GLuint zero_u[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, bg);
  glClearBufferfv(GL_COLOR, 1, zero);
  glClearBufferuiv(GL_COLOR, 2, zero_u);
  glClear(GL_DEPTH_BUFFER_BIT);
  glUseProgram(m.program);
  const GLint u_cam = glGetUniformLocation(m.program, "cam_from_obj");
  glUniformMatrix4fv(glGetUniformLocation(m.program, "proj"), 1, GL_FALSE, m.proj.data());
  const Rigid3 camera_from_world = world_from_camera.Inverse();
  const Eigen::Vector3f light_cam =
      (camera_from_world.rotation * light_dir_world).normalized().cast<float>();
  glUniform3fv(glGetUniformLocation(m.program, "light_cam"), 1, light_cam.data());
  glUniform1f(glGetUniformLocation(m.program, "ambient"), static_cast<float>(ambient));
  glUniform1i(glGetUniformLocation(m.program, "tex"), 0);
  const GLint u_use_tex = glGetUniformLocation(m.program, "use_tex");
  const GLint u_color = glGetUniformLocation(m.program, "color");
  const GLint u_inst = glGetUniformLocation(m.program, "inst");
  for (const auto& it : items) {
    JR_CHECK(it.mesh >= 0 && static_cast<size_t>(it.mesh) < m.meshes.size(),
             "renderer: bad mesh index");
    const Eigen::Matrix4f cam_from_obj =
        (camera_from_world * it.world_from_item).Matrix().cast<float>();
    glUniformMatrix4fv(u_cam, 1, GL_FALSE, cam_from_obj.data());
    glUniform1ui(u_inst, it.instance_id);
    for (const auto& p : m.meshes[static_cast<size_t>(it.mesh)]) {
      glUniform1i(u_use_tex, p.tex ? 1 : 0);
      glUniform3fv(u_color, 1, p.color.data());
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, p.tex);
      glBindVertexArray(p.vao);
      glDrawArrays(GL_TRIANGLES, 0, p.count);
    }
  }
  glBindVertexArray(0);
  RenderedImages out;
  cv::Mat rgba(H, W, CV_8UC4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  cv::cvtColor(rgba, out.rgb, cv::COLOR_RGBA2BGR);
  out.depth.create(H, W, CV_32F);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, W, H, GL_RED, GL_FLOAT, out.depth.data);
  cv::Mat ids32(H, W, CV_32S);
  glReadBuffer(GL_COLOR_ATTACHMENT2);
  glReadPixels(0, 0, W, H, GL_RED_INTEGER, GL_UNSIGNED_INT, ids32.data);
  ids32.convertTo(out.ids, CV_16U);
  const GLenum err = glGetError();
  JR_CHECK(err == GL_NO_ERROR, "renderer: OpenGL error 0x", std::hex, err);
  return out;
}

}  // namespace jr
