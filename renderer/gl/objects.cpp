// Terrell gl: RAII objects and program building (see objects.h).
#include "renderer/gl/objects.h"

#include <string>
#include <vector>

namespace terrell::gl {

Texture make_texture(const Api& gl) { return Texture(gl, detail::TextureTraits::create(gl)); }
Framebuffer make_framebuffer(const Api& gl) {
  return Framebuffer(gl, detail::FramebufferTraits::create(gl));
}
Renderbuffer make_renderbuffer(const Api& gl) {
  return Renderbuffer(gl, detail::RenderbufferTraits::create(gl));
}
Buffer make_buffer(const Api& gl) { return Buffer(gl, detail::BufferTraits::create(gl)); }
VertexArray make_vertex_array(const Api& gl) {
  return VertexArray(gl, detail::VertexArrayTraits::create(gl));
}

static Result<Shader> compile(const Api& gl, GLenum type, const char* source) {
  Shader shader(gl, gl.CreateShader(type));
  if (!shader) return make_error(ErrorCode::gl, "glCreateShader failed");
  ++detail::ShaderTraits::live;
  gl.ShaderSource(shader.id(), 1, &source, nullptr);
  gl.CompileShader(shader.id());
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint len = 0;
    gl.GetShaderiv(shader.id(), GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<std::size_t>(len > 1 ? len : 1), '\0');
    gl.GetShaderInfoLog(shader.id(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    return make_error(ErrorCode::gl, std::string(type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                                         " shader failed to compile: " + log.data());
  }
  return shader;
}

Result<Program> make_program(const Api& gl, const char* vertex_source,
                             const char* fragment_source) {
  auto vs = compile(gl, GL_VERTEX_SHADER, vertex_source);
  if (!vs) return vs.error();
  auto fs = compile(gl, GL_FRAGMENT_SHADER, fragment_source);
  if (!fs) return fs.error();
  Program program(gl, gl.CreateProgram());
  if (!program) return make_error(ErrorCode::gl, "glCreateProgram failed");
  ++detail::ProgramTraits::live;
  gl.AttachShader(program.id(), vs->id());
  gl.AttachShader(program.id(), fs->id());
  gl.LinkProgram(program.id());
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint len = 0;
    gl.GetProgramiv(program.id(), GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<std::size_t>(len > 1 ? len : 1), '\0');
    gl.GetProgramInfoLog(program.id(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    return make_error(ErrorCode::gl, std::string("program failed to link: ") + log.data());
  }
  return program;
}

long live_objects() {
  return detail::TextureTraits::live + detail::FramebufferTraits::live +
         detail::RenderbufferTraits::live + detail::BufferTraits::live +
         detail::VertexArrayTraits::live + detail::QueryTraits::live + detail::ShaderTraits::live +
         detail::ProgramTraits::live;
}

}  // namespace terrell::gl
