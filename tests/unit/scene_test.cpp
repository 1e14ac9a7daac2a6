// Terrell scene loader unit tests: small glTF files generated here (JSON with base64 data:
// buffers), covering decoding, the node hierarchy, materials, lights and cameras, URI safety and
// the limits. The conformance corpus is exercised in scene_corpus_test.cpp.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "renderer/scene/loader.h"
#include "renderer/scene/scene.h"

namespace terrell::scene {
namespace {

using json = nlohmann::json;

constexpr int kByte = 5120;
constexpr int kUnsignedByte = 5121;
constexpr int kShort = 5122;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;

// A 2x2 RGBA8 PNG: red, green / blue, white with alpha 128.
const std::vector<std::uint8_t> kPng2x2 = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x06, 0x00, 0x00, 0x00, 0x72, 0xb6, 0x0d,
    0x24, 0x00, 0x00, 0x00, 0x13, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0xf0,
    0x1f, 0x0c, 0x81, 0x34, 0x08, 0x34, 0x00, 0x00, 0x49, 0x49, 0x09, 0x78, 0x28, 0xa0, 0xdb, 0x77,
    0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

std::string base64(const std::vector<std::uint8_t>& in) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const std::uint32_t v =
        (std::uint32_t{in[i]} << 16) | (std::uint32_t{in[i + 1]} << 8) | in[i + 2];
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63u];
  }
  if (i + 1 == in.size()) {
    const std::uint32_t v = std::uint32_t{in[i]} << 16;
    out += kAlphabet[(v >> 18) & 63u];
    out += kAlphabet[(v >> 12) & 63u];
    out += "==";
  } else if (i + 2 == in.size()) {
    const std::uint32_t v = (std::uint32_t{in[i]} << 16) | (std::uint32_t{in[i + 1]} << 8);
    out += kAlphabet[(v >> 18) & 63u];
    out += kAlphabet[(v >> 12) & 63u];
    out += kAlphabet[(v >> 6) & 63u];
    out += '=';
  }
  return out;
}

std::string data_uri(const std::vector<std::uint8_t>& bytes,
                     const std::string& mime = "application/octet-stream") {
  return "data:" + mime + ";base64," + base64(bytes);
}

std::vector<std::uint8_t> to_bytes(const std::string& s) { return {s.begin(), s.end()}; }

// Builds a glTF document with one buffer (embedded as a data: URI by files()).
struct Gltf {
  json doc = {{"asset", {{"version", "2.0"}}}};
  std::vector<std::uint8_t> bin;

  template <class T>
  int view(const std::vector<T>& values, int stride = 0) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    const std::size_t offset = bin.size();
    const auto* p = reinterpret_cast<const std::uint8_t*>(values.data());
    bin.insert(bin.end(), p, p + values.size() * sizeof(T));
    json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", values.size() * sizeof(T)}};
    if (stride != 0) v["byteStride"] = stride;
    doc["bufferViews"].push_back(v);
    return static_cast<int>(doc["bufferViews"].size()) - 1;
  }

  int accessor(int view_index, int component_type, const char* type, std::size_t count,
               bool normalized = false) {
    json a = {{"componentType", component_type}, {"type", type}, {"count", count}};
    if (view_index >= 0) a["bufferView"] = view_index;
    if (normalized) a["normalized"] = true;
    doc["accessors"].push_back(a);
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

  template <class T>
  int add(const std::vector<T>& values, int component_type, const char* type, std::size_t count,
          bool normalized = false) {
    return accessor(view(values), component_type, type, count, normalized);
  }

  int positions(const std::vector<float>& xyz) { return add(xyz, kFloat, "VEC3", xyz.size() / 3); }

  // A mesh with one primitive; returns the mesh index.
  int mesh(const json& primitive) {
    doc["meshes"].push_back({{"primitives", json::array({primitive})}});
    return static_cast<int>(doc["meshes"].size()) - 1;
  }

  int node(const json& n) {
    doc["nodes"].push_back(n);
    return static_cast<int>(doc["nodes"].size()) - 1;
  }

  void scene(std::initializer_list<int> roots) {
    doc["scenes"] = json::array({{{"nodes", roots}}});
    doc["scene"] = 0;
  }

  FileSet files() {
    json d = doc;
    if (!bin.empty()) {
      d["buffers"] = json::array({{{"byteLength", bin.size()}, {"uri", data_uri(bin)}}});
    }
    return {{"scene.gltf", to_bytes(d.dump())}};
  }
};

const std::vector<float> kTriangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};

// One triangle on one node in scene 0.
Gltf triangle_gltf() {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int mesh = g.mesh({{"attributes", {{"POSITION", pos}}}});
  g.scene({g.node({{"mesh", mesh}})});
  return g;
}

void expect_vec3(const glm::vec3& a, const glm::vec3& b, float eps = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, eps);
  EXPECT_NEAR(a.y, b.y, eps);
  EXPECT_NEAR(a.z, b.z, eps);
}

void expect_mat4(const glm::mat4& a, const glm::mat4& b, float eps = 1e-5f) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(a[c][r], b[c][r], eps) << "column " << c << " row " << r;
  }
}

Result<Scene> load(Gltf& g, const LoadOptions& options = {}) {
  return load_gltf(g.files(), options);
}

// Expects an error of `code` whose message contains each of `needles`.
void expect_error(const Result<Scene>& r, ErrorCode code,
                  std::initializer_list<std::string> needles) {
  ASSERT_FALSE(r.has_value()) << "expected an error";
  EXPECT_EQ(r.error().code, code) << r.error().message;
  for (const std::string& n : needles) {
    EXPECT_NE(r.error().message.find(n), std::string::npos)
        << "'" << n << "' not in: " << r.error().message;
  }
}

// ---------------------------------------------------------------------------------------------
// Geometry
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, Triangle) {
  Gltf g = triangle_gltf();
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const Scene& s = *r;
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.meshes[0].primitives.size(), 1u);
  const Primitive& p = s.meshes[0].primitives[0];
  EXPECT_EQ(p.mode, PrimitiveMode::triangles);
  ASSERT_EQ(p.positions.size(), 3u);
  expect_vec3(p.positions[1], {1, 0, 0});
  EXPECT_TRUE(p.indices.empty());
  EXPECT_EQ(p.material, -1);
  ASSERT_EQ(s.instances.size(), 1u);
  expect_mat4(s.instances[0].world, glm::mat4(1.0f));
  EXPECT_FALSE(s.bounds.empty);
  expect_vec3(s.bounds.min, {0, 0, 0});
  expect_vec3(s.bounds.max, {1, 1, 0});
  EXPECT_EQ(s.stats.nodes, 1u);
  EXPECT_EQ(s.stats.meshes, 1u);
  EXPECT_EQ(s.stats.primitives, 1u);
  EXPECT_EQ(s.stats.vertices, 3u);
  EXPECT_EQ(s.stats.triangles, 1u);
  EXPECT_GT(s.stats.bytes, 0u);
  EXPECT_TRUE(s.lights.empty());
  EXPECT_TRUE(s.cameras.empty());
}

TEST(SceneLoader, IndexedWithEachIndexType) {
  const std::vector<float> quad = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const std::vector<std::uint32_t> expected = {0, 1, 2, 2, 1, 3};
  for (const int type : {kUnsignedByte, kUnsignedShort, kUnsignedInt}) {
    SCOPED_TRACE(type);
    Gltf g;
    const int pos = g.positions(quad);
    int idx = -1;
    if (type == kUnsignedByte) {
      idx = g.add(std::vector<std::uint8_t>{0, 1, 2, 2, 1, 3}, type, "SCALAR", 6);
    } else if (type == kUnsignedShort) {
      idx = g.add(std::vector<std::uint16_t>{0, 1, 2, 2, 1, 3}, type, "SCALAR", 6);
    } else {
      idx = g.add(std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}, type, "SCALAR", 6);
    }
    g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}}}, {"indices", idx}})}})});
    auto r = load(g);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    EXPECT_EQ(r->meshes[0].primitives[0].indices, expected);
    EXPECT_EQ(r->stats.triangles, 2u);
  }
}

TEST(SceneLoader, StripAndFanTriangleCounts) {
  for (const int mode : {0, 1, 2, 3, 4, 5, 6}) {
    SCOPED_TRACE(mode);
    Gltf g;
    const int pos = g.positions({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2, 0, 0, 2, 1, 0});
    g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}}}, {"mode", mode}})}})});
    auto r = load(g);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    EXPECT_EQ(static_cast<int>(r->meshes[0].primitives[0].mode), mode);
    const std::size_t expected = mode == 4 ? 2u : (mode == 5 || mode == 6) ? 4u : 0u;
    EXPECT_EQ(r->stats.triangles, expected);
  }
  Gltf bad;
  const int pos = bad.positions(kTriangle);
  bad.scene({bad.node({{"mesh", bad.mesh({{"attributes", {{"POSITION", pos}}}, {"mode", 7}})}})});
  expect_error(load(bad), ErrorCode::invalid_scene, {"meshes[0].primitives[0].mode"});
}

