// Terrell api tests: problem details (status mapping, JSON) and the v1 JSON bodies (render, scene
// upload, batch): happy paths, defaults, and every error with its field path and malformed flag.
// GL-free.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "api/base64.h"
#include "api/batch_request_json.h"
#include "api/openapi.h"
#include "api/problem.h"
#include "api/render_request.h"
#include "api/render_request_json.h"
#include "renderer/physics/camera.h"

namespace terrell::api {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Problem details.

TEST(Problem, StatusMapping) {
  struct Case {
    ErrorCode code;
    bool malformed;
    int status;
  };
  const Case cases[] = {
      {ErrorCode::invalid_argument, true, 400},
      {ErrorCode::invalid_argument, false, 422},
      {ErrorCode::invalid_scene, false, 422},
      {ErrorCode::unsupported, false, 422},
      {ErrorCode::limit_exceeded, false, 422},
      {ErrorCode::not_found, false, 404},
      {ErrorCode::too_large, false, 413},
      {ErrorCode::unsupported_media, false, 415},
      {ErrorCode::overloaded, false, 503},
      {ErrorCode::deadline_exceeded, false, 503},
      {ErrorCode::unavailable, false, 503},
      {ErrorCode::io, false, 500},
      {ErrorCode::gl, false, 500},
      {ErrorCode::internal, false, 500},
  };
  for (const Case& c : cases) {
    const Problem p = problem_from_error(make_error(c.code, "m"), c.malformed);
    EXPECT_EQ(p.status, c.status) << to_string(c.code) << " malformed=" << c.malformed;
    EXPECT_FALSE(p.title.empty());
    EXPECT_EQ(p.detail, "m");
    EXPECT_EQ(p.retry_after_s, c.code == ErrorCode::overloaded ? 1 : 0) << to_string(c.code);
  }
  // A limit on bytes is a 413.
  EXPECT_EQ(problem_from_error(make_error(ErrorCode::limit_exceeded, "scene files over 512 bytes"))
                .status,
            413);
}

TEST(Problem, TypesAndTitles) {
  const Problem p = problem_from_error(make_error(
      ErrorCode::invalid_argument, "observer.velocity |beta| >= 1", "observer.velocity"));
  EXPECT_EQ(p.type, "/problems/invalid-argument");
  EXPECT_EQ(p.field, "observer.velocity");
  const Problem m = problem_from_error(make_error(ErrorCode::invalid_argument, "x"), true);
  EXPECT_EQ(m.type, "/problems/malformed-request");
  EXPECT_NE(m.title, p.title);
  EXPECT_EQ(problem_from_error(make_error(ErrorCode::unsupported_media, "x")).type,
            "/problems/unsupported-media");
  EXPECT_EQ(problem_from_error(make_error(ErrorCode::deadline_exceeded, "x")).type,
            "/problems/deadline-exceeded");
  // The title is the same for every problem of a type.
  EXPECT_EQ(problem_from_error(make_error(ErrorCode::not_found, "a")).title,
            problem_from_error(make_error(ErrorCode::not_found, "b")).title);
  // Only invalid_argument has a malformed variant.
  EXPECT_EQ(problem_from_error(make_error(ErrorCode::not_found, "a"), true).type,
            "/problems/not-found");
}

TEST(Problem, Json) {
  const Problem p = problem_from_error(
      make_error(ErrorCode::invalid_argument, "image.width must be in [1, 8192]", "image.width"));
  const std::string text = to_json(p);
  EXPECT_EQ(text.find('\n'), std::string::npos);  // compact
  const json j = json::parse(text);
  EXPECT_EQ(j.at("type"), "/problems/invalid-argument");
  EXPECT_EQ(j.at("title"), p.title);
  EXPECT_EQ(j.at("status"), 422);
  EXPECT_EQ(j.at("detail"), "image.width must be in [1, 8192]");
  EXPECT_EQ(j.at("field"), "image.width");
  EXPECT_EQ(j.size(), 5u);

  const Problem q = make_problem(404, "Not found", "no route for GET /v2/x");
  EXPECT_EQ(q.status, 404);
  const json k = json::parse(to_json(q));
  EXPECT_FALSE(k.contains("field"));
  EXPECT_EQ(k.at("status"), 404);
  EXPECT_EQ(k.at("title"), "Not found");
  EXPECT_EQ(k.at("detail"), "no route for GET /v2/x");
  EXPECT_TRUE(k.at("type").is_string());
  // Invalid UTF-8 in a detail does not throw.
  EXPECT_NO_THROW(to_json(make_problem(400, "Bad", std::string("bad \xff byte"))));
}

// ---------------------------------------------------------------------------------------------
// Helpers for the JSON bodies.

struct Outcome {
  bool ok = false;
  Error error;
  bool malformed = false;
};

Outcome render(const std::string& body, const JsonLimits& limits = {}) {
  bool malformed = false;
  auto r = parse_render_json(body, limits, &malformed);
  Outcome o;
  o.ok = r.has_value();
  o.malformed = malformed;
  if (!r) o.error = r.error();
  return o;
}

Outcome batch(const std::string& body, const JsonLimits& limits = {}) {
  bool malformed = false;
  auto r = parse_batch_json(body, limits, &malformed);
  Outcome o;
  o.ok = r.has_value();
  o.malformed = malformed;
  if (!r) o.error = r.error();
  return o;
}

#define EXPECT_PARSE_ERROR(outcome, code_, field_, malformed_) \
  do {                                                         \
    const Outcome o_ = (outcome);                              \
    ASSERT_FALSE(o_.ok) << "expected an error";                \
    EXPECT_EQ(o_.error.code, (code_)) << o_.error.message;     \
    EXPECT_EQ(o_.error.field, (field_)) << o_.error.message;   \
    EXPECT_EQ(o_.malformed, (malformed_)) << o_.error.message; \
    EXPECT_FALSE(o_.error.message.empty());                    \
  } while (false)

std::string nested_arrays(int depth) {
  return std::string(static_cast<std::size_t>(depth), '[') +
         std::string(static_cast<std::size_t>(depth), ']');
}

// ---------------------------------------------------------------------------------------------
// POST /v1/render.

TEST(RenderJson, EmptyObjectGivesDefaults) {
  bool malformed = true;
  auto r = parse_render_json("{}", {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::builtin);
  const RenderRequest& q = r->request;
  EXPECT_FALSE(q.observer.position);
  EXPECT_FALSE(q.observer.orientation);
  EXPECT_FALSE(q.observer.look_at);
  EXPECT_FALSE(q.observer.up);
  EXPECT_EQ(q.observer.velocity, glm::dvec3(0.0));
  EXPECT_EQ(q.image.width, 512);
  EXPECT_EQ(q.image.height, 512);
  EXPECT_FALSE(q.image.fov_y);
  EXPECT_EQ(q.image.format, ImageFormat::png);
  EXPECT_EQ(q.render.method, pipeline::Method::sphere);
  EXPECT_EQ(q.render.face_size, 0);
  EXPECT_EQ(q.render.tessellation, 0);
  EXPECT_TRUE(validate(q));
}

TEST(RenderJson, EveryField) {
  const std::string body = R"({
    "scene": {"id": "sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"},
    "observer": {"position": [1, 2.5, -3], "look_at": [0, 1, 0], "up": [0, 0, 1],
                 "velocity": [0.1, -0.2, 0.3]},
    "image": {"width": 640, "height": 480.0, "fov_y": 60.5, "format": "exr"},
    "render": {"method": "plain", "face_size": 256, "tessellation": 48}
  })";
  bool malformed = true;
  auto r = parse_render_json(body, {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::id);
  EXPECT_EQ(r->scene.id, "sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef");
  const RenderRequest& q = r->request;
  EXPECT_EQ(*q.observer.position, glm::dvec3(1, 2.5, -3));
  EXPECT_EQ(*q.observer.look_at, glm::dvec3(0, 1, 0));
  EXPECT_EQ(*q.observer.up, glm::dvec3(0, 0, 1));
  EXPECT_EQ(q.observer.velocity, glm::dvec3(0.1, -0.2, 0.3));
  EXPECT_EQ(q.image.width, 640);
  EXPECT_EQ(q.image.height, 480);
  EXPECT_DOUBLE_EQ(*q.image.fov_y, 60.5);
  EXPECT_EQ(q.image.format, ImageFormat::exr);
  EXPECT_EQ(q.render.method, pipeline::Method::plain);
  EXPECT_EQ(q.render.face_size, 256);
  EXPECT_EQ(q.render.tessellation, 48);
  EXPECT_TRUE(validate(q));
}

TEST(RenderJson, Orientation) {
  auto r = parse_render_json(
      R"({"observer": {"orientation": [0, 0.7071067811865476, 0, 0.7071067811865476]}})", {},
      nullptr);  // a null flag pointer is allowed
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(*r->request.observer.orientation,
            glm::dvec4(0, 0.7071067811865476, 0, 0.7071067811865476));
}

TEST(RenderJson, NotJsonIsMalformed) {
  EXPECT_PARSE_ERROR(render(""), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(render("{\"image\": {\"width\": 5"), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(render("{\"image\": {}} trailing"), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(render("{\"image\": {\"fov_y\": NaN}}"), ErrorCode::invalid_argument, "",
                     true);
  EXPECT_PARSE_ERROR(render("{\"image\": {\"fov_y\": Infinity}}"), ErrorCode::invalid_argument, "",
                     true);
  EXPECT_PARSE_ERROR(render("{\"image\": {\"fov_y\": 1e400}}"), ErrorCode::invalid_argument, "",
                     true);
  EXPECT_PARSE_ERROR(render("{'image': {}}"), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(render("{\"a\": \"\xff\"}"), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(render("[]"), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(render("null"), ErrorCode::invalid_argument, "", true);
  const Outcome o = render("{\"observer\": [1, 2");
  EXPECT_NE(o.error.message.find("not valid JSON"), std::string::npos) << o.error.message;
}

TEST(RenderJson, DeepNestingIsMalformed) {
  const Outcome top = render(nested_arrays(1000));
  ASSERT_FALSE(top.ok);
  EXPECT_TRUE(top.malformed);
  EXPECT_EQ(top.error.field, [] {
    std::string s;
    for (int i = 0; i < 64; ++i) s += "[0]";
    return s;
  }());
  // Deep inside a member: the path names where the limit was hit.
  std::string deep = "{\"scene\": {\"gltf\": {\"extras\": " + nested_arrays(1000) + "}}}";
  const Outcome o = render(deep);
  ASSERT_FALSE(o.ok);
  EXPECT_TRUE(o.malformed);
  EXPECT_NE(o.error.message.find("nested deeper than 64"), std::string::npos) << o.error.message;
  EXPECT_EQ(o.error.field.rfind("scene.gltf.extras[0]", 0), 0u) << o.error.field;
  // Just at the limit is fine, one more is not.
  JsonLimits limits;
  limits.max_depth = 3;
  EXPECT_TRUE(render(R"({"observer": {"position": [0, 0, 0]}})", limits).ok);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"position": [[0], 0, 0]}})", limits),
                     ErrorCode::invalid_argument, "observer.position[0]", true);
}

TEST(RenderJson, DuplicateKeysAreMalformed) {
  EXPECT_PARSE_ERROR(render(R"({"image": {}, "image": {}})"), ErrorCode::invalid_argument, "image",
                     true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"velocity": [0, 0, 0], "velocity": [0.5, 0, 0]}})"),
                     ErrorCode::invalid_argument, "observer.velocity", true);
  EXPECT_PARSE_ERROR(
      render(R"({"scene": {"gltf": {"asset": {"version": "2.0", "version": "2.0"}}}})"),
      ErrorCode::invalid_argument, "scene.gltf.asset.version", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"gltf": {"nodes": [{}, {"name": "a", "name": "b"}]}}})"),
                     ErrorCode::invalid_argument, "scene.gltf.nodes[1].name", true);
}

