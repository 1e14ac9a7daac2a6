// Terrell gl: one move-only RAII type per GL object (Magnum-style): id(), deleted copy,
// noexcept move; the destructor deletes the object through the table it was made with.
// The owning context must be current on the thread that destroys an object.
#pragma once

#include <atomic>
#include <utility>

#include "renderer/core/result.h"
#include "renderer/gl/api.h"

namespace terrell::gl {

template <class Traits>
class Object {
 public:
  Object() = default;
  Object(const Api& gl, GLuint id) : gl_(&gl), id_(id) {}
  ~Object() { reset(); }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  Object(Object&& o) noexcept : gl_(o.gl_), id_(std::exchange(o.id_, 0u)) {}
  Object& operator=(Object&& o) noexcept {
    if (this != &o) {
      reset();
      gl_ = o.gl_;
      id_ = std::exchange(o.id_, 0u);
    }
    return *this;
  }
  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_ != 0 && gl_ != nullptr) Traits::destroy(*gl_, id_);
    id_ = 0;
  }
  // Live objects of this type made through create() and not yet destroyed (leak checks).
  static long live() { return Traits::live.load(); }

 private:
  const Api* gl_ = nullptr;
  GLuint id_ = 0;
};

namespace detail {
#define TERRELL_GL_TRAITS(Type, gen, del)           \
  struct Type##Traits {                             \
    static inline std::atomic<long> live{0};        \
    static GLuint create(const Api& gl) {           \
      GLuint id = 0;                                \
      gl.gen(1, &id);                               \
      if (id) ++live;                               \
      return id;                                    \
    }                                               \
    static void destroy(const Api& gl, GLuint id) { \
      gl.del(1, &id);                               \
      --live;                                       \
    }                                               \
  };
TERRELL_GL_TRAITS(Texture, GenTextures, DeleteTextures)
TERRELL_GL_TRAITS(Framebuffer, GenFramebuffers, DeleteFramebuffers)
TERRELL_GL_TRAITS(Renderbuffer, GenRenderbuffers, DeleteRenderbuffers)
TERRELL_GL_TRAITS(Buffer, GenBuffers, DeleteBuffers)
TERRELL_GL_TRAITS(VertexArray, GenVertexArrays, DeleteVertexArrays)
TERRELL_GL_TRAITS(Query, GenQueries, DeleteQueries)
#undef TERRELL_GL_TRAITS
struct ShaderTraits {
  static inline std::atomic<long> live{0};
  static void destroy(const Api& gl, GLuint id) {
    gl.DeleteShader(id);
    --live;
  }
};
struct ProgramTraits {
  static inline std::atomic<long> live{0};
  static void destroy(const Api& gl, GLuint id) {
    gl.DeleteProgram(id);
    --live;
  }
};
}  // namespace detail

using Texture = Object<detail::TextureTraits>;
using Framebuffer = Object<detail::FramebufferTraits>;
using Renderbuffer = Object<detail::RenderbufferTraits>;
using Buffer = Object<detail::BufferTraits>;
using VertexArray = Object<detail::VertexArrayTraits>;
using Query = Object<detail::QueryTraits>;
using Shader = Object<detail::ShaderTraits>;
using Program = Object<detail::ProgramTraits>;

Texture make_texture(const Api& gl);
Framebuffer make_framebuffer(const Api& gl);
Renderbuffer make_renderbuffer(const Api& gl);
Buffer make_buffer(const Api& gl);
VertexArray make_vertex_array(const Api& gl);

// Compiles and links a program from GLSL sources; the error carries the info log.
Result<Program> make_program(const Api& gl, const char* vertex_source, const char* fragment_source);

// Sum of live() over every object type: 0 after everything made has been released.
long live_objects();

}  // namespace terrell::gl
