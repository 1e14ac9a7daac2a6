// Terrell scene loader: buffer views and accessors, validation first, then decoding (see
// accessors.h).

#include "renderer/scene/accessors.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

#include "renderer/scene/checked_math.h"
#include "renderer/scene/gltf_errors.h"

namespace terrell::scene::detail {

static_assert(std::endian::native == std::endian::little,
              "accessor decoding assumes little endian");

namespace {

// Element size in bytes, with the column padding the spec requires for small matrices.
std::uint64_t element_size(int type, int comp_size) {
  const auto cs = static_cast<std::uint64_t>(comp_size);
  if (type == TINYGLTF_TYPE_MAT2 && comp_size == 1) return 8;
  if (type == TINYGLTF_TYPE_MAT3 && comp_size == 1) return 12;
  if (type == TINYGLTF_TYPE_MAT3 && comp_size == 2) return 24;
  return cs * static_cast<std::uint64_t>(type_components(type));
}

const unsigned char* view_data(const tinygltf::Model& model, int view, std::size_t offset) {
  const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(view)];
  return model.buffers[static_cast<std::size_t>(v.buffer)].data.data() + v.byteOffset + offset;
}

// One component as float, with glTF's normalized-integer conversion.
float read_component(const unsigned char* p, int component_type, bool normalized) {
  switch (component_type) {
    case kByte: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(static_cast<float>(v) / 127.0f, -1.0f) : static_cast<float>(v);
    }
    case kUnsignedByte: {
      std::uint8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? static_cast<float>(v) / 255.0f : static_cast<float>(v);
    }
    case kShort: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(static_cast<float>(v) / 32767.0f, -1.0f) : static_cast<float>(v);
    }
    case kUnsignedShort: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? static_cast<float>(v) / 65535.0f : static_cast<float>(v);
    }
    case kUnsignedInt: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? static_cast<float>(static_cast<double>(v) / 4294967295.0)
                        : static_cast<float>(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

std::uint32_t read_uint(const unsigned char* p, int component_type) {
  switch (component_type) {
    case kUnsignedByte: return p[0];
    case kUnsignedShort: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

}  // namespace

int component_size(int component_type) {
  switch (component_type) {
    case kByte:
    case kUnsignedByte: return 1;
    case kShort:
    case kUnsignedShort: return 2;
    case kUnsignedInt:
    case kFloat: return 4;
    default: return 0;
  }
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

Status validate_buffer_views(const tinygltf::Model& model) {
  for (std::size_t i = 0; i < model.bufferViews.size(); ++i) {
    const tinygltf::BufferView& v = model.bufferViews[i];
    const std::string path = at("bufferViews", i);
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size()) {
      return scene_error(path + ".buffer", "buffer " + std::to_string(v.buffer) +
                                               " does not exist (" +
                                               std::to_string(model.buffers.size()) + " buffers)");
    }
    const std::size_t size = model.buffers[static_cast<std::size_t>(v.buffer)].data.size();
    std::uint64_t end = 0;
    if (!checked_add(v.byteOffset, v.byteLength, end) || end > size) {
      return scene_error(path + ".byteLength", "byteOffset " + std::to_string(v.byteOffset) +
                                                   " + byteLength " + std::to_string(v.byteLength) +
                                                   " exceeds buffer " + std::to_string(v.buffer) +
                                                   " (" + std::to_string(size) + " bytes)");
    }
    if (v.byteLength == 0) return scene_error(path + ".byteLength", "must be at least 1");
    if (v.byteStride != 0 && (v.byteStride < 4 || v.byteStride > 252 || v.byteStride % 4 != 0)) {
      return scene_error(path + ".byteStride", "byteStride " + std::to_string(v.byteStride) +
                                                   " must be a multiple of 4 in [4, 252]");
    }
  }
  return {};
}

Status validate_accessor(const tinygltf::Model& model, std::size_t index,
                         const LoadLimits& limits) {
  const tinygltf::Accessor& a = model.accessors[index];
  const std::string path = at("accessors", index);
  const int cs = component_size(a.componentType);
  if (cs == 0) {
    return scene_error(path + ".componentType",
                       "componentType " + std::to_string(a.componentType) + " is not allowed");
  }
  if (type_components(a.type) == 0) return scene_error(path + ".type", "unknown accessor type");
  if (a.count == 0) return scene_error(path + ".count", "must be at least 1");
  const std::uint64_t elem = element_size(a.type, cs);
  if (a.bufferView < 0) {
    if (a.count > limits.max_vertices) {
      return scene_error(path + ".count",
                         "count " + std::to_string(a.count) +
                             " is over max_vertices = " + std::to_string(limits.max_vertices),
                         ErrorCode::limit_exceeded);
    }
  } else {
    if (static_cast<std::size_t>(a.bufferView) >= model.bufferViews.size()) {
      return scene_error(path + ".bufferView",
                         "bufferView " + std::to_string(a.bufferView) + " does not exist (" +
                             std::to_string(model.bufferViews.size()) + " bufferViews)");
    }
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::uint64_t stride = v.byteStride != 0 ? v.byteStride : elem;
    if (stride < elem) {
      return scene_error(at("bufferViews", static_cast<std::size_t>(a.bufferView)) + ".byteStride",
                         "byteStride " + std::to_string(stride) + " is smaller than the " +
                             std::to_string(elem) + "-byte elements of " + path);
    }
    std::uint64_t span = 0, end = 0;
    if (!checked_mul(stride, a.count - 1, span) || !checked_add(span, elem, span) ||
        !checked_add(span, a.byteOffset, end) || end > v.byteLength) {
      return scene_error(
          path, "byteOffset " + std::to_string(a.byteOffset) + " + " + std::to_string(a.count) +
                    " elements (stride " + std::to_string(stride) + ") exceed bufferView " +
                    std::to_string(a.bufferView) + " (" + std::to_string(v.byteLength) + " bytes)");
    }
  }
  if (!a.sparse.isSparse) return {};

  const std::string sp = path + ".sparse";
  if (a.sparse.count <= 0 || static_cast<std::size_t>(a.sparse.count) > a.count) {
    return scene_error(sp + ".count", "count " + std::to_string(a.sparse.count) +
                                          " must be in [1, " + std::to_string(a.count) + "]");
  }
  const auto n = static_cast<std::uint64_t>(a.sparse.count);
  const struct {
    std::string field;
    int view;
    int offset;
    std::uint64_t elem_size;
  } parts[] = {
      {sp + ".indices", a.sparse.indices.bufferView, a.sparse.indices.byteOffset,
       static_cast<std::uint64_t>(component_size(a.sparse.indices.componentType))},
      {sp + ".values", a.sparse.values.bufferView, a.sparse.values.byteOffset, elem},
  };
  const int ict = a.sparse.indices.componentType;
  if (ict != kUnsignedByte && ict != kUnsignedShort && ict != kUnsignedInt) {
    return scene_error(sp + ".indices.componentType",
                       "componentType " + std::to_string(ict) + " is not an unsigned index type");
  }
  for (const auto& part : parts) {
    if (part.view < 0 || static_cast<std::size_t>(part.view) >= model.bufferViews.size()) {
      return scene_error(part.field + ".bufferView",
                         "bufferView " + std::to_string(part.view) + " does not exist (" +
                             std::to_string(model.bufferViews.size()) + " bufferViews)");
    }
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(part.view)];
    std::uint64_t bytes = 0, end = 0;
    if (part.offset < 0 || !checked_mul(n, part.elem_size, bytes) ||
        !checked_add(bytes, static_cast<std::uint64_t>(part.offset), end) || end > v.byteLength) {
      return scene_error(part.field, std::to_string(n) + " sparse elements at byteOffset " +
                                         std::to_string(part.offset) + " exceed bufferView " +
                                         std::to_string(part.view) + " (" +
                                         std::to_string(v.byteLength) + " bytes)");
    }
  }
  return {};
}

Result<std::vector<std::uint32_t>> sparse_indices(const tinygltf::Model& model, std::size_t index) {
  const tinygltf::Accessor& a = model.accessors[index];
  const int ct = a.sparse.indices.componentType;
  const auto cs = static_cast<std::size_t>(component_size(ct));
  const unsigned char* p = view_data(model, a.sparse.indices.bufferView,
                                     static_cast<std::size_t>(a.sparse.indices.byteOffset));
  std::vector<std::uint32_t> out(static_cast<std::size_t>(a.sparse.count));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = read_uint(p + i * cs, ct);
    if (out[i] >= a.count) {
      return scene_error(at("accessors", index) + ".sparse.indices",
                         "index " + std::to_string(out[i]) + " is not below the accessor count " +
                             std::to_string(a.count));
    }
  }
  return out;
}