TEST(RenderJson, UnknownMembersAreMalformed) {
  EXPECT_PARSE_ERROR(render(R"({"colour": "red"})"), ErrorCode::invalid_argument, "colour", true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"speed": 0.5}})"), ErrorCode::invalid_argument,
                     "observer.speed", true);
  EXPECT_PARSE_ERROR(render(R"({"image": {"dpi": 72}})"), ErrorCode::invalid_argument, "image.dpi",
                     true);
  EXPECT_PARSE_ERROR(render(R"({"render": {"samples": 4}})"), ErrorCode::invalid_argument,
                     "render.samples", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"url": "http://x"}})"), ErrorCode::invalid_argument,
                     "scene.url", true);
}

TEST(RenderJson, WrongTypesAreMalformed) {
  EXPECT_PARSE_ERROR(render(R"({"observer": 5})"), ErrorCode::invalid_argument, "observer", true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"velocity": "fast"}})"), ErrorCode::invalid_argument,
                     "observer.velocity", true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"velocity": [0, "a", 0]}})"),
                     ErrorCode::invalid_argument, "observer.velocity[1]", true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"velocity": [0, 0]}})"), ErrorCode::invalid_argument,
                     "observer.velocity", true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"orientation": [0, 0, 1]}})"),
                     ErrorCode::invalid_argument, "observer.orientation", true);
  EXPECT_PARSE_ERROR(render(R"({"observer": {"position": [0, 0, null]}})"),
                     ErrorCode::invalid_argument, "observer.position[2]", true);
  EXPECT_PARSE_ERROR(render(R"({"image": {"width": "512"}})"), ErrorCode::invalid_argument,
                     "image.width", true);
  EXPECT_PARSE_ERROR(render(R"({"image": {"width": 2.5}})"), ErrorCode::invalid_argument,
                     "image.width", true);
  EXPECT_PARSE_ERROR(render(R"({"image": {"height": true}})"), ErrorCode::invalid_argument,
                     "image.height", true);
  EXPECT_PARSE_ERROR(render(R"({"image": {"fov_y": "wide"}})"), ErrorCode::invalid_argument,
                     "image.fov_y", true);
  EXPECT_PARSE_ERROR(render(R"({"image": {"format": 1}})"), ErrorCode::invalid_argument,
                     "image.format", true);
  EXPECT_PARSE_ERROR(render(R"({"render": {"method": ["sphere"]}})"), ErrorCode::invalid_argument,
                     "render.method", true);
  EXPECT_PARSE_ERROR(render(R"({"render": {"face_size": 0.5}})"), ErrorCode::invalid_argument,
                     "render.face_size", true);
  EXPECT_PARSE_ERROR(render(R"({"render": {"tessellation": {}}})"), ErrorCode::invalid_argument,
                     "render.tessellation", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": "box"})"), ErrorCode::invalid_argument, "scene", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"id": 7}})"), ErrorCode::invalid_argument, "scene.id",
                     true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"gltf": "{}"}})"), ErrorCode::invalid_argument,
                     "scene.gltf", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"glb_base64": 12}})"), ErrorCode::invalid_argument,
                     "scene.glb_base64", true);
}