TEST(SceneLoader, NormalizedTexcoordsAndColours) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int uv0 = g.add(std::vector<std::uint8_t>{0, 255, 51, 102, 255, 0}, kUnsignedByte, "VEC2",
                        3, /*normalized=*/true);
  const int uv1 = g.add(std::vector<std::uint16_t>{0, 65535, 32768, 0, 65535, 65535},
                        kUnsignedShort, "VEC2", 3, true);
  const int col = g.add(std::vector<std::uint8_t>{255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0},
                        kUnsignedByte, "VEC4", 3, true);
  const int nrm =
      g.add(std::vector<std::int8_t>{0, 0, 127, 0, 0, -127, -128, 0, 0}, kByte, "VEC3", 3, true);
  const int tan = g.add(
      std::vector<std::int16_t>{32767, 0, 0, 32767, -32768, 0, 0, -32767, 0, -32767, 0, 32767},
      kShort, "VEC4", 3, true);
  g.scene({g.node({{"mesh", g.mesh({{"attributes",
                                     {{"POSITION", pos},
                                      {"TEXCOORD_0", uv0},
                                      {"TEXCOORD_1", uv1},
                                      {"COLOR_0", col},
                                      {"NORMAL", nrm},
                                      {"TANGENT", tan}}}})}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const Primitive& p = r->meshes[0].primitives[0];
  ASSERT_EQ(p.texcoords0.size(), 3u);
  EXPECT_FLOAT_EQ(p.texcoords0[0].y, 1.0f);
  EXPECT_FLOAT_EQ(p.texcoords0[1].x, 0.2f);
  EXPECT_FLOAT_EQ(p.texcoords0[1].y, 0.4f);
  ASSERT_EQ(p.texcoords1.size(), 3u);
  EXPECT_FLOAT_EQ(p.texcoords1[0].y, 1.0f);
  EXPECT_FLOAT_EQ(p.texcoords1[1].x, 32768.0f / 65535.0f);
  ASSERT_EQ(p.colors0.size(), 3u);
  EXPECT_FLOAT_EQ(p.colors0[0].r, 1.0f);
  EXPECT_FLOAT_EQ(p.colors0[1].a, 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(p.colors0[2].a, 0.0f);
  ASSERT_EQ(p.normals.size(), 3u);
  EXPECT_FLOAT_EQ(p.normals[0].z, 1.0f);
  EXPECT_FLOAT_EQ(p.normals[1].z, -1.0f);
  EXPECT_FLOAT_EQ(p.normals[2].x, -1.0f);  // -128 clamps to -1 (max(c / 127, -1))
  ASSERT_EQ(p.tangents.size(), 3u);
  EXPECT_FLOAT_EQ(p.tangents[0].x, 1.0f);
  EXPECT_FLOAT_EQ(p.tangents[1].x, -1.0f);  // -32768 clamps to -1
  EXPECT_FLOAT_EQ(p.tangents[2].y, -1.0f);
}

TEST(SceneLoader, Vec3ColoursGetAlphaOne) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int col = g.add(std::vector<std::uint16_t>{65535, 0, 0, 0, 65535, 0, 0, 0, 65535},
                        kUnsignedShort, "VEC3", 3, true);
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}, {"COLOR_0", col}}}})}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const Primitive& p = r->meshes[0].primitives[0];
  ASSERT_EQ(p.colors0.size(), 3u);
  EXPECT_FLOAT_EQ(p.colors0[2].b, 1.0f);
  EXPECT_FLOAT_EQ(p.colors0[2].a, 1.0f);
}

TEST(SceneLoader, InterleavedStride) {
  Gltf g;
  // x y z u v per vertex, 20-byte stride.
  const std::vector<float> data = {0, 0, 0, 0.1f, 0.2f, 1, 0, 0, 0.3f, 0.4f, 0, 1, 0, 0.5f, 0.6f};
  const int v = g.view(data, 20);
  const int pos = g.accessor(v, kFloat, "VEC3", 3);
  g.doc["accessors"].push_back({{"bufferView", v},
                                {"byteOffset", 12},
                                {"componentType", kFloat},
                                {"type", "VEC2"},
                                {"count", 3}});
  const int uv = 1;
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}, {"TEXCOORD_0", uv}}}})}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const Primitive& p = r->meshes[0].primitives[0];
  expect_vec3(p.positions[2], {0, 1, 0});
  EXPECT_FLOAT_EQ(p.texcoords0[2].x, 0.5f);
  EXPECT_FLOAT_EQ(p.texcoords0[2].y, 0.6f);
}

TEST(SceneLoader, SparseAccessor) {
  Gltf g;
  const int base = g.view(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});
  const int sidx = g.view(std::vector<std::uint16_t>{1, 3});
  const int sval = g.view(std::vector<float>{5, 5, 5, 7, 7, 7});
  g.doc["accessors"].push_back(
      {{"bufferView", base},
       {"componentType", kFloat},
       {"type", "VEC3"},
       {"count", 4},
       {"sparse",
        {{"count", 2},
         {"indices", {{"bufferView", sidx}, {"componentType", kUnsignedShort}}},
         {"values", {{"bufferView", sval}}}}}});
  // A sparse accessor without a bufferView: zeros plus the substitutions.
  g.doc["accessors"].push_back(
      {{"componentType", kFloat},
       {"type", "VEC3"},
       {"count", 4},
       {"sparse",
        {{"count", 2},
         {"indices", {{"bufferView", sidx}, {"componentType", kUnsignedShort}}},
         {"values", {{"bufferView", sval}}}}}});
  const int m0 = g.mesh({{"attributes", {{"POSITION", 0}}}});
  const int m1 = g.mesh({{"attributes", {{"POSITION", 1}}}});
  g.scene({g.node({{"mesh", m0}}), g.node({{"mesh", m1}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const auto& a = r->meshes[0].primitives[0].positions;
  expect_vec3(a[0], {0, 0, 0});
  expect_vec3(a[1], {5, 5, 5});
  expect_vec3(a[2], {0, 1, 0});
  expect_vec3(a[3], {7, 7, 7});
  const auto& b = r->meshes[1].primitives[0].positions;
  expect_vec3(b[0], {0, 0, 0});
  expect_vec3(b[1], {5, 5, 5});
  expect_vec3(b[2], {0, 0, 0});
  expect_vec3(b[3], {7, 7, 7});
}

TEST(SceneLoader, SparseIndexOutOfRange) {
  Gltf g;
  const int base = g.view(std::vector<float>(9, 0.0f));
  const int sidx = g.view(std::vector<std::uint16_t>{7, 0});
  const int sval = g.view(std::vector<float>{5, 5, 5});
  g.doc["accessors"].push_back(
      {{"bufferView", base},
       {"componentType", kFloat},
       {"type", "VEC3"},
       {"count", 3},
       {"sparse",
        {{"count", 1},
         {"indices", {{"bufferView", sidx}, {"componentType", kUnsignedShort}}},
         {"values", {{"bufferView", sval}}}}}});
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", 0}}}})}})});
  auto r = load(g);
  expect_error(r, ErrorCode::invalid_scene, {"accessors[0].sparse.indices"});
}

TEST(SceneLoader, AccessorWithoutBufferViewIsZeros) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int nrm = g.accessor(-1, kFloat, "VEC3", 3);
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}}}})}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  expect_vec3(r->meshes[0].primitives[0].normals[2], {0, 0, 0});
}

TEST(SceneLoader, PrimitiveWithoutPositionIsSkipped) {
  Gltf g;
  const int nrm = g.add(std::vector<float>(9, 0.0f), kFloat, "VEC3", 3);
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"NORMAL", nrm}}}})}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_TRUE(r->meshes[0].primitives.empty());
  EXPECT_TRUE(r->instances.empty());
  EXPECT_EQ(r->stats.triangles, 0u);
  ASSERT_FALSE(r->warnings.empty());
  EXPECT_NE(r->warnings[0].find("POSITION"), std::string::npos);
}

TEST(SceneLoader, AttributeCountMismatch) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int nrm = g.add(std::vector<float>(6, 0.0f), kFloat, "VEC3", 2);
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}}}})}})});
  expect_error(load(g), ErrorCode::invalid_scene, {"meshes[0].primitives[0].attributes.NORMAL"});
}

// ---------------------------------------------------------------------------------------------
// Node hierarchy
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, TrsHierarchyWorldMatrices) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int mesh = g.mesh({{"attributes", {{"POSITION", pos}}}});
  const float s45 = std::sqrt(0.5f);
  const int child = g.node({{"mesh", mesh},
                            {"translation", {1, 0, 0}},
                            {"rotation", {0, 0, s45, s45}}});  // 90 degrees about +Z
  const int parent =
      g.node({{"translation", {1, 2, 3}}, {"scale", {2, 2, 2}}, {"children", {child}}});
  g.scene({parent});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->instances.size(), 1u);
  EXPECT_EQ(r->instances[0].node, child);
  glm::mat4 expected = glm::translate(glm::mat4(1.0f), glm::vec3(1, 2, 3));
  expected = glm::scale(expected, glm::vec3(2.0f));
  expected = glm::translate(expected, glm::vec3(1, 0, 0));
  expected = glm::rotate(expected, glm::radians(90.0f), glm::vec3(0, 0, 1));
  expect_mat4(r->instances[0].world, expected);
  // Vertices (0,0,0), (1,0,0), (0,1,0) -> rotate: (0,0,0), (0,1,0), (-1,0,0); +x 1; *2; +(1,2,3).
  expect_vec3(r->bounds.min, {1, 2, 3});
  expect_vec3(r->bounds.max, {3, 4, 3});
  expect_vec3(r->bounds.center(), {2, 3, 3});
}

