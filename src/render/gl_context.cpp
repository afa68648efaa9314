#include "render/gl_context.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/osmesa.h>

#include "core/error.h"

namespace jr {

std::unique_ptr<GlContext> GlContext::CreateHeadless() {
  std::unique_ptr<GlContext> c(new GlContext());
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_PROFILE,
                         OSMESA_COMPAT_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx) ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  JR_CHECK(ctx != nullptr, "OSMesa: cannot create an off-screen OpenGL context");
  c->ctx_ = ctx;
  // The default framebuffer is unused (we render into FBOs) but OSMesa needs one to be current.
  const int w = 16, h = 16;
  c->buffer_.reset(new unsigned char[w * h * 4]);
  JR_CHECK(OSMesaMakeCurrent(ctx, c->buffer_.get(), GL_UNSIGNED_BYTE, w, h),
           "OSMesa: MakeCurrent failed");
  const GLubyte* r = glGetString(GL_RENDERER);
  const GLubyte* v = glGetString(GL_VERSION);
  c->renderer_ = r ? reinterpret_cast<const char*>(r) : "unknown";
  c->version_ = v ? reinterpret_cast<const char*>(v) : "unknown";
  return c;
}

GlContext::~GlContext() {
  if (ctx_) OSMesaDestroyContext(static_cast<OSMesaContext>(ctx_));
}

}  // namespace jr