TEST(RenderJson, IntegersThatDoNotFitAreValuesThatCannotBeHonoured) {
  // The right JSON type (a number with an integer value) out of int's range: 422, not 400.
  for (const char* v : {"99999999999999999999999", "2147483648", "-2147483649", "1e10",
                        "18446744073709551615", "-9223372036854775808", "4294967296"}) {
    const Outcome o = render(std::string(R"({"image": {"width": )") + v + "}}");
    EXPECT_PARSE_ERROR(o, ErrorCode::invalid_argument, "image.width", false);
    EXPECT_NE(o.error.message.find("32-bit integer"), std::string::npos)
        << v << ": " << o.error.message;
  }
  // In range (but out of the limits) is for validate(): parses fine.
  bool malformed = true;
  auto r = parse_render_json(R"({"image": {"width": 2147483647, "height": -1}})", {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->request.image.width, 2147483647);
  EXPECT_EQ(r->request.image.height, -1);
  EXPECT_FALSE(validate(r->request));
  EXPECT_TRUE(parse_render_json(R"({"image": {"width": 1.0e3}})", {}, &malformed));
}

TEST(RenderJson, ValuesWeCannotHonourAre422) {
  // Right type, wrong value: not malformed.
  EXPECT_PARSE_ERROR(render(R"({"image": {"format": "gif"}})"), ErrorCode::invalid_argument,
                     "image.format", false);
  EXPECT_PARSE_ERROR(render(R"({"render": {"method": "raytrace"}})"), ErrorCode::invalid_argument,
                     "render.method", false);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"id": ""}})"), ErrorCode::invalid_argument, "scene.id",
                     false);
  // Any other id string is for the scene store to find (or not: 404).
  EXPECT_TRUE(render(R"({"scene": {"id": "sha256:abc"}})").ok);
  // Finite but out of range values parse; validate() rejects them.
  bool malformed = true;
  auto r = parse_render_json(
      R"({"observer": {"velocity": [0.9, 0.9, 0]}, "image": {"fov_y": 400}})", {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  const Status st = validate(r->request);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().field, "observer.velocity");
}

// The bound is exclusive, and the message must say the same as the check: |beta| < 0.999999.
TEST(RenderJson, VelocityBoundIsExclusiveAndTheMessageSaysSo) {
  auto with_velocity = [](const glm::dvec3& beta) {
    RenderRequest q;
    q.observer.velocity = beta;
    return validate(q);
  };
  EXPECT_TRUE(with_velocity(glm::dvec3(0.0, 0.0, -0.9999989)));  // just under
  EXPECT_TRUE(with_velocity(glm::dvec3(0.0, std::nextafter(0.999999, 0.0), 0.0)));
  const struct {
    glm::dvec3 beta;
    const char* got;
  } refused[] = {
      {glm::dvec3(0.999999, 0.0, 0.0), "0.999999)"},     // at the bound
      {glm::dvec3(0.0, 0.0, -0.9999994), "0.9999994)"},  // std::to_string would print 0.999999
      {glm::dvec3(0.6, 0.8, 0.0), "(got |beta| = 1)"},
      {glm::dvec3(1.2, 0.0, 0.0), "1.2)"},
  };
  for (const auto& c : refused) {
    const Status st = with_velocity(c.beta);
    ASSERT_FALSE(st) << c.got;
    EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
    EXPECT_EQ(st.error().field, "observer.velocity");
    const std::string& m = st.error().message;
    EXPECT_NE(m.find("observer.velocity must have |beta| < 0.999999 (got |beta| = "),
              std::string::npos)
        << m;
    EXPECT_NE(m.find(c.got), std::string::npos) << m;
    EXPECT_EQ(m.find("at most"), std::string::npos) << m;
  }
  const Status inf = with_velocity(glm::dvec3(INFINITY, 0.0, 0.0));
  ASSERT_FALSE(inf);
  EXPECT_NE(inf.error().message.find("finite"), std::string::npos) << inf.error().message;
}

TEST(RenderJson, SceneForms) {
  // glb_base64: the decoded bytes as scene.glb.
  const std::vector<std::uint8_t> glb = {'g', 'l', 'T', 'F', 2, 0, 0, 0, 0xff, 0x00, 0x80};
  bool malformed = true;
  auto r = parse_render_json(R"({"scene": {"glb_base64": ")" + encode_base64(glb) + "\"}}", {},
                             &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::files);
  EXPECT_EQ(r->scene.main_file, "scene.glb");
  ASSERT_EQ(r->scene.files.size(), 1u);
  EXPECT_EQ(r->scene.files.at("scene.glb"), glb);

  // gltf: the object serialized as scene.gltf.
  const json gltf = {
      {"asset", {{"version", "2.0"}}},
      {"buffers",
       json::array({{{"uri", "data:application/octet-stream;base64,AAAA"}, {"byteLength", 3}}})}};
  r = parse_render_json(json{{"scene", {{"gltf", gltf}}}}.dump(), {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::files);
  EXPECT_EQ(r->scene.main_file, "scene.gltf");
  const auto& bytes = r->scene.files.at("scene.gltf");
  EXPECT_EQ(json::parse(std::string(bytes.begin(), bytes.end())), gltf);

  // Exactly one form.
  EXPECT_PARSE_ERROR(render(R"({"scene": {}})"), ErrorCode::invalid_argument, "scene", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"glb_base64": "", "gltf": {}}})"),
                     ErrorCode::invalid_argument, "scene", true);
}

TEST(RenderJson, BadBase64) {
  for (const char* text : {"Zm9v$mFy", "Zm9v YmFy", "Zm9vYmFy\\n", "Zm9v\\u0000", "Zm9vY",
                           "Zm9vYg=", "Z===", "Zm9vYh==", "-_8=", "Zm=vYg=="}) {
    EXPECT_PARSE_ERROR(render(std::string(R"({"scene": {"glb_base64": ")") + text + "\"}}"),
                       ErrorCode::invalid_argument, "scene.glb_base64", true);
  }
}

TEST(RenderJson, SceneOverTheByteLimitIsTooLarge) {
  JsonLimits limits;
  limits.max_scene_bytes = 8;
  const std::vector<std::uint8_t> nine(9, 7);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"glb_base64": ")" + encode_base64(nine) + "\"}}", limits),
                     ErrorCode::too_large, "scene.glb_base64", false);
  const std::vector<std::uint8_t> eight(8, 7);
  EXPECT_TRUE(render(R"({"scene": {"glb_base64": ")" + encode_base64(eight) + "\"}}", limits).ok);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"gltf": {"asset": {"version": "2.0"}}}})", limits),
                     ErrorCode::too_large, "scene.gltf", false);
}