TEST(SceneLoader, MatrixNode) {
  Gltf g;
  const int mesh = g.mesh({{"attributes", {{"POSITION", g.positions(kTriangle)}}}});
  // Column-major: scale 3, translation (5, 0, -1).
  g.scene(
      {g.node({{"mesh", mesh}, {"matrix", {3, 0, 0, 0, 0, 3, 0, 0, 0, 0, 3, 0, 5, 0, -1, 1}}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  glm::mat4 expected = glm::translate(glm::mat4(1.0f), glm::vec3(5, 0, -1));
  expected = glm::scale(expected, glm::vec3(3.0f));
  expect_mat4(r->instances[0].world, expected);
  expect_vec3(r->bounds.min, {5, 0, -1});
  expect_vec3(r->bounds.max, {8, 3, -1});
}

TEST(SceneLoader, SharedMeshTwoInstances) {
  Gltf g;
  const int mesh = g.mesh({{"attributes", {{"POSITION", g.positions(kTriangle)}}}});
  g.scene({g.node({{"mesh", mesh}}), g.node({{"mesh", mesh}, {"translation", {10, 0, 0}}})});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->instances.size(), 2u);
  EXPECT_EQ(r->stats.triangles, 2u);
  EXPECT_EQ(r->stats.vertices, 3u);
  expect_vec3(r->bounds.max, {11, 1, 0});
}

TEST(SceneLoader, CycleIsAnError) {
  Gltf g = triangle_gltf();  // node 0 has the mesh
  g.node({{"children", {2}}});
  g.node({{"children", {1}}});
  expect_error(load(g), ErrorCode::invalid_scene, {"cycle"});

  Gltf self = triangle_gltf();
  self.doc["nodes"][0]["children"] = {0};
  expect_error(load(self), ErrorCode::invalid_scene, {"nodes[0].children[0]", "cycle"});
}

TEST(SceneLoader, TwoParentsIsAnError) {
  Gltf g = triangle_gltf();
  g.node({{"children", {0}}});
  g.node({{"children", {0}}});
  g.scene({1, 2});
  expect_error(load(g), ErrorCode::invalid_scene, {"nodes[2].children[0]", "two parents"});
}

TEST(SceneLoader, NoScenesUsesAllRoots) {
  Gltf g = triangle_gltf();
  g.doc.erase("scenes");
  g.doc.erase("scene");
  g.node({{"mesh", 0}, {"translation", {0, 0, 4}}});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->instances.size(), 2u);
}

TEST(SceneLoader, SceneSelection) {
  Gltf g = triangle_gltf();
  g.node({{"mesh", 0}, {"translation", {0, 0, 4}}});
  g.doc["scenes"].push_back({{"nodes", {1}}, {"name", "second"}});
  g.doc["scene"] = 1;
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->name, "second");
  ASSERT_EQ(r->instances.size(), 1u);
  EXPECT_EQ(r->instances[0].node, 1);
  LoadOptions options;
  options.scene = 0;
  r = load(g, options);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->instances[0].node, 0);
  options.scene = 5;
  expect_error(load(g, options), ErrorCode::not_found, {"scene 5"});
}

// ---------------------------------------------------------------------------------------------
// Malformed input: every index and length is checked, errors name the glTF path
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, OutOfRangeIndicesNameTheField) {
  {
    Gltf g = triangle_gltf();
    g.doc["meshes"][0]["primitives"][0]["indices"] = 9;
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"accessor 9 does not exist"});
    EXPECT_EQ(r.error().field, "meshes[0].primitives[0].indices");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["mesh"] = 3;
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"mesh 3"});
    EXPECT_EQ(r.error().field, "nodes[0].mesh");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 4;
    auto r = load(g);
    EXPECT_EQ(r.error().field, "meshes[0].primitives[0].attributes.POSITION");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["accessors"][0]["bufferView"] = 2;
    auto r = load(g);
    EXPECT_EQ(r.error().field, "accessors[0].bufferView");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["bufferViews"][0]["buffer"] = 1;
    auto r = load(g);
    EXPECT_EQ(r.error().field, "bufferViews[0].buffer");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["meshes"][0]["primitives"][0]["material"] = 0;
    auto r = load(g);
    EXPECT_EQ(r.error().field, "meshes[0].primitives[0].material");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["scenes"][0]["nodes"] = {0, 4};
    auto r = load(g);
    EXPECT_EQ(r.error().field, "scenes[0].nodes[1]");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["camera"] = 0;
    auto r = load(g);
    EXPECT_EQ(r.error().field, "nodes[0].camera");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 2}}}}}}};
    auto r = load(g);
    EXPECT_EQ(r.error().field, "materials[0].pbrMetallicRoughness.baseColorTexture.index");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["textures"] = {{{"source", 0}}};
    auto r = load(g);
    EXPECT_EQ(r.error().field, "textures[0].source");
  }
  {
    // An index that only fits after truncation to int (4294967296 -> 0).
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["mesh"] = 4294967296ull;
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"out of range"});
    EXPECT_EQ(r.error().field, "nodes[0].mesh");
  }
}

TEST(SceneLoader, ByteRangesAreChecked) {
  {
    Gltf g = triangle_gltf();  // the buffer holds 36 bytes
    g.doc["bufferViews"][0]["byteLength"] = 40;
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"exceeds buffer 0"});
    EXPECT_EQ(r.error().field, "bufferViews[0].byteLength");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["bufferViews"][0]["byteLength"] = 1e300;
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"bufferViews[0].byteLength"});
  }
  {
    Gltf g = triangle_gltf();
    g.doc["bufferViews"][0]["byteOffset"] = 18446744073709551615ull;  // would wrap around
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"bufferViews[0].byteOffset"});
  }
  {
    Gltf g = triangle_gltf();
    g.doc["accessors"][0]["count"] = 4;
    auto r = load(g);
    expect_error(r, ErrorCode::invalid_scene, {"exceed bufferView 0"});
    EXPECT_EQ(r.error().field, "accessors[0]");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["accessors"][0]["byteOffset"] = 4;
    EXPECT_FALSE(load(g).has_value());
  }
  {
    Gltf g = triangle_gltf();
    g.doc["accessors"][0]["count"] = 9007199254740991ull;  // 2^53 - 1: the product overflows
    EXPECT_FALSE(load(g).has_value());
  }
  {
    Gltf g = triangle_gltf();
    g.doc["bufferViews"][0]["byteStride"] = 6;
    expect_error(load(g), ErrorCode::invalid_scene, {"bufferViews[0].byteStride"});
  }
  {
    Gltf g = triangle_gltf();
    g.doc["bufferViews"][0]["byteStride"] = 8;  // smaller than a VEC3 of floats
    expect_error(load(g), ErrorCode::invalid_scene, {"byteStride 8"});
  }
  {
    Gltf g = triangle_gltf();
    g.doc["accessors"][0]["componentType"] = 5130;  // DOUBLE is not glTF
    expect_error(load(g), ErrorCode::invalid_scene, {"accessors[0].componentType"});
  }
  {
    Gltf g = triangle_gltf();
    g.doc["buffers"] = {{{"byteLength", 36}, {"uri", "data:application/octet-stream;base64,AAAA"}}};
    g.bin.clear();
    EXPECT_FALSE(load(g).has_value());
  }
}

TEST(SceneLoader, IndexBeyondVertexCount) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int idx = g.add(std::vector<std::uint16_t>{0, 1, 3}, kUnsignedShort, "SCALAR", 3);
  g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}}}, {"indices", idx}})}})});
  auto r = load(g);
  expect_error(r, ErrorCode::invalid_scene, {"index 3", "vertex count 3"});
  EXPECT_EQ(r.error().field, "meshes[0].primitives[0].indices");
}

TEST(SceneLoader, PrimitiveRestartIsAnError) {
  for (const int type : {kUnsignedByte, kUnsignedShort, kUnsignedInt}) {
    SCOPED_TRACE(type);
    Gltf g;
    const int pos = g.positions(kTriangle);
    int idx = -1;
    if (type == kUnsignedByte) {
      idx = g.add(std::vector<std::uint8_t>{0, 1, 255}, type, "SCALAR", 3);
    } else if (type == kUnsignedShort) {
      idx = g.add(std::vector<std::uint16_t>{0, 65535, 2}, type, "SCALAR", 3);
    } else {
      idx = g.add(std::vector<std::uint32_t>{4294967295u, 1, 2}, type, "SCALAR", 3);
    }
    g.scene({g.node({{"mesh", g.mesh({{"attributes", {{"POSITION", pos}}}, {"indices", idx}})}})});
    expect_error(load(g), ErrorCode::invalid_scene, {"primitive restart"});
  }
}