Result<std::vector<float>> read_floats(const tinygltf::Model& model, std::size_t index,
                                       bool force_normalized) {
  const tinygltf::Accessor& a = model.accessors[index];
  const auto nc = static_cast<std::size_t>(type_components(a.type));
  const auto cs = static_cast<std::size_t>(component_size(a.componentType));
  const std::size_t elem = nc * cs;
  const bool normalized = a.normalized || force_normalized;
  std::vector<float> out(a.count * nc, 0.0f);
  if (a.bufferView >= 0) {
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::size_t stride = v.byteStride != 0 ? v.byteStride : elem;
    const unsigned char* base = view_data(model, a.bufferView, a.byteOffset);
    for (std::size_t i = 0; i < a.count; ++i) {
      for (std::size_t c = 0; c < nc; ++c) {
        out[i * nc + c] = read_component(base + i * stride + c * cs, a.componentType, normalized);
      }
    }
  }
  if (a.sparse.isSparse) {
    auto idx = sparse_indices(model, index);
    if (!idx) return idx.error();
    const unsigned char* values = view_data(model, a.sparse.values.bufferView,
                                            static_cast<std::size_t>(a.sparse.values.byteOffset));
    for (std::size_t i = 0; i < idx->size(); ++i) {
      for (std::size_t c = 0; c < nc; ++c) {
        out[(*idx)[i] * nc + c] =
            read_component(values + i * elem + c * cs, a.componentType, normalized);
      }
    }
  }
  return out;
}

std::vector<std::uint32_t> read_uints(const tinygltf::Model& model, std::size_t index,
                                      const std::vector<std::uint32_t>& sparse_idx) {
  const tinygltf::Accessor& a = model.accessors[index];
  const auto cs = static_cast<std::size_t>(component_size(a.componentType));
  std::vector<std::uint32_t> out(a.count, 0u);
  if (a.bufferView >= 0) {
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::size_t stride = v.byteStride != 0 ? v.byteStride : cs;
    const unsigned char* base = view_data(model, a.bufferView, a.byteOffset);
    for (std::size_t i = 0; i < a.count; ++i)
      out[i] = read_uint(base + i * stride, a.componentType);
  }
  if (a.sparse.isSparse) {
    const unsigned char* values = view_data(model, a.sparse.values.bufferView,
                                            static_cast<std::size_t>(a.sparse.values.byteOffset));
    for (std::size_t i = 0; i < sparse_idx.size(); ++i) {
      out[sparse_idx[i]] = read_uint(values + i * cs, a.componentType);
    }
  }
  return out;
}

}  // namespace terrell::scene::detail