// ---------------------------------------------------------------------------------------------
// Base64.

TEST(Base64, KnownVectors) {
  auto text = [](const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); };
  auto bytes = [](const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  EXPECT_EQ(encode_base64(bytes("")), "");
  EXPECT_EQ(encode_base64(bytes("f")), "Zg==");
  EXPECT_EQ(encode_base64(bytes("fo")), "Zm8=");
  EXPECT_EQ(encode_base64(bytes("foo")), "Zm9v");
  EXPECT_EQ(encode_base64(bytes("foobar")), "Zm9vYmFy");
  EXPECT_EQ(text(*decode_base64("Zm9vYg==")), "foob");
  EXPECT_EQ(text(*decode_base64("Zm9vYg")), "foob");  // padding is optional
  EXPECT_EQ(text(*decode_base64("Zm9vYmE=")), "fooba");
  EXPECT_EQ(text(*decode_base64("Zm9vYmE")), "fooba");
  EXPECT_EQ(text(*decode_base64("")), "");
  EXPECT_EQ(encode_base64({0xfb, 0xff}), "+/8=");
  EXPECT_FALSE(decode_base64("Zm9vYg="));   // wrong amount of padding
  EXPECT_FALSE(decode_base64("Zm9vY"));     // a lone 6 bits
  EXPECT_FALSE(decode_base64("Zm9vYh=="));  // non-zero bits after the end
  EXPECT_FALSE(decode_base64("-_8="));      // URL-safe alphabet
  EXPECT_FALSE(decode_base64("Zm9v\r\nYmFy"));
  EXPECT_FALSE(decode_base64("===="));
}

TEST(Base64, RoundTrip) {
  std::uint32_t state = 12345;
  for (std::size_t n = 0; n < 300; ++n) {
    std::vector<std::uint8_t> data(n);
    for (auto& b : data) {
      state = state * 1664525u + 1013904223u;
      b = static_cast<std::uint8_t>(state >> 24);
    }
    const std::string text = encode_base64(data);
    EXPECT_EQ(text.size() % 4, 0u);
    auto back = decode_base64(text);
    ASSERT_TRUE(back) << n << ": " << back.error().message;
    EXPECT_EQ(*back, data) << n;
    // Without the padding, too.
    std::string unpadded = text;
    while (!unpadded.empty() && unpadded.back() == '=') unpadded.pop_back();
    auto back2 = decode_base64(unpadded);
    ASSERT_TRUE(back2) << n;
    EXPECT_EQ(*back2, data) << n;
  }
}

// ---------------------------------------------------------------------------------------------
// POST /v1/scenes.

TEST(SceneJson, Forms) {
  bool malformed = true;
  auto s = parse_scene_json(R"({"glb_base64": "Z2xURg"})", {}, &malformed);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(s->kind, SceneSpec::Kind::files);
  EXPECT_EQ(s->main_file, "scene.glb");
  EXPECT_EQ(s->files.at("scene.glb"), (std::vector<std::uint8_t>{'g', 'l', 'T', 'F'}));

  s = parse_scene_json(R"({"gltf": {"asset": {"version": "2.0"}}})", {}, &malformed);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->main_file, "scene.gltf");
  EXPECT_EQ(s->files.count("scene.gltf"), 1u);

  s = parse_scene_json(
      R"({"id": "sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"})", {},
      &malformed);
  ASSERT_FALSE(s);
  EXPECT_TRUE(malformed);
  EXPECT_EQ(s.error().field, "id");

  s = parse_scene_json(R"({})", {}, &malformed);
  ASSERT_FALSE(s);
  EXPECT_TRUE(malformed);
  s = parse_scene_json(R"([1])", {}, &malformed);
  ASSERT_FALSE(s);
  EXPECT_TRUE(malformed);
  s = parse_scene_json(R"({"glb_base64": "!!"})", {}, &malformed);
  ASSERT_FALSE(s);
  EXPECT_TRUE(malformed);
  EXPECT_EQ(s.error().field, "glb_base64");
  s = parse_scene_json(R"({"gltf": {}, "gltf": {}})", {}, &malformed);
  ASSERT_FALSE(s);
  EXPECT_TRUE(malformed);
  EXPECT_EQ(s.error().field, "gltf");
}

// ---------------------------------------------------------------------------------------------
// POST /v1/batches.

TEST(BatchJson, ListedFrames) {
  const std::string body = R"({
    "image": {"width": 64, "height": 32, "format": "exr"},
    "render": {"method": "plain"},
    "frames": [
      {"observer": {"position": [0, 0, 1], "velocity": [0.5, 0, 0]}},
      {"observer": {"position": [0, 0, 2]}, "image": {"width": 128}},
      {}
    ]
  })";
  bool malformed = true;
  auto b = parse_batch_json(body, {}, &malformed);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(b->scene.kind, SceneSpec::Kind::builtin);
  EXPECT_EQ(b->source_json, body);
  ASSERT_EQ(b->frames.size(), 3u);
  EXPECT_EQ(*b->frames[0].observer.position, glm::dvec3(0, 0, 1));
  EXPECT_EQ(b->frames[0].observer.velocity, glm::dvec3(0.5, 0, 0));
  EXPECT_EQ(b->frames[0].image.width, 64);
  EXPECT_EQ(b->frames[1].image.width, 128);  // its own
  EXPECT_EQ(b->frames[1].image.height, 32);  // shared
  EXPECT_EQ(b->frames[1].image.format, ImageFormat::exr);
  EXPECT_EQ(b->frames[2].render.method, pipeline::Method::plain);
  EXPECT_FALSE(b->frames[2].observer.position);
  for (const auto& f : b->frames) EXPECT_TRUE(validate(f));
}

TEST(BatchJson, Path) {
  const std::string body = R"({
    "scene": {"id": "sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"},
    "image": {"width": 100, "height": 50},
    "path": {
      "keyframes": [
        {"position": [0, 0, 0], "orientation": [0, 0, 0, 1], "velocity": [0, 0, 0]},
        {"position": [4, 0, 0], "look_at": [4, 0, -10], "velocity": [0.5, 0, 0]}
      ],
      "frames": 5
    }
  })";
  bool malformed = true;
  auto b = parse_batch_json(body, {}, &malformed);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(b->scene.kind, SceneSpec::Kind::id);
  ASSERT_EQ(b->frames.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    const RenderRequest& f = b->frames[i];
    ASSERT_TRUE(f.observer.position);
    ASSERT_TRUE(f.observer.orientation);
    EXPECT_FALSE(f.observer.look_at);
    EXPECT_NEAR(f.observer.position->x, static_cast<double>(i), 1e-12);
    EXPECT_EQ(f.image.width, 100);
    EXPECT_EQ(f.image.height, 50);
    EXPECT_TRUE(validate(f)) << i;
  }
  EXPECT_EQ(b->frames[0].observer.velocity, glm::dvec3(0.0));
  EXPECT_EQ(b->frames[4].observer.velocity, glm::dvec3(0.5, 0, 0));
  EXPECT_EQ(*b->frames[0].observer.orientation, glm::dvec4(0, 0, 0, 1));
  // look_at straight ahead (-Z) from (4, 0, 0) is the identity orientation too.
  const glm::dvec4 q = *b->frames[4].observer.orientation;
  EXPECT_NEAR(std::abs(q.w), 1.0, 1e-12);
  const double mid_speed = glm::length(b->frames[2].observer.velocity);
  EXPECT_NEAR(mid_speed, std::tanh(0.5 * std::atanh(0.5)), 1e-12);
}