TEST(SceneLoader, NotJson) {
  FileSet files = {{"a.gltf", to_bytes("{ not json")}};
  expect_error(load_gltf(files), ErrorCode::invalid_scene, {"JSON"});
  FileSet no_asset = {{"a.gltf", to_bytes("{}")}};
  EXPECT_FALSE(load_gltf(no_asset).has_value());
}

// ---------------------------------------------------------------------------------------------
// Extensions, materials, textures
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, UnsupportedRequiredExtension) {
  Gltf g = triangle_gltf();
  g.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  g.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  auto r = load(g);
  expect_error(r, ErrorCode::unsupported, {"KHR_draco_mesh_compression"});
  EXPECT_EQ(r.error().field, "extensionsRequired[0]");
}

TEST(SceneLoader, SupportedRequiredAndUnknownUsedExtensions) {
  Gltf g = triangle_gltf();
  g.doc["extensionsUsed"] = {"KHR_materials_unlit", "EXT_fancy_thing"};
  g.doc["extensionsRequired"] = {"KHR_materials_unlit"};
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  bool warned = false;
  for (const auto& w : r->warnings) warned |= w.find("EXT_fancy_thing") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(SceneLoader, MaterialsAndTextureTransform) {
  Gltf g = triangle_gltf();
  g.doc["meshes"][0]["primitives"][0]["material"] = 0;
  g.doc["images"] = {{{"uri", data_uri(kPng2x2, "image/png")}, {"name", "checker"}}};
  g.doc["samplers"] = {{{"magFilter", 9728}, {"wrapS", 33071}}};
  g.doc["textures"] = {{{"source", 0}, {"sampler", 0}}, {{"source", 0}}};
  g.doc["materials"] = {{{"name", "mat"},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor", {0.5, 0.25, 1.0, 0.75}},
                           {"metallicFactor", 0.1},
                           {"roughnessFactor", 0.2},
                           {"baseColorTexture",
                            {{"index", 0},
                             {"extensions",
                              {{"KHR_texture_transform",
                                {{"offset", {0.5, -0.25}},
                                 {"rotation", 1.5},
                                 {"scale", {2, 3}},
                                 {"texCoord", 1}}}}}}},
                           {"metallicRoughnessTexture", {{"index", 1}}}}},
                         {"normalTexture", {{"index", 1}, {"scale", 0.7}}},
                         {"occlusionTexture", {{"index", 1}, {"strength", 0.3}}},
                         {"emissiveTexture", {{"index", 0}, {"texCoord", 1}}},
                         {"emissiveFactor", {1, 0.5, 0}},
                         {"alphaMode", "MASK"},
                         {"alphaCutoff", 0.4},
                         {"doubleSided", true},
                         {"extensions",
                          {{"KHR_materials_unlit", json::object()},
                           {"KHR_materials_emissive_strength", {{"emissiveStrength", 5.0}}}}}}};
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->images.size(), 1u);
  const Image& img = r->images[0];
  EXPECT_EQ(img.name, "checker");
  ASSERT_EQ(img.width, 2);
  ASSERT_EQ(img.height, 2);
  ASSERT_EQ(img.rgba8.size(), 16u);
  EXPECT_EQ(img.rgba8[0], 255);   // row 0: red
  EXPECT_EQ(img.rgba8[5], 255);   // green
  EXPECT_EQ(img.rgba8[10], 255);  // row 1: blue
  EXPECT_EQ(img.rgba8[15], 128);  // white, alpha 128
  ASSERT_EQ(r->samplers.size(), 1u);
  EXPECT_EQ(r->samplers[0].mag_filter, 9728);
  EXPECT_EQ(r->samplers[0].min_filter, 0x2703);  // default
  EXPECT_EQ(r->samplers[0].wrap_s, 33071);
  EXPECT_EQ(r->samplers[0].wrap_t, 10497);
  ASSERT_EQ(r->textures.size(), 2u);
  EXPECT_EQ(r->textures[0].image, 0);
  EXPECT_EQ(r->textures[0].sampler, 0);
  EXPECT_EQ(r->textures[1].sampler, -1);
  ASSERT_EQ(r->materials.size(), 1u);
  const Material& m = r->materials[0];
  EXPECT_EQ(m.name, "mat");
  EXPECT_FLOAT_EQ(m.base_color_factor.g, 0.25f);
  EXPECT_FLOAT_EQ(m.base_color_factor.a, 0.75f);
  EXPECT_FLOAT_EQ(m.metallic_factor, 0.1f);
  EXPECT_FLOAT_EQ(m.roughness_factor, 0.2f);
  EXPECT_EQ(m.base_color_texture.texture, 0);
  EXPECT_EQ(m.base_color_texture.texcoord, 1);  // texCoord override from the transform
  EXPECT_FLOAT_EQ(m.base_color_texture.transform.offset.x, 0.5f);
  EXPECT_FLOAT_EQ(m.base_color_texture.transform.offset.y, -0.25f);
  EXPECT_FLOAT_EQ(m.base_color_texture.transform.rotation, 1.5f);
  EXPECT_FLOAT_EQ(m.base_color_texture.transform.scale.y, 3.0f);
  EXPECT_EQ(m.metallic_roughness_texture.texture, 1);
  EXPECT_FLOAT_EQ(m.metallic_roughness_texture.transform.scale.x, 1.0f);
  EXPECT_EQ(m.normal_texture.texture, 1);
  EXPECT_FLOAT_EQ(m.normal_scale, 0.7f);
  EXPECT_FLOAT_EQ(m.occlusion_strength, 0.3f);
  EXPECT_EQ(m.emissive_texture.texcoord, 1);
  EXPECT_FLOAT_EQ(m.emissive_factor.g, 0.5f);
  EXPECT_FLOAT_EQ(m.emissive_strength, 5.0f);
  EXPECT_EQ(m.alpha_mode, AlphaMode::mask);
  EXPECT_FLOAT_EQ(m.alpha_cutoff, 0.4f);
  EXPECT_TRUE(m.double_sided);
  EXPECT_TRUE(m.unlit);
  EXPECT_EQ(r->stats.materials, 1u);
  EXPECT_EQ(r->stats.textures, 2u);
}

TEST(SceneLoader, DefaultMaterialValues) {
  Gltf g = triangle_gltf();
  g.doc["materials"] = json::array({json::object()});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const Material& m = r->materials[0];
  EXPECT_FLOAT_EQ(m.base_color_factor.r, 1.0f);
  EXPECT_FLOAT_EQ(m.metallic_factor, 1.0f);
  EXPECT_FLOAT_EQ(m.emissive_strength, 1.0f);
  EXPECT_EQ(m.alpha_mode, AlphaMode::opaque);
  EXPECT_FALSE(m.unlit);
  EXPECT_FALSE(m.base_color_texture.valid());
}

// A PNG signature plus an IHDR chunk that declares the given size (no pixel data, CRC zero).
std::vector<std::uint8_t> png_header(std::uint32_t width, std::uint32_t height) {
  std::vector<std::uint8_t> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n',
                                 0,    0,   0,   13,  'I',  'H',  'D',  'R'};
  for (const std::uint32_t v : {width, height}) {
    for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
  }
  for (const std::uint8_t v : {8, 6, 0, 0, 0, 0, 0, 0, 0}) b.push_back(v);
  return b;
}

TEST(SceneLoader, HugeTextureRejectedBeforeDecoding) {
  Gltf g = triangle_gltf();
  g.doc["images"] = {{{"uri", "huge.png"}}};
  g.doc["textures"] = {{{"source", 0}}};
  FileSet files = g.files();
  files["huge.png"] = png_header(60000, 60000);  // 13.4 GiB of RGBA8 if it were decoded
  auto r = load_gltf(files);
  expect_error(r, ErrorCode::limit_exceeded, {"60000x60000", "max_texture_dimension"});
  EXPECT_EQ(r.error().field, "images[0]");
}

TEST(SceneLoader, DecodedTextureBudget) {
  Gltf g = triangle_gltf();
  g.doc["images"] = {{{"uri", data_uri(kPng2x2, "image/png")}},
                     {{"uri", data_uri(kPng2x2, "image/png")}}};
  LoadOptions options;
  options.limits.max_decoded_texture_bytes = 20;  // one 2x2 RGBA8 image is 16 bytes
  auto r = load(g, options);
  expect_error(r, ErrorCode::limit_exceeded, {"max_decoded_texture_bytes"});
  EXPECT_EQ(r.error().field, "images[1]");
  options.limits.max_decoded_texture_bytes = 32;
  EXPECT_TRUE(load(g, options).has_value());
  options.limits.max_texture_dimension = 1;
  expect_error(load(g, options), ErrorCode::limit_exceeded, {"2x2"});
}

