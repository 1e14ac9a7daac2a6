// Terrell scene loader, internal: buffer views and accessors. Every index and byte range is
// validated (checked 64-bit arithmetic) before any data is read; validated accessors are then
// decoded into plain float / uint32 arrays, sparse substitution applied.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "renderer/core/result.h"
#include "renderer/scene/loader.h"
#include "renderer/scene/tinygltf_config.h"

namespace terrell::scene::detail {

// glTF component types (GL enums).
constexpr int kByte = 5120;
constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;

// Bytes per component; 0 for an invalid component type.
int component_size(int component_type);

// Components per element of an accessor type (TINYGLTF_TYPE_*); 0 for an unknown type.
int type_components(int type);

// Each bufferView names an existing buffer, lies inside it and has a legal byteStride.
Status validate_buffer_views(const tinygltf::Model& model);

// Checks one accessor's layout against its bufferView (and its sparse storage).
Status validate_accessor(const tinygltf::Model& model, std::size_t index, const LoadLimits& limits);

// Sparse substitution indices of a (validated) accessor, each checked < count.
Result<std::vector<std::uint32_t>> sparse_indices(const tinygltf::Model& model, std::size_t index);

// Decodes a validated non-matrix accessor to count * components floats (sparse applied).
Result<std::vector<float>> read_floats(const tinygltf::Model& model, std::size_t index,
                                       bool force_normalized = false);

// Decodes a validated SCALAR unsigned accessor (indices) to uint32; `sparse_idx` is its
// sparse_indices (empty when it is not sparse).
std::vector<std::uint32_t> read_uints(const tinygltf::Model& model, std::size_t index,
                                      const std::vector<std::uint32_t>& sparse_idx);

}  // namespace terrell::scene::detail