TEST(BatchJson, PathLookAtMatchesCamera) {
  const std::string body = R"({"path": {"keyframes": [
      {"position": [1, 2, 3], "look_at": [0, 0, 0], "up": [0, 1, 0]}], "frames": 2}})";
  auto b = parse_batch_json(body, {}, nullptr);
  ASSERT_TRUE(b) << b.error().message;
  ASSERT_EQ(b->frames.size(), 2u);
  const auto expected = physics::look_at_orientation({1, 2, 3}, {0, 0, 0}, {0, 1, 0});
  ASSERT_TRUE(expected);
  const glm::dvec4 q = *b->frames[1].observer.orientation;
  const glm::dvec4 e = physics::quat_to_xyzw(*expected);
  EXPECT_NEAR(std::abs(glm::dot(q, e)), 1.0, 1e-12);
}

TEST(BatchJson, Errors) {
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{}], "path": {"keyframes": [], "frames": 1}})"),
                     ErrorCode::invalid_argument, "path", true);
  EXPECT_PARSE_ERROR(batch(R"({"image": {}})"), ErrorCode::invalid_argument, "", true);
  EXPECT_PARSE_ERROR(batch(R"({"frames": []})"), ErrorCode::invalid_argument, "frames", false);
  EXPECT_PARSE_ERROR(batch(R"({"frames": {}})"), ErrorCode::invalid_argument, "frames", true);
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{}, 3]})"), ErrorCode::invalid_argument, "frames[1]",
                     true);
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{}, {"observer": {"velocity": [0, 0, "x"]}}]})"),
                     ErrorCode::invalid_argument, "frames[1].observer.velocity[2]", true);
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{"image": {"format": "bmp"}}]})"),
                     ErrorCode::invalid_argument, "frames[0].image.format", false);
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{"velocity": [0, 0, 0]}]})"), ErrorCode::invalid_argument,
                     "frames[0].velocity", true);
  EXPECT_PARSE_ERROR(batch(R"({"observer": {}, "frames": [{}]})"), ErrorCode::invalid_argument,
                     "observer", true);
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{}], "frames": [{}]})"), ErrorCode::invalid_argument,
                     "frames", true);

  JsonLimits limits;
  limits.max_frames = 3;
  EXPECT_TRUE(batch(R"({"frames": [{}, {}, {}]})", limits).ok);
  EXPECT_PARSE_ERROR(batch(R"({"frames": [{}, {}, {}, {}]})", limits), ErrorCode::limit_exceeded,
                     "frames", false);
  const std::string key = R"({"position": [0, 0, 0], "orientation": [0, 0, 0, 1]})";
  EXPECT_TRUE(batch(R"({"path": {"keyframes": [)" + key + R"(], "frames": 3}})", limits).ok);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [)" + key + R"(], "frames": 4}})", limits),
                     ErrorCode::limit_exceeded, "path.frames", false);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [)" + key + R"(], "frames": 0}})"),
                     ErrorCode::invalid_argument, "path.frames", false);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [)" + key + R"(], "frames": 1e12}})"),
                     ErrorCode::invalid_argument, "path.frames", false);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [], "frames": 2}})"),
                     ErrorCode::invalid_argument, "path.keyframes", false);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"frames": 2}})"), ErrorCode::invalid_argument,
                     "path.keyframes", true);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [)" + key + R"(]}})"),
                     ErrorCode::invalid_argument, "path.frames", true);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [)" + key + R"(], "frames": 2, "fps": 30}})"),
                     ErrorCode::invalid_argument, "path.fps", true);
  EXPECT_PARSE_ERROR(
      batch(R"({"path": {"keyframes": [{"orientation": [0, 0, 0, 1]}], "frames": 2}})"),
      ErrorCode::invalid_argument, "path.keyframes[0].position", true);
  EXPECT_PARSE_ERROR(batch(R"({"path": {"keyframes": [{"position": [0, 0, 0]}], "frames": 2}})"),
                     ErrorCode::invalid_argument, "path.keyframes[0]", true);
  EXPECT_PARSE_ERROR(
      batch(
          R"({"path": {"keyframes": [)" + key +
          R"(, {"position": [0, 0, 0], "orientation": [0, 0, 0, 1], "velocity": [1, 0, 0]}], "frames": 2}})"),
      ErrorCode::invalid_argument, "path.keyframes[1].velocity", false);
  EXPECT_PARSE_ERROR(
      batch(
          R"({"path": {"keyframes": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 2]}], "frames": 2}})"),
      ErrorCode::invalid_argument, "path.keyframes[0].orientation", false);
  EXPECT_PARSE_ERROR(
      batch(
          R"({"path": {"keyframes": [{"position": [1, 1, 1], "look_at": [1, 1, 1]}], "frames": 2}})"),
      ErrorCode::invalid_argument, "path.keyframes[0].look_at", false);
  EXPECT_PARSE_ERROR(
      batch(
          R"({"path": {"keyframes": [{"position": [0, 0, 0], "look_at": [0, 1, 0], "up": [0, 2, 0]}], "frames": 2}})"),
      ErrorCode::invalid_argument, "path.keyframes[0].up", false);
  EXPECT_PARSE_ERROR(
      batch(
          R"({"path": {"keyframes": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1], "up": [0, 1, 0]}], "frames": 2}})"),
      ErrorCode::invalid_argument, "path.keyframes[0].up", true);
  EXPECT_PARSE_ERROR(batch("{\"frames\": [{}]"), ErrorCode::invalid_argument, "", true);
}

// ---------------------------------------------------------------------------------------------
// The embedded OpenAPI document.

TEST(OpenApi, Embedded) {
  const std::string yaml = openapi_yaml();
  EXPECT_EQ(yaml.rfind("openapi: 3.1", 0), 0u) << yaml.substr(0, 40);
  EXPECT_NE(yaml.find("/v1/render"), std::string::npos);
  EXPECT_NE(yaml.find("/v1/batches/{id}/archive"), std::string::npos);
  EXPECT_EQ(openapi_yaml(), kOpenApiYaml);
}

TEST(RequestJson, NulByteIsMalformedNotEndOfInput) {
  // Found by tests/e2e/reliability_test.cpp: nlohmann's lexer stops at NUL, so the trailing
  // bytes after it were ignored and the body rendered.
  for (const std::string& body : {std::string("{}\0garbage", 10),
                                  std::string("{\"observer\": {}}\0", 17), std::string("\0", 1)}) {
    bool malformed = false;
    EXPECT_FALSE(parse_render_json(body, {}, &malformed));
    EXPECT_TRUE(malformed);
    malformed = false;
    EXPECT_FALSE(parse_batch_json(body, {}, &malformed));
    EXPECT_TRUE(malformed);
  }
}