// The loader asks before decoding each image, with what decoding holds: two RGBA8 copies and
// a byte per pixel (computed here from the 2x2 header: 2*16 + 4 = 36 bytes an image); a
// refusal fails the load with the refusal's code, naming the image, before anything is kept.
TEST(SceneLoader, DecodingReservesFirstAndStopsWhenRefused) {
  Gltf g = triangle_gltf();
  g.doc["images"] = {{{"uri", data_uri(kPng2x2, "image/png")}},
                     {{"uri", data_uri(kPng2x2, "image/png")}}};
  LoadOptions options;
  std::vector<std::uint64_t> asked;
  options.reserve_decoded = [&](std::uint64_t bytes) -> Status {
    asked.push_back(bytes);
    if (asked.size() == 2) return make_error(ErrorCode::overloaded, "no room now");
    return {};
  };
  auto r = load(g, options);
  expect_error(r, ErrorCode::overloaded, {"no room now"});
  EXPECT_EQ(r.error().field, "images[1]");
  EXPECT_EQ(asked, (std::vector<std::uint64_t>{2 * 16 + 4, 2 * 16 + 4}));
  options.reserve_decoded = [&](std::uint64_t) -> Status { return {}; };
  EXPECT_TRUE(load(g, options).has_value());
}

// A load whose stop token has fired ends with deadline_exceeded (before decoding images too).
TEST(SceneLoader, StopTokenEndsTheLoad) {
  Gltf g = triangle_gltf();
  g.doc["images"] = {{{"uri", data_uri(kPng2x2, "image/png")}}};
  LoadOptions options;
  std::atomic<bool> cancelled{true};
  options.stop.flag = &cancelled;
  auto r = load(g, options);
  expect_error(r, ErrorCode::deadline_exceeded, {"deadline"});
  EXPECT_EQ(r.error().field, "images[0]");
  g.doc.erase("images");
  expect_error(load(g, options), ErrorCode::deadline_exceeded, {"deadline"});
  cancelled = false;
  EXPECT_TRUE(load(g, options).has_value());
}

TEST(SceneLoader, UndecodableImageIsAWarning) {
  Gltf g = triangle_gltf();
  g.doc["images"] = {{{"uri", "bad.png"}}};
  g.doc["textures"] = {{{"source", 0}}};
  FileSet files = g.files();
  files["bad.png"] = to_bytes("this is not an image");
  auto r = load_gltf(files);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->textures[0].image, -1);
  EXPECT_FALSE(r->warnings.empty());
}

// ---------------------------------------------------------------------------------------------
// Lights and cameras
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, LightsAndCameraWorldPose) {
  Gltf g = triangle_gltf();
  const float s45 = std::sqrt(0.5f);
  g.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  g.doc["extensions"] = {{"KHR_lights_punctual",
                          {{"lights",
                            {{{"type", "spot"},
                              {"color", {1, 0.5, 0.25}},
                              {"intensity", 40},
                              {"range", 9},
                              {"spot", {{"innerConeAngle", 0.1}, {"outerConeAngle", 0.5}}}},
                             {{"type", "directional"}}}}}}};
  g.doc["cameras"] = {
      {{"type", "perspective"},
       {"name", "persp"},
       {"perspective", {{"yfov", 0.9}, {"znear", 0.05}, {"zfar", 50}, {"aspectRatio", 1.5}}}},
      {{"type", "orthographic"},
       {"orthographic", {{"xmag", 2}, {"ymag", 3}, {"znear", 0.1}, {"zfar", 10}}}}};
  // Parent: translate (0, 0, 5), scale 2; child: 90 degrees about +Y, translate (1, 0, 0).
  const int child = g.node({{"rotation", {0, s45, 0, s45}},
                            {"translation", {1, 0, 0}},
                            {"camera", 0},
                            {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  const int parent =
      g.node({{"translation", {0, 0, 5}}, {"scale", {2, 2, 2}}, {"children", {child}}});
  const int sun =
      g.node({{"camera", 1}, {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}});
  g.scene({0, parent, sun});
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;

  ASSERT_EQ(r->lights.size(), 2u);
  const Light& spot = r->lights[0];
  EXPECT_EQ(spot.type, Light::Type::spot);
  expect_vec3(spot.color, {1, 0.5f, 0.25f});
  EXPECT_FLOAT_EQ(spot.intensity, 40.0f);
  EXPECT_FLOAT_EQ(spot.range, 9.0f);
  EXPECT_FLOAT_EQ(spot.inner_cone_angle, 0.1f);
  EXPECT_FLOAT_EQ(spot.outer_cone_angle, 0.5f);
  expect_vec3(spot.position, {2, 0, 5});
  expect_vec3(spot.direction, {-1, 0, 0});  // -Z rotated 90 degrees about +Y
  const Light& dir = r->lights[1];
  EXPECT_EQ(dir.type, Light::Type::directional);
  expect_vec3(dir.direction, {0, 0, -1});
  EXPECT_FLOAT_EQ(dir.outer_cone_angle, 0.7853982f);

  ASSERT_EQ(r->cameras.size(), 2u);
  const Camera& c = r->cameras[0];
  EXPECT_EQ(c.name, "persp");
  EXPECT_TRUE(c.perspective);
  EXPECT_FLOAT_EQ(c.yfov, 0.9f);
  EXPECT_FLOAT_EQ(c.znear, 0.05f);
  EXPECT_FLOAT_EQ(c.zfar, 50.0f);
  EXPECT_FLOAT_EQ(c.aspect_ratio, 1.5f);
  EXPECT_EQ(c.node, child);
  expect_vec3(c.position, {2, 0, 5});
  // Scale stripped: the orientation is the pure 90-degree rotation about +Y.
  EXPECT_NEAR(std::abs(c.orientation.y), s45, 1e-5f);
  EXPECT_NEAR(std::abs(c.orientation.w), s45, 1e-5f);
  EXPECT_NEAR(c.orientation.x, 0.0f, 1e-5f);
  EXPECT_NEAR(c.orientation.z, 0.0f, 1e-5f);
  EXPECT_GT(c.orientation.y * c.orientation.w, 0.0f);
  const Camera& o = r->cameras[1];
  EXPECT_FALSE(o.perspective);
  EXPECT_FLOAT_EQ(o.xmag, 2.0f);
  EXPECT_FLOAT_EQ(o.ymag, 3.0f);
  expect_vec3(o.position, {0, 0, 0});
  EXPECT_NEAR(o.orientation.w, 1.0f, 1e-6f);
}

TEST(SceneLoader, LightIndexOutOfRange) {
  Gltf g = triangle_gltf();
  g.doc["nodes"][0]["extensions"] = {{"KHR_lights_punctual", {{"light", 0}}}};
  auto r = load(g);
  expect_error(r, ErrorCode::invalid_scene, {"light"});
  EXPECT_EQ(r.error().field, "nodes[0].extensions.KHR_lights_punctual.light");
}

// ---------------------------------------------------------------------------------------------
// Camera and transform numbers
// ---------------------------------------------------------------------------------------------

// nlohmann cannot hold 1e309 (it dumps infinity as null), so the test writes a marker number and
// swaps the raw text in: the loader then reads 1e309, which overflows a double.
constexpr double kMarker = 123456.75;

Result<Scene> load_replacing_marker(Gltf& g, const std::string& text) {
  FileSet files = g.files();
  auto& bytes = files.begin()->second;
  std::string json_text(bytes.begin(), bytes.end());
  const std::size_t pos = json_text.find("123456.75");
  EXPECT_NE(pos, std::string::npos) << json_text;
  if (pos != std::string::npos) json_text.replace(pos, 9, text);
  bytes = to_bytes(json_text);
  return load_gltf(files);
}

// The triangle scene with one camera on its node.
Gltf camera_gltf(const json& camera) {
  Gltf g = triangle_gltf();
  g.doc["cameras"] = json::array({camera});
  g.doc["nodes"][0]["camera"] = 0;
  return g;
}

json perspective(const json& values) {
  json p = {{"yfov", 0.8}, {"znear", 0.1}};
  for (const auto& [k, v] : values.items()) p[k] = v;
  return {{"type", "perspective"}, {"perspective", p}};
}

json orthographic(const json& values) {
  json o = {{"xmag", 1}, {"ymag", 1}, {"znear", 0}, {"zfar", 10}};
  for (const auto& [k, v] : values.items()) o[k] = v;
  return {{"type", "orthographic"}, {"orthographic", o}};
}

void expect_refused(const Result<Scene>& r, const std::string& field) {
  expect_error(r, ErrorCode::invalid_scene, {field});
  if (!r) {
    EXPECT_EQ(r.error().field, field) << r.error().message;
  }
}

TEST(SceneLoader, PerspectiveCameraNumbersAreChecked) {
  const std::string base = "cameras[0].perspective.";
  const struct {
    json values;
    const char* field;
  } cases[] = {
      {{{"yfov", 10}}, "yfov"},
      {{{"yfov", 1e30}}, "yfov"},
      {{{"yfov", 0}}, "yfov"},
      {{{"yfov", -1}}, "yfov"},
      {{{"yfov", 3.1415927}}, "yfov"},  // just over pi
      {{{"yfov", 1e-60}}, "yfov"},      // 0 as a float
      {{{"znear", 0}}, "znear"},
      {{{"znear", -0.5}}, "znear"},
      {{{"zfar", 0.05}}, "zfar"},  // below znear = 0.1
      {{{"zfar", 0.1}}, "zfar"},   // equal to znear
      {{{"zfar", 0}}, "zfar"},     // explicit 0 is not "infinite"
      {{{"zfar", 1e39}}, "zfar"},  // beyond float
      {{{"aspectRatio", 0}}, "aspectRatio"},
      {{{"aspectRatio", -1.5}}, "aspectRatio"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.values.dump());
    Gltf g = camera_gltf(perspective(c.values));
    expect_refused(load(g), base + c.field);
  }
  // An unused camera is checked too: the file itself is invalid.
  Gltf unused = triangle_gltf();
  unused.doc["cameras"] = json::array({perspective({{"yfov", 10}})});
  expect_refused(load(unused), base + "yfov");
}

TEST(SceneLoader, CameraNumbersThatOverflowADouble) {
  Gltf yfov = camera_gltf(perspective({{"yfov", kMarker}}));
  const auto r = load_replacing_marker(yfov, "1e309");
  expect_refused(r, "cameras[0].perspective.yfov");
  expect_error(r, ErrorCode::invalid_scene, {"1e309", "overflows a double"});
  Gltf xmag = camera_gltf(orthographic({{"xmag", kMarker}}));
  expect_refused(load_replacing_marker(xmag, "-1e309"), "cameras[0].orthographic.xmag");
  // Finite doubles beyond float: refused after parsing, by the camera checks.
  Gltf big = camera_gltf(perspective({{"znear", 1e300}}));
  expect_error(load(big), ErrorCode::invalid_scene, {"32-bit float range"});
  // Found inside nested arrays too.
  Gltf nested = triangle_gltf();
  nested.doc["extras"] = {{"a", {1, {2, 3}, {{{"b", {4, kMarker}}}}}}};
  expect_refused(load_replacing_marker(nested, "1e999"), "extras.a[2][0].b[1]");
  // Other JSON syntax errors still name the file.
  Gltf bad = camera_gltf(perspective({{"yfov", kMarker}}));
  const auto b = load_replacing_marker(bad, "1e");
  expect_error(b, ErrorCode::invalid_scene, {"JSON parse error"});
  if (!b) {
    EXPECT_EQ(b.error().field, "scene.gltf");
  }
}

TEST(SceneLoader, OrthographicCameraNumbersAreChecked) {
  const std::string base = "cameras[0].orthographic.";
  const struct {
    json values;
    const char* field;
  } cases[] = {
      {{{"xmag", 0}}, "xmag"},    {{{"ymag", 0}}, "ymag"},
      {{{"xmag", 1e40}}, "xmag"},                           // beyond float
      {{{"znear", -1}}, "znear"}, {{{"zfar", 0}}, "zfar"},  // equal to znear = 0
      {{{"zfar", -3}}, "zfar"},   {{{"znear", 5}, {"zfar", 5}}, "zfar"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.values.dump());
    Gltf g = camera_gltf(orthographic(c.values));
    expect_refused(load(g), base + c.field);
  }
}

TEST(SceneLoader, ValidCamerasLoadWithTheirValues) {
  Gltf g = camera_gltf(
      perspective({{"yfov", 1.2}, {"znear", 0.25}, {"zfar", 300}, {"aspectRatio", 1.75}}));
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_EQ(r->cameras.size(), 1u);
  EXPECT_FLOAT_EQ(r->cameras[0].yfov, 1.2f);
  EXPECT_FLOAT_EQ(r->cameras[0].znear, 0.25f);
  EXPECT_FLOAT_EQ(r->cameras[0].zfar, 300.0f);
  EXPECT_FLOAT_EQ(r->cameras[0].aspect_ratio, 1.75f);
  EXPECT_TRUE(r->warnings.empty());

  // Absent zfar and aspectRatio: infinite far plane, the image's aspect (both 0).
  Gltf bare = camera_gltf(perspective({}));
  auto b = load(bare);
  ASSERT_TRUE(b.has_value()) << b.error().message;
  EXPECT_FLOAT_EQ(b->cameras[0].yfov, 0.8f);
  EXPECT_EQ(b->cameras[0].zfar, 0.0f);
  EXPECT_EQ(b->cameras[0].aspect_ratio, 0.0f);

  // Negative magnifications are allowed (glTF: SHOULD NOT, not MUST NOT); znear 0 too.
  Gltf ortho = camera_gltf(orthographic({{"xmag", -2}, {"ymag", 3}}));
  auto o = load(ortho);
  ASSERT_TRUE(o.has_value()) << o.error().message;
  EXPECT_FLOAT_EQ(o->cameras[0].xmag, -2.0f);
  EXPECT_FLOAT_EQ(o->cameras[0].ymag, 3.0f);
  EXPECT_EQ(o->cameras[0].znear, 0.0f);
  EXPECT_FLOAT_EQ(o->cameras[0].zfar, 10.0f);
}

TEST(SceneLoader, CameraWiderThan179DegreesIsNarrowedWithAWarning) {
  const double yfov = glm::radians(179.5);
  Gltf g = camera_gltf(perspective({{"yfov", yfov}}));
  auto r = load(g);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const double degrees = glm::degrees(static_cast<double>(r->cameras[0].yfov));
  EXPECT_LT(degrees, 179.0);  // what a request's fov_y may be: (0, 179)
  EXPECT_GT(degrees, 178.999);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("cameras[0].perspective.yfov"), std::string::npos)
      << r->warnings[0];

  Gltf narrower = camera_gltf(perspective({{"yfov", glm::radians(178.0)}}));
  auto n = load(narrower);
  ASSERT_TRUE(n.has_value()) << n.error().message;
  EXPECT_FLOAT_EQ(n->cameras[0].yfov, static_cast<float>(glm::radians(178.0)));
  EXPECT_TRUE(n->warnings.empty());
}

TEST(SceneLoader, NodeNumbersMustBeFiniteFloats) {
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, kMarker, 0, 0, 1};
    expect_refused(load_replacing_marker(g, "1e309"), "nodes[0].matrix[12]");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["translation"] = {0, kMarker, 0};
    expect_refused(load_replacing_marker(g, "1e309"), "nodes[0].translation[1]");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["rotation"] = {0, 0, 0, kMarker};
    expect_refused(load_replacing_marker(g, "-1e309"), "nodes[0].rotation[3]");
  }
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["translation"] = {0, 0, -1e300};
    const auto r = load(g);
    expect_refused(r, "nodes[0].translation[2]");
    expect_error(r, ErrorCode::invalid_scene, {"32-bit float range"});
  }
  {
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["rotation"] = {0, 0, 1e39, 1};
    expect_refused(load(g), "nodes[0].rotation[2]");
  }
  {
    // 1e200 is a finite double but no float: refused at the node that holds it.
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["scale"] = {1e200, 1e200, 1e200};
    const int parent = g.node({{"scale", {1e200, 1e200, 1e200}}, {"children", {0}}});
    g.scene({parent});
    expect_refused(load(g), "nodes[0].scale[0]");
  }
}

