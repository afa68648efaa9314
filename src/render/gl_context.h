#pragma once
// The one place that creates an OpenGL context. Today: OSMesa (Mesa's off-screen software
// renderer, llvmpipe). Mesa 25.1 removed OSMesa; an EGL surfaceless backend can replace this file
// without touching the renderer.
#include <memory>
#include <string>

namespace jr {

class GlContext {
 public:
  // Creates a headless context and makes it current on this thread; throws jr::Error on failure.
  static std::unique_ptr<GlContext> CreateHeadless();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe (...)"
  const std::string& version() const { return version_; }

 private:
  GlContext() = default;
  void* ctx_ = nullptr;
  std::unique_ptr<unsigned char[]> buffer_;
  std::string renderer_, version_;
};

}  // namespace jr