// ---------------------------------------------------------------------------------------------
// The fields of methods, effects, projections, tone mapping and backgrounds.

TEST(RenderJson, EffectsProjectionsAndBackgrounds) {
  bool malformed = true;
  auto r = parse_render_json(R"({
    "scene": {"background": {"stars": {"count": 1234, "seed": 9, "brightness": 2.5}}},
    "image": {"projection": "equirect", "width": 800, "exposure": -1.5, "tonemap": "aces",
              "format": "exr", "doppler_channel": true, "exr_compression": "dwaa", "png_level": 9},
    "render": {"method": "exact", "effects": {"doppler": true, "searchlight": true},
               "illuminant_k": 5000}
  })",
                             {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::builtin) << "a background alone keeps the box room";
  const RenderRequest& q = r->request;
  EXPECT_EQ(q.image.projection, physics::Projection::equirect);
  EXPECT_EQ(q.image.width, 800);
  EXPECT_EQ(q.image.height, 400) << "equirect without a height is 2:1";
  EXPECT_DOUBLE_EQ(q.image.exposure, -1.5);
  EXPECT_EQ(q.image.tonemap, pipeline::Tonemap::aces);
  EXPECT_TRUE(q.image.doppler_channel);
  EXPECT_EQ(q.image.exr_compression, "dwaa");
  EXPECT_EQ(q.image.png_level, 9);
  EXPECT_EQ(q.render.method, pipeline::Method::exact);
  EXPECT_TRUE(q.render.effects.doppler);
  EXPECT_TRUE(q.render.effects.searchlight);
  EXPECT_DOUBLE_EQ(q.render.illuminant_k, 5000.0);
  EXPECT_EQ(q.background.kind, pipeline::Background::Kind::stars);
  EXPECT_EQ(q.background.star_count, 1234);
  EXPECT_EQ(q.background.star_seed, 9u);
  EXPECT_DOUBLE_EQ(q.background.star_brightness, 2.5);
  EXPECT_TRUE(validate(q));

  for (const char* m : {"sphere", "cubemap", "exact", "polygon", "plain"}) {
    auto p = parse_render_json(std::string(R"({"render": {"method": ")") + m + "\"}}", {}, nullptr);
    ASSERT_TRUE(p) << m;
    EXPECT_STREQ(pipeline::to_string(p->request.render.method), m);
  }
  auto c =
      parse_render_json(R"({"scene": {"background": {"color": [0.1, 0.2, 0.3]}}})", {}, nullptr);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->request.background.kind, pipeline::Background::Kind::color);
  EXPECT_EQ(c->request.background.color, glm::dvec3(0.1, 0.2, 0.3));
  auto e = parse_render_json(R"({"scene": {"background": {"environment_base64": "AAEC"}}})", {},
                             nullptr);
  ASSERT_TRUE(e);
  ASSERT_TRUE(e->request.background.environment);
  EXPECT_EQ(*e->request.background.environment, (std::vector<std::uint8_t>{0, 1, 2}));
}

TEST(RenderJson, EffectAndProjectionErrors) {
  // Wrong types and unknown members: 400.
  EXPECT_PARSE_ERROR(render(R"({"render": {"effects": {"doppler": 1}}})"),
                     ErrorCode::invalid_argument, "render.effects.doppler", true);
  EXPECT_PARSE_ERROR(render(R"({"render": {"effects": {"redshift": true}}})"),
                     ErrorCode::invalid_argument, "render.effects.redshift", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"background": {"color": [1, 2]}}})"),
                     ErrorCode::invalid_argument, "scene.background.color", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"background": {"color": [1, 2, 3], "stars": {}}}})"),
                     ErrorCode::invalid_argument, "scene.background", true);
  EXPECT_PARSE_ERROR(render(R"({"scene": {"background": {"environment_base64": "!!"}}})"),
                     ErrorCode::invalid_argument, "scene.background.environment_base64", true);
  // Right types, values we cannot honour: 422.
  EXPECT_PARSE_ERROR(render(R"({"image": {"projection": "mercator"}})"),
                     ErrorCode::invalid_argument, "image.projection", false);
  EXPECT_PARSE_ERROR(render(R"({"image": {"tonemap": "filmic"}})"), ErrorCode::invalid_argument,
                     "image.tonemap", false);
  auto invalid = [](const std::string& body) {
    auto r = parse_render_json(body, {}, nullptr);
    EXPECT_TRUE(r) << body;
    if (!r) return std::string("(parse error)");
    const Status st = validate(r->request);
    EXPECT_FALSE(st) << body;
    return st ? std::string() : st.error().field;
  };
  EXPECT_EQ(invalid(R"({"image": {"projection": "equirect", "width": 100, "height": 100}})"),
            "image.width");
  EXPECT_EQ(invalid(R"({"image": {"exposure": 100}})"), "image.exposure");
  EXPECT_EQ(invalid(R"({"image": {"doppler_channel": true}})"), "image.doppler_channel");
  EXPECT_EQ(invalid(R"({"image": {"png_level": 10}})"), "image.png_level");
  EXPECT_EQ(invalid(R"({"image": {"png_level": -1}})"), "image.png_level");
  EXPECT_EQ(invalid(R"({"image": {"exr_compression": "lzma"}})"), "image.exr_compression");
  EXPECT_EQ(invalid(R"({"render": {"illuminant_k": 10}})"), "render.illuminant_k");
  EXPECT_EQ(invalid(R"({"render": {"polygon_subdivision": 2}})"), "render.polygon_subdivision");
  EXPECT_EQ(invalid(R"({"render": {"method": "polygon", "polygon_subdivision": 5}})"),
            "render.polygon_subdivision");
  {
    auto ok = parse_render_json(R"({"render": {"method": "polygon", "polygon_subdivision": 3}})",
                                {}, nullptr);
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->request.render.polygon_subdivision, 3);
    EXPECT_TRUE(validate(ok->request));
  }
  EXPECT_EQ(invalid(R"({"render": {"method": "plain", "effects": {"doppler": true}}})"),
            "render.effects");
  EXPECT_EQ(invalid(R"({"scene": {"background": {"color": [-1, 0, 0]}}})"),
            "scene.background.color");
  EXPECT_EQ(invalid(R"({"scene": {"background": {"stars": {"count": 100000000}}}})"),
            "scene.background.stars.count");
  EXPECT_EQ(invalid(R"({"scene": {"background": {"environment": "sky.png"}}})"),
            "scene.background.environment");
  EXPECT_EQ(invalid(R"({"image": {"projection": "fisheye", "fov_y": 400}})"), "image.fov_y");
  // A fisheye may see more than 179 degrees.
  auto f = parse_render_json(R"({"image": {"projection": "fisheye", "fov_y": 270}})", {}, nullptr);
  ASSERT_TRUE(f);
  EXPECT_TRUE(validate(f->request));
}

// ---------------------------------------------------------------------------------------------
// The writer: to_json is the body a client would post, and reads back to an equal request.