TEST(SceneLoader, WorldMatrixOverflowIsRefused) {
  // Each scale fits a float; their product (1e40) does not.
  Gltf g;
  const int mesh = g.mesh({{"attributes", {{"POSITION", g.positions(kTriangle)}}}});
  const int child = g.node({{"mesh", mesh}, {"scale", {1e20, 1e20, 1e20}}});
  const int parent = g.node({{"scale", {1e20, 1e20, 1e20}}, {"children", {child}}});
  g.scene({parent});
  auto r = load(g);
  expect_refused(r, "nodes[0]");
  if (!r) {
    EXPECT_NE(r.error().message.find("world matrix"), std::string::npos) << r.error().message;
  }

  // The same through matrices, on a camera node rather than a mesh.
  Gltf m = triangle_gltf();
  m.doc["cameras"] = json::array({perspective({})});
  const json big = {1e30, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const int cam = m.node({{"camera", 0}, {"matrix", big}});
  const int top = m.node({{"matrix", big}, {"children", {cam}}});
  m.scene({0, top});
  expect_refused(load(m), "nodes[1]");

  // Large but representable: loads.
  Gltf ok;
  const int mesh2 = ok.mesh({{"attributes", {{"POSITION", ok.positions(kTriangle)}}}});
  const int child2 = ok.node({{"mesh", mesh2}, {"scale", {1e15, 1e15, 1e15}}});
  ok.scene({ok.node({{"scale", {1e15, 1e15, 1e15}}, {"children", {child2}}})});
  auto l = load(ok);
  ASSERT_TRUE(l.has_value()) << l.error().message;
  EXPECT_FLOAT_EQ(l->instances[0].world[0][0], 1e30f);
}

TEST(SceneLoader, ZeroQuaternionIsRefused) {
  Gltf g = triangle_gltf();
  g.doc["nodes"][0]["rotation"] = {0, 0, 0, 0};
  expect_refused(load(g), "nodes[0].rotation");
}

TEST(SceneLoader, TinyAndHugeQuaternionsNormalize) {
  // Both are 90 degrees about +Z; in float the first underflows and the second overflows.
  for (const double k : {1e-30, 1e30}) {
    SCOPED_TRACE(k);
    Gltf g = triangle_gltf();
    g.doc["nodes"][0]["rotation"] = {0, 0, k, k};
    auto r = load(g);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    expect_mat4(r->instances[0].world,
                glm::rotate(glm::mat4(1.0f), glm::radians(90.0f), glm::vec3(0, 0, 1)));
  }
}

// ---------------------------------------------------------------------------------------------
// Limits
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, Limits) {
  {
    Gltf g = triangle_gltf();
    LoadOptions o;
    o.limits.max_vertices = 2;
    expect_error(load(g, o), ErrorCode::limit_exceeded, {"max_vertices"});
  }
  {
    Gltf g = triangle_gltf();
    g.node({{"mesh", 0}});
    g.scene({0, 1});
    LoadOptions o;
    o.limits.max_triangles = 1;
    expect_error(load(g, o), ErrorCode::limit_exceeded, {"max_triangles"});
    o.limits.max_triangles = 2;
    EXPECT_TRUE(load(g, o).has_value());
    o.limits.max_nodes = 1;
    expect_error(load(g, o), ErrorCode::limit_exceeded, {"max_nodes"});
  }
  {
    Gltf g = triangle_gltf();
    LoadOptions o;
    o.limits.max_primitives = 0;
    expect_error(load(g, o), ErrorCode::limit_exceeded, {"max_primitives"});
    o = {};
    o.limits.max_total_bytes = 10;
    expect_error(load(g, o), ErrorCode::limit_exceeded, {"max_total_bytes"});
  }
  {
    // A chain of 5 nodes: depth 5.
    Gltf g = triangle_gltf();
    for (int i = 1; i < 5; ++i) g.node({{"children", {i - 1}}});
    g.scene({4});
    LoadOptions o;
    o.limits.max_node_depth = 5;
    auto r = load(g, o);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    EXPECT_EQ(r->instances.size(), 1u);
    o.limits.max_node_depth = 4;
    expect_error(load(g, o), ErrorCode::limit_exceeded, {"max_node_depth"});
  }
  {
    // No bufferView: a huge count must not allocate.
    Gltf g = triangle_gltf();
    g.accessor(-1, kFloat, "VEC3", 1000000000000ull);
    expect_error(load(g), ErrorCode::limit_exceeded, {"accessors[1].count"});
  }
}

