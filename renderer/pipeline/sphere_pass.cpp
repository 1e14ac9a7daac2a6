// Terrell pipeline: the sphere pass (see sphere_pass.h).
#include "renderer/pipeline/sphere_pass.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "renderer/physics/relativity.h"

namespace terrell::pipeline {

namespace {

const void* buffer_offset(std::size_t bytes) { return reinterpret_cast<const void*>(bytes); }

}  // namespace

// Uploaded once per sphere version; the buffer objects live as long as the pass.
void SpherePass::upload(const gl::Api& g, const physics::SphereMesh& sphere) {
  if (!vertices_) vertices_ = gl::make_buffer(g);
  if (!indices_) indices_ = gl::make_buffer(g);
  rest_.resize(sphere.positions.size());
  for (std::size_t i = 0; i < sphere.positions.size(); ++i) {
    rest_[i] = glm::vec3(physics::aberrate_to_rest(glm::dvec3(sphere.positions[i]), sphere.beta));
  }
  const std::size_t position_bytes = sphere.positions.size() * sizeof(glm::vec3);
  const std::size_t texcoord_bytes = sphere.texcoords.size() * sizeof(glm::vec2);
  const std::size_t rest_bytes = rest_.size() * sizeof(glm::vec3);
  g.BindBuffer(GL_ARRAY_BUFFER, vertices_.id());
  g.BufferData(GL_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(position_bytes + texcoord_bytes + rest_bytes), nullptr,
               GL_STATIC_DRAW);
  g.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(position_bytes),
                  sphere.positions.data());
  g.BufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(position_bytes),
                  static_cast<GLsizeiptr>(texcoord_bytes), sphere.texcoords.data());
  g.BufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(position_bytes + texcoord_bytes),
                  static_cast<GLsizeiptr>(rest_bytes), rest_.data());
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.id());
  g.BufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(sphere.indices.size() * sizeof(std::uint32_t)),
               sphere.indices.data(), GL_STATIC_DRAW);
}

void SpherePass::draw(const gl::Api& g, const physics::SphereMesh& sphere, std::uint64_t version,
                      SphereArrays arrays, const SkyCamera& camera, const SphereSource& source) {
  const bool cube = source.kind == SphereSource::Kind::cube;
  g.UseProgram(0);
  g.BindVertexArray(0);
  g.BindBuffer(GL_ARRAY_BUFFER, 0);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  g.Disable(GL_DEPTH_TEST);
  g.Disable(GL_CULL_FACE);
  g.Disable(GL_BLEND);
  g.Disable(GL_LIGHTING);
  g.MatrixMode(GL_PROJECTION);
  const double aspect = static_cast<double>(camera.width) / camera.height;
  const glm::dmat4 proj = glm::perspective(camera.fov_y, aspect, 0.05, 10.0);
  g.LoadMatrixd(glm::value_ptr(proj));
  g.MatrixMode(GL_MODELVIEW);
  const glm::dmat4 rot = glm::mat4_cast(glm::conjugate(camera.orientation));
  g.LoadMatrixd(glm::value_ptr(rot));
  g.ActiveTexture(GL_TEXTURE0);
  g.ClientActiveTexture(GL_TEXTURE0);
  const GLenum target = cube ? GL_TEXTURE_CUBE_MAP : GL_TEXTURE_2D;
  g.Enable(target);
  g.TexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
  g.EnableClientState(GL_VERTEX_ARRAY);
  g.EnableClientState(GL_TEXTURE_COORD_ARRAY);
  // Cube maps take the client-array path only through buffers (the rest directions live there).
  const bool buffers = cube || arrays == SphereArrays::buffers;
  const std::size_t position_bytes = sphere.positions.size() * sizeof(glm::vec3);
  const std::size_t texcoord_bytes = sphere.texcoords.size() * sizeof(glm::vec2);
  if (buffers) {
    if (uploaded_version_ != version) {
      upload(g, sphere);
      uploaded_version_ = version;
    }
    g.BindBuffer(GL_ARRAY_BUFFER, vertices_.id());
    g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.id());
    g.VertexPointer(3, GL_FLOAT, 0, buffer_offset(0));
    if (cube) {
      g.TexCoordPointer(3, GL_FLOAT, 0, buffer_offset(position_bytes + texcoord_bytes));
    } else {
      g.TexCoordPointer(2, GL_FLOAT, 0, buffer_offset(position_bytes));
    }
  } else {
    g.VertexPointer(3, GL_FLOAT, 0, sphere.positions.data());
    g.TexCoordPointer(2, GL_FLOAT, 0, sphere.texcoords.data());
  }
  auto draw_range = [&](const physics::IndexRange& r) {
    if (r.count == 0) return;
    if (buffers) {
      g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                     buffer_offset(r.first * sizeof(std::uint32_t)));
    } else {
      g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                     sphere.indices.data() + r.first);
    }
  };
  if (cube) {
    g.BindTexture(GL_TEXTURE_CUBE_MAP, source.cube);
    g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(sphere.indices.size()), GL_UNSIGNED_INT,
                   buffer_offset(0));
  } else if (source.kind == SphereSource::Kind::atlas) {
    // One texture; each tile's triangles carry face coordinates, which the texture matrix
    // takes to the tile's place in the atlas (physics::atlas_uv_transform).
    g.BindTexture(GL_TEXTURE_2D, source.atlas);
    g.MatrixMode(GL_TEXTURE);
    for (const physics::AtlasTile& t : source.plan->tiles) {
      const glm::dvec4 a = physics::atlas_uv_transform(t, source.plan->gutter, source.atlas_width,
                                                       source.atlas_height);
      glm::dmat4 m(1.0);
      m[0][0] = a.x;
      m[3][0] = a.y;
      m[1][1] = a.z;
      m[3][1] = a.w;
      g.LoadMatrixd(glm::value_ptr(m));
      const auto& ranges = (*source.tile_ranges)[static_cast<std::size_t>(t.face)];
      draw_range(ranges[static_cast<std::size_t>(t.j * t.tiles + t.i)]);
    }
    g.LoadIdentity();
    g.MatrixMode(GL_MODELVIEW);
  } else {
    for (int f = 0; f < physics::kFaceCount; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      if (source.rects[fi].z <= 0 || source.rects[fi].w <= 0) continue;  // a face no pixel sees
      g.BindTexture(GL_TEXTURE_2D, source.faces[fi]);
      draw_range(sphere.faces[fi]);
    }
  }
  g.BindBuffer(GL_ARRAY_BUFFER, 0);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  g.DisableClientState(GL_TEXTURE_COORD_ARRAY);
  g.DisableClientState(GL_VERTEX_ARRAY);
  g.Disable(target);
  g.BindTexture(target, 0);
  g.LoadIdentity();
  g.MatrixMode(GL_PROJECTION);
  g.LoadIdentity();
  g.MatrixMode(GL_MODELVIEW);
}

}  // namespace terrell::pipeline