TEST(RenderRequestJson, ToJsonReadsBackToAnEqualRequest) {
  RenderRequest r;
  r.observer.position = glm::dvec3(1.5, -2.25, 1.0 / 3.0);
  r.observer.orientation = glm::dvec4(0.1, 0.2, 0.3, 0.9273618495495703);
  r.observer.look_at = glm::dvec3(-4.0, 2.5e-7, 1e300);
  r.observer.up = glm::dvec3(0.0, 0.0, 1.0);
  r.observer.velocity = glm::dvec3(0.1, -0.7, 0.6999999999999999);
  r.image.width = 640;
  r.image.height = 320;
  r.image.fov_y = 47.123456789012345;
  r.image.format = ImageFormat::exr;
  r.image.projection = physics::Projection::fisheye;
  r.image.exposure = -1.25;
  r.image.tonemap = pipeline::Tonemap::aces;
  r.image.doppler_channel = true;
  r.image.png_level = 7;
  r.image.exr_compression = "piz";
  r.render.method = pipeline::Method::polygon;
  r.render.face_size = 256;
  r.render.tessellation = 48;
  r.render.effects.doppler = true;
  r.render.effects.searchlight = true;
  r.render.illuminant_k = 5123.5;
  r.render.polygon_subdivision = 3;
  const auto sky = std::make_shared<const std::vector<std::uint8_t>>(
      std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', 0, 1, 2, 255});

  using Kind = pipeline::Background::Kind;
  std::vector<BackgroundRequest> backgrounds(5);
  backgrounds[1].kind = Kind::color;
  backgrounds[1].color = glm::dvec3(0.25, 0.5, 1.0 / 3.0);
  backgrounds[2].kind = Kind::stars;
  backgrounds[2].star_count = 777;
  backgrounds[2].star_seed = 42;
  backgrounds[2].star_brightness = 0.3;
  backgrounds[3].kind = Kind::environment;  // bytes only: environment_base64
  backgrounds[3].environment = sky;
  backgrounds[4].kind = Kind::environment;  // a multipart upload's file: by its name
  backgrounds[4].environment_file = "sky.png";
  backgrounds[4].environment = sky;

  for (std::size_t i = 0; i < backgrounds.size(); ++i) {
    SCOPED_TRACE("background " + std::to_string(i));
    r.background = backgrounds[i];
    const std::string text = to_json(r);
    EXPECT_EQ(to_json_value(r).dump(), text);
    bool malformed = true;
    auto back = parse_render_json(text, {}, &malformed);
    ASSERT_TRUE(back) << back.error().message << "\n" << text;
    EXPECT_FALSE(malformed);
    EXPECT_EQ(back->scene.kind, SceneSpec::Kind::builtin);
    const RenderRequest& q = back->request;

    EXPECT_EQ(q.observer.position, r.observer.position);
    EXPECT_EQ(q.observer.orientation, r.observer.orientation);
    EXPECT_EQ(q.observer.look_at, r.observer.look_at);
    EXPECT_EQ(q.observer.up, r.observer.up);
    EXPECT_EQ(q.observer.velocity, r.observer.velocity);

    EXPECT_EQ(q.image.width, r.image.width);
    EXPECT_EQ(q.image.height, r.image.height);
    EXPECT_EQ(q.image.fov_y, r.image.fov_y);
    EXPECT_EQ(q.image.format, r.image.format);
    EXPECT_EQ(q.image.projection, r.image.projection);
    EXPECT_EQ(q.image.exposure, r.image.exposure);
    EXPECT_EQ(q.image.tonemap, r.image.tonemap);
    EXPECT_EQ(q.image.doppler_channel, r.image.doppler_channel);
    EXPECT_EQ(q.image.png_level, r.image.png_level);
    EXPECT_EQ(q.image.exr_compression, r.image.exr_compression);

    EXPECT_EQ(q.render.method, r.render.method);
    EXPECT_EQ(q.render.face_size, r.render.face_size);
    EXPECT_EQ(q.render.tessellation, r.render.tessellation);
    EXPECT_EQ(q.render.effects.doppler, r.render.effects.doppler);
    EXPECT_EQ(q.render.effects.searchlight, r.render.effects.searchlight);
    EXPECT_EQ(q.render.illuminant_k, r.render.illuminant_k);
    EXPECT_EQ(q.render.polygon_subdivision, r.render.polygon_subdivision);

    const BackgroundRequest& bg = q.background;
    EXPECT_EQ(bg.kind, r.background.kind);
    EXPECT_EQ(bg.color, r.background.color);
    EXPECT_EQ(bg.environment_file, r.background.environment_file);
    if (i == 3) {
      ASSERT_NE(bg.environment, nullptr);
      EXPECT_EQ(*bg.environment, *sky);
    } else {
      // A named file's bytes travel as its multipart part, not in the JSON.
      EXPECT_EQ(bg.environment, nullptr);
    }
    EXPECT_EQ(bg.star_count, r.background.star_count);
    EXPECT_EQ(bg.star_seed, r.background.star_seed);
    EXPECT_EQ(bg.star_brightness, r.background.star_brightness);

    // The shape a client posts: the background inside "scene", the effects inside "render".
    const json j = json::parse(text);
    EXPECT_FALSE(j.contains("background"));
    EXPECT_EQ(j.contains("scene"), i != 0);
    EXPECT_TRUE(j["render"]["effects"]["searchlight"].get<bool>());
  }

  // A default request reads back as the defaults (no fov_y, no observer pose).
  auto defaults = parse_render_json(to_json(RenderRequest{}), {}, nullptr);
  ASSERT_TRUE(defaults);
  EXPECT_FALSE(defaults->request.observer.position);
  EXPECT_FALSE(defaults->request.observer.orientation);
  EXPECT_FALSE(defaults->request.image.fov_y);
  EXPECT_EQ(defaults->request.image.width, ImageRequest{}.width);
  EXPECT_EQ(defaults->request.background.kind, Kind::scene);
}

// A timed path: keyframes with world times; frames carry their time and proper time, and can be
// spaced evenly in proper time; every mistake names its field.
TEST(BatchJson, TimedPathFramesCarryTimeAndProperTime) {
  const std::string keys =
      R"("keyframes": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1], "velocity": [0.6, 0, 0], "time": 0},
                       {"position": [6, 0, 0], "orientation": [0, 0, 0, 1], "velocity": [0.6, 0, 0], "time": 10}])";
  bool malformed = false;
  auto b = parse_batch_json(R"({"path": {)" + keys + R"(, "frames": 3}})", {}, &malformed);
  ASSERT_TRUE(b) << b.error().message;
  ASSERT_EQ(b->frames.size(), 3u);
  EXPECT_NEAR(b->frames[1].observer.time, 5.0, 1e-12);
  ASSERT_TRUE(b->frames[1].observer.proper_time.has_value());
  EXPECT_NEAR(*b->frames[1].observer.proper_time, 4.0, 1e-12);  // 5 / gamma(0.6)
  auto even = parse_batch_json(
      R"({"path": {)" + keys + R"(, "frames": 3, "spacing": "proper_time"}})", {}, &malformed);
  ASSERT_TRUE(even) << even.error().message;
  EXPECT_NEAR(even->frames[1].observer.time, 5.0, 1e-9);
  struct Case {
    std::string body;
    const char* field;
  };
  const std::string untimed =
      R"("keyframes": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}, {"position": [1, 0, 0], "orientation": [0, 0, 0, 1]}])";
  for (
      const Case& c : {
          Case{
              R"({"path": {"keyframes": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1], "time": 1},
                                           {"position": [1, 0, 0], "orientation": [0, 0, 0, 1]}], "frames": 2}})",
              "path.keyframes[1].time"},
          Case{
              R"({"path": {"keyframes": [{"position": [0, 0, 0], "orientation": [0, 0, 0, 1], "time": 1},
                                           {"position": [1, 0, 0], "orientation": [0, 0, 0, 1], "time": 1}], "frames": 2}})",
              "path.keyframes[1].time"},
          Case{R"({"path": {)" + untimed + R"(, "frames": 2, "spacing": "proper_time"}})",
               "path.spacing"},
          Case{R"({"path": {)" + keys + R"(, "frames": 2, "spacing": "wall"}})", "path.spacing"},
      }) {
    auto r = parse_batch_json(c.body, {}, &malformed);
    ASSERT_FALSE(r) << c.body;
    EXPECT_EQ(r.error().field, c.field) << r.error().message;
    EXPECT_FALSE(malformed) << c.body;
  }
}