// ---------------------------------------------------------------------------------------------
// Files: main file, GLB, external URIs and their safety
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, MainFileSelection) {
  Gltf g = triangle_gltf();
  FileSet files = g.files();
  EXPECT_TRUE(load_gltf(files).has_value());
  files["other.gltf"] = files["scene.gltf"];
  expect_error(load_gltf(files), ErrorCode::invalid_argument, {"name the main one"});
  LoadOptions o;
  o.main_file = "other.gltf";
  EXPECT_TRUE(load_gltf(files, o).has_value());
  o.main_file = "missing.gltf";
  expect_error(load_gltf(files, o), ErrorCode::not_found, {"missing.gltf"});
  expect_error(load_gltf(FileSet{{"a.bin", {1, 2, 3}}}), ErrorCode::not_found, {".gltf"});
}

std::vector<std::uint8_t> make_glb(const std::string& json_text,
                                   const std::vector<std::uint8_t>& bin) {
  std::string j = json_text;
  while (j.size() % 4 != 0) j += ' ';
  std::vector<std::uint8_t> b = bin;
  while (b.size() % 4 != 0) b.push_back(0);
  std::vector<std::uint8_t> out;
  const auto u32 = [&](std::uint32_t v) {
    for (int s = 0; s < 32; s += 8) out.push_back(static_cast<std::uint8_t>(v >> s));
  };
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  u32(2);
  u32(static_cast<std::uint32_t>(12 + 8 + j.size() + (b.empty() ? 0 : 8 + b.size())));
  u32(static_cast<std::uint32_t>(j.size()));
  u32(0x4E4F534Au);
  out.insert(out.end(), j.begin(), j.end());
  if (!b.empty()) {
    u32(static_cast<std::uint32_t>(b.size()));
    u32(0x004E4942u);
    out.insert(out.end(), b.begin(), b.end());
  }
  return out;
}

TEST(SceneLoader, GlbWithBinChunkAndEmbeddedImage) {
  Gltf g = triangle_gltf();
  const std::size_t geometry_bytes = g.bin.size();
  g.bin.insert(g.bin.end(), kPng2x2.begin(), kPng2x2.end());
  json d = g.doc;
  d["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", geometry_bytes}, {"byteLength", kPng2x2.size()}});
  d["images"] = {{{"bufferView", 1}, {"mimeType", "image/png"}}};
  d["textures"] = {{{"source", 0}}};
  d["buffers"] = {{{"byteLength", g.bin.size()}}};
  const FileSet files = {{"model.glb", make_glb(d.dump(), g.bin)}};
  auto r = load_gltf(files);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->stats.triangles, 1u);
  ASSERT_EQ(r->images.size(), 1u);
  EXPECT_EQ(r->images[0].width, 2);
  EXPECT_EQ(r->textures[0].image, 0);

  // The image's bufferView runs past the BIN chunk.
  d["bufferViews"][1]["byteLength"] = 4096;
  auto bad = load_gltf({{"model.glb", make_glb(d.dump(), g.bin)}});
  EXPECT_FALSE(bad.has_value());

  // Truncated container.
  std::vector<std::uint8_t> cut = files.at("model.glb");
  cut.resize(cut.size() - 8);
  EXPECT_FALSE(load_gltf({{"model.glb", cut}}).has_value());
  cut.resize(19);
  EXPECT_FALSE(load_gltf({{"model.glb", cut}}).has_value());
}

TEST(SceneLoader, ExternalBufferAndImage) {
  Gltf g = triangle_gltf();
  json d = g.doc;
  d["buffers"] = {{{"byteLength", g.bin.size()}, {"uri", "sub/dir/Geo%20Data.bin"}}};
  d["images"] = {{{"uri", "tex ture.png"}}};
  FileSet files = {{"scene.gltf", to_bytes(d.dump())},
                   {"sub/dir/Geo Data.bin", g.bin},
                   {"tex ture.png", kPng2x2}};
  auto r = load_gltf(files);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->stats.vertices, 3u);
  EXPECT_EQ(r->images[0].width, 2);

  // '+' is a literal plus in a URI path (tinygltf would read it as a space; we map it back).
  d["images"][0]["uri"] = "a+b.png";
  files["scene.gltf"] = to_bytes(d.dump());
  files["a+b.png"] = kPng2x2;
  auto plus = load_gltf(files);
  ASSERT_TRUE(plus.has_value()) << plus.error().message;
  EXPECT_EQ(plus->images[0].width, 2);
  d["images"][0]["uri"] = "tex ture.png";
  files["scene.gltf"] = to_bytes(d.dump());

  files.erase("tex ture.png");
  auto missing = load_gltf(files);
  expect_error(missing, ErrorCode::not_found, {"images[0].uri", "not among the uploaded files"});
  EXPECT_EQ(missing.error().field, "images[0].uri");
}

TEST(SceneLoader, NeverReadsTheFileSystem) {
  // Even with a key literally named "/etc/passwd", an absolute URI is refused, and a relative
  // "etc/passwd" is looked up only in the set (where it does not exist): nothing touches disk.
  Gltf g = triangle_gltf();
  json d = g.doc;
  d["buffers"] = {{{"byteLength", 36}, {"uri", "/etc/passwd"}}};
  FileSet files = {{"scene.gltf", to_bytes(d.dump())}, {"/etc/passwd", g.bin}};
  auto r = load_gltf(files);
  expect_error(r, ErrorCode::invalid_scene, {"buffers[0].uri", "absolute"});
  EXPECT_EQ(r.error().field, "buffers[0].uri");

  for (const char* uri : {"etc/passwd", "file:///etc/passwd", "../../../../etc/passwd",
                          "%2Fetc%2Fpasswd", "http://example.com/x.bin"}) {
    SCOPED_TRACE(uri);
    d["buffers"][0]["uri"] = uri;
    auto e = load_gltf({{"scene.gltf", to_bytes(d.dump())}});
    ASSERT_FALSE(e.has_value());
    EXPECT_EQ(e.error().field, "buffers[0].uri");
  }
  d["images"] = {{{"uri", "../secret.png"}}};
  d["buffers"][0]["uri"] = data_uri(g.bin);
  auto e = load_gltf({{"scene.gltf", to_bytes(d.dump())}});
  ASSERT_FALSE(e.has_value());
  EXPECT_EQ(e.error().field, "images[0].uri");
}

TEST(SceneUri, PercentDecode) {
  const struct {
    const char* in;
    const char* out;
  } ok[] = {
      {"Box%20With%20Spaces.bin", "Box With Spaces.bin"},
      {"Box With Spaces.bin", "Box With Spaces.bin"},
      {"%2e%2E", ".."},
      {"a+b", "a+b"},
      {"%41%7a", "Az"},
      {"", ""},
  };
  for (const auto& c : ok) {
    auto r = percent_decode(c.in);
    ASSERT_TRUE(r.has_value()) << c.in;
    EXPECT_EQ(*r, c.out);
  }
  auto nul = percent_decode("a%00b");
  ASSERT_TRUE(nul.has_value());
  EXPECT_EQ(nul->size(), 3u);
  for (const char* bad : {"%", "%2", "%zz", "a%g0", "100%"}) {
    EXPECT_FALSE(percent_decode(bad).has_value()) << bad;
  }
}