// ---------------------------------------------------------------------------------------------
// Moving bodies: scene.motions and observer.time, read, checked and resolved against a scene.

scene::Scene two_bodies() {
  // Node 0 "car" (a root) with child 1 "wheel"; node 2 "post" (a root), node 3 not in the scene.
  scene::Scene s;
  s.nodes = {{"car", -1, true, {0, 0, -5}, {0, 0, 0}},
             {"wheel", 0, true, {1, 0, -5}, {0, 0, 0}},
             {"post", -1, true, {3, 0, -5}, {0, 0, 0}},
             {"elsewhere", -1, false, {0, 0, 0}, {0, 0, 0}}};
  s.instances = {{0, glm::mat4(1.0f), 0}, {0, glm::mat4(1.0f), 1}, {0, glm::mat4(1.0f), 2}};
  return s;
}

TEST(MotionRequest, ReadsWritesAndResolves) {
  bool malformed = false;
  auto body = parse_render_json(
      R"({"scene": {"motions": [{"node": "car", "velocity": [0.6, 0, 0]}, {"node": 2, "velocity": [0, 0, 0.9]}]},
          "observer": {"time": 12.5}})",
      {}, &malformed);
  ASSERT_TRUE(body) << body.error().message;
  const RenderRequest& r = body->request;
  ASSERT_EQ(r.motions.size(), 2u);
  EXPECT_EQ(r.motions[0].node, "car");
  EXPECT_EQ(r.motions[1].node_index, 2);
  EXPECT_EQ(r.observer.time, 12.5);
  EXPECT_TRUE(validate(r));
  // Written and read back.
  auto again = parse_render_json(to_json(r), {}, &malformed);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->request.motions.size(), 2u);
  EXPECT_EQ(again->request.motions[1].velocity, glm::dvec3(0, 0, 0.9));
  EXPECT_EQ(again->request.observer.time, 12.5);
  // Children move with their body, at its origin; the rest stays.
  auto m = resolve_motion(r, two_bodies());
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->time, 12.5);
  ASSERT_EQ(m->instances.size(), 3u);
  EXPECT_EQ(m->instances[0].velocity, glm::dvec3(0.6, 0, 0));
  EXPECT_EQ(m->instances[1].velocity, glm::dvec3(0.6, 0, 0));
  EXPECT_EQ(m->instances[1].origin, glm::dvec3(0, 0, -5));
  EXPECT_EQ(m->instances[2].velocity, glm::dvec3(0, 0, 0.9));
  // Nothing moving: no per-instance motions at all.
  auto still = resolve_motion(RenderRequest{}, two_bodies());
  ASSERT_TRUE(still);
  EXPECT_FALSE(still->any());
  EXPECT_TRUE(still->instances.empty());
}

TEST(MotionRequest, EveryBadMotionNamesItsField) {
  struct Case {
    const char* body;
    const char* field;
    bool malformed;
  };
  for (const Case& c : {
           Case{R"({"scene": {"motions": [{"node": "car", "velocity": [1, 0, 0]}]}})",
                "scene.motions[0].velocity", false},
           Case{R"({"scene": {"motions": [{"node": "car", "velocity": [0.6, 0]}]}})",
                "scene.motions[0].velocity", true},
           Case{R"({"scene": {"motions": [{"node": "car"}]}})", "scene.motions[0].velocity", true},
           Case{R"({"scene": {"motions": [{"node": true, "velocity": [0, 0, 0]}]}})",
                "scene.motions[0].node", true},
           Case{R"({"scene": {"motions": [{"node": -1, "velocity": [0, 0, 0]}]}})",
                "scene.motions[0].node", false},
           Case{R"({"scene": {"motions": {"node": 0}}})", "scene.motions", true},
           Case{R"({"observer": {"time": "now"}})", "observer.time", true},
       }) {
    bool malformed = false;
    auto r = parse_render_json(c.body, {}, &malformed);
    Status st = r ? validate(r->request) : Status(r.error());
    ASSERT_FALSE(st) << c.body;
    EXPECT_EQ(st.error().field, c.field) << c.body << ": " << st.error().message;
    EXPECT_EQ(malformed, c.malformed) << c.body;
  }
  // JSON holds no infinity or NaN (1e400 is a parse error); a request made otherwise (the CLI's
  // --time) is checked all the same.
  RenderRequest timeless;
  timeless.observer.time = std::nan("");
  ASSERT_FALSE(validate(timeless));
  EXPECT_EQ(validate(timeless).error().field, "observer.time");
  EXPECT_EQ(problem_from_error(validate(timeless).error()).status, 422);
  timeless.observer.time = 2e9;  // beyond what float positions hold to metres
  EXPECT_EQ(validate(timeless).error().field, "observer.time");
  // Against the scene: a node that does not exist, is not in the scene, is named twice or
  // moves under a moving node.
  struct SceneCase {
    std::vector<MotionRequest> motions;
    const char* field;
    const char* says;
  };
  for (const SceneCase& c : {
           SceneCase{{{"bus", -1, {0.5, 0, 0}}}, "scene.motions[0].node", "no node"},
           SceneCase{{{"", 9, {0.5, 0, 0}}}, "scene.motions[0].node", "does not exist"},
           SceneCase{{{"elsewhere", -1, {0.5, 0, 0}}}, "scene.motions[0].node", "not in the scene"},
           SceneCase{{{"car", -1, {0.5, 0, 0}}, {"", 0, {0.1, 0, 0}}},
                     "scene.motions[1].node",
                     "as scene.motions[0]"},
           SceneCase{{{"car", -1, {0.5, 0, 0}}, {"wheel", -1, {0, 0.1, 0}}},
                     "scene.motions[1].node",
                     "moves too"},
       }) {
    RenderRequest r;
    r.motions = c.motions;
    auto m = resolve_motion(r, two_bodies());
    ASSERT_FALSE(m) << c.field;
    EXPECT_EQ(m.error().field, c.field) << m.error().message;
    EXPECT_NE(m.error().message.find(c.says), std::string::npos) << m.error().message;
    EXPECT_EQ(problem_from_error(m.error()).status, 422);
  }
}

}  // namespace
}  // namespace terrell::api