TEST(SceneUri, ResolveRejectsEscapes) {
  const std::vector<std::uint8_t> x = {1};
  // Every key a trick could be aiming at is present, so only the checks can stop them.
  const FileSet files = {{"x", x},
                         {"a/b", x},
                         {"b", x},
                         {"/etc/passwd", x},
                         {"etc/passwd", x},
                         {"data.bin", x},
                         {"C:\\x", x},
                         {"Box With Spaces.bin", x},
                         {"sub/dir/a.bin", x},
                         {"a.bin", x}};
  const char* rejected[] = {
      "../x",
      "/etc/passwd",
      "file:///etc/passwd",
      "file:etc/passwd",
      "http://x/y",
      "https://x/y",
      "ftp://x/y",
      "HTTP://x/y",
      "%2e%2e/x",
      "a/%2E%2E/b",
      "..%2fx",
      "%2fetc%2fpasswd",
      "sub%2Fdir%2Fa.bin",
      "C:\\x",
      "C:/x",
      "a\\..\\b",
      "a/../b",
      "..",
      "data.bin%00.png",
      "data.bin\x01",
      "a%0ab",
      "\xEF\xBC\x8E\xEF\xBC\x8E/x",             // fullwidth full stops "．．/x"
      "%EF%BC%8E%EF%BC%8E/x",                   // the same, percent-encoded
      "\xEF\xBC\x8E\xEF\xBC\x8E\xEF\xBC\x8Fx",  // "．．／x"
      "a\xE2\x88\x95\xEF\xBC\x8E\xEF\xBC\x8E\xE2\x88\x95"
      "b",  // "a∕．．∕b" (U+2215)
      "\xEF\xBC\x8F"
      "etc/passwd",  // "／etc/passwd"
      "data:application/octet-stream;base64,AAAA",
      "",
      "%zz",
  };
  for (const char* uri : rejected) {
    EXPECT_FALSE(resolve_uri(files, uri).has_value()) << "accepted: " << uri;
  }
  const struct {
    const char* uri;
    const char* key;
  } accepted[] = {
      {"Box With Spaces.bin", "Box With Spaces.bin"},
      {"Box%20With%20Spaces.bin", "Box With Spaces.bin"},
      {"sub/dir/a.bin", "sub/dir/a.bin"},
      {"./a.bin", "a.bin"},
      {"etc/passwd", "etc/passwd"},
  };
  for (const auto& c : accepted) {
    auto r = resolve_uri(files, c.uri);
    ASSERT_TRUE(r.has_value()) << c.uri << ": " << r.error().message;
    EXPECT_EQ(*r, c.key);
  }
  auto missing = resolve_uri(files, "nope.bin");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::not_found);
  // UTF-8 names are fine, looked up exactly.
  const FileSet utf8 = {{"t\xC3\xA9xture.png", x}};
  EXPECT_TRUE(resolve_uri(utf8, "t%C3%A9xture.png").has_value());
  EXPECT_TRUE(resolve_uri(utf8, "t\xC3\xA9xture.png").has_value());
}

TEST(SceneStats, BoundsAndStatsOnPlainData) {
  Scene s;
  Mesh m;
  Primitive p;
  p.mode = PrimitiveMode::triangle_strip;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}};
  m.primitives.push_back(p);
  s.meshes.push_back(m);
  s.instances.push_back({0, glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, 2)), 0});
  s.instances.push_back({0, glm::scale(glm::mat4(1.0f), glm::vec3(-1.0f)), 1});
  const Bounds b = compute_bounds(s);
  expect_vec3(b.min, {-2, -1, 0});
  expect_vec3(b.max, {2, 1, 2});
  compute_stats(s);
  EXPECT_EQ(s.stats.meshes, 1u);
  EXPECT_EQ(s.stats.primitives, 1u);
  EXPECT_EQ(s.stats.vertices, 5u);
  EXPECT_EQ(s.stats.triangles, 6u);  // 3 per instance
  EXPECT_TRUE(compute_bounds(Scene{}).empty);
}

TEST(SceneLoader, ReferencedFilesAreWhatTheUrisName) {
  Gltf g = triangle_gltf();
  json d = g.doc;
  d["buffers"] = {{{"byteLength", g.bin.size()}, {"uri", "./geo%20metry.bin"}},
                  {{"byteLength", 4}, {"uri", data_uri({1, 2, 3, 4})}}};
  d["images"] = {{{"uri", "textures/wall.png"}}, {{"uri", "geo metry.bin"}}};
  auto refs = referenced_files("scene.gltf", to_bytes(d.dump()));
  ASSERT_TRUE(refs.has_value()) << refs.error().message;
  // Document order, data: URIs left out, "." dropped and %20 decoded, a key named twice twice.
  ASSERT_EQ(refs->size(), 3u);
  EXPECT_EQ((*refs)[0].key, "geo metry.bin");
  EXPECT_EQ((*refs)[0].uri, "./geo%20metry.bin");
  EXPECT_EQ((*refs)[0].field, "buffers[0].uri");
  EXPECT_EQ((*refs)[1].key, "textures/wall.png");
  EXPECT_EQ((*refs)[1].field, "images[0].uri");
  EXPECT_EQ((*refs)[2].key, "geo metry.bin");
  // The same list from a GLB's JSON chunk.
  auto glb = referenced_files("scene.glb", make_glb(d.dump(), {}));
  ASSERT_TRUE(glb.has_value()) << glb.error().message;
  EXPECT_EQ(glb->size(), 3u);
  // The policy refuses escapes before anything could be read, naming the field.
  for (const char* bad : {"../secret.bin", "/etc/passwd", "file:///etc/passwd", "a%2Fb.bin",
                          "http://example.com/x.bin", "c:\\x.bin", "."}) {
    d["images"][1]["uri"] = bad;
    auto r = referenced_files("scene.gltf", to_bytes(d.dump()));
    ASSERT_FALSE(r.has_value()) << "accepted: " << bad;
    EXPECT_EQ(r.error().field, "images[1].uri") << bad;
  }
  // A file that is not glTF is refused as such.
  auto junk = referenced_files("scene.glb", to_bytes("glTF\x02"));
  EXPECT_FALSE(junk.has_value());
  EXPECT_FALSE(referenced_files("scene.gltf", to_bytes("[1, 2]")).has_value());
}

// ---------------------------------------------------------------------------------------------
// Moving nodes (TERRELL_motion)
// ---------------------------------------------------------------------------------------------

// A parent node with a triangle and a child with another; `motion` on the nodes it names.
Gltf moving_gltf(const json& parent_ext, const json& child_ext) {
  Gltf g;
  const int pos = g.positions(kTriangle);
  const int mesh = g.mesh({{"attributes", {{"POSITION", pos}}}});
  json child = {{"name", "wheel"}, {"mesh", mesh}, {"translation", {1, 0, 0}}};
  if (!child_ext.is_null()) child["extensions"] = {{"TERRELL_motion", child_ext}};
  const int c = g.node(child);
  json parent = {{"name", "car"}, {"mesh", mesh}, {"translation", {0, 2, -5}}, {"children", {c}}};
  if (!parent_ext.is_null()) parent["extensions"] = {{"TERRELL_motion", parent_ext}};
  g.scene({g.node(parent)});
  g.doc["extensionsUsed"] = {"TERRELL_motion"};
  g.doc["extensionsRequired"] = {"TERRELL_motion"};
  return g;
}

TEST(SceneLoader, MotionExtensionGivesNodesTheirVelocity) {
  Gltf g = moving_gltf({{"velocity", {0.5, 0, 0}}}, nullptr);
  auto s = load(g);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->nodes.size(), 2u);
  const Node& car = s->nodes[1];
  EXPECT_EQ(car.name, "car");
  EXPECT_EQ(car.velocity, glm::dvec3(0.5, 0, 0));
  EXPECT_TRUE(car.in_scene);
  expect_vec3(car.origin, {0, 2, -5});
  const Node& wheel = s->nodes[0];
  EXPECT_EQ(wheel.parent, 1);
  EXPECT_EQ(wheel.velocity, glm::dvec3(0.0));
  expect_vec3(wheel.origin, {1, 2, -5});
}

TEST(SceneLoader, MotionExtensionErrorsNameTheField) {
  for (const json& bad : {json{{"velocity", {1.0, 0, 0}}}, json{{"velocity", {0.1, 0}}},
                          json{{"velocity", "fast"}}, json{{"speed", 0.5}}, json(3)}) {
    Gltf g = moving_gltf(bad, nullptr);
    auto s = load(g);
    expect_error(s, ErrorCode::invalid_scene, {"nodes[1].extensions.TERRELL_motion.velocity"});
  }
  // A body moves as one: a moving node under a moving node is refused.
  Gltf g = moving_gltf({{"velocity", {0.5, 0, 0}}}, {{"velocity", {0, 0.5, 0}}});
  auto s = load(g);
  expect_error(s, ErrorCode::invalid_scene, {"nodes[0].extensions.TERRELL_motion", "ancestor"});
}

}  // namespace
}  // namespace terrell::scene
