// Terrell api tests: multipart/form-data framing (parse_multipart) and the multipart render,
// batch and scene-upload bodies built from its parts. GL-free.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "api/multipart.h"
#include "api/multipart_request.h"

namespace terrell::api {
namespace {

const std::string kType = "multipart/form-data; boundary=XyZzY";

std::vector<std::uint8_t> bytes_of(const std::string& s) {
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

// Binary content with CRLFs, NULs, a partial delimiter and high bytes in it.
std::string binary_payload() {
  std::string s;
  s.push_back('\0');
  s += "\x01\r\n\r\n--XyZz\r\n-";
  s.push_back('\xff');
  s.push_back('\0');
  s += "\r\n--XyZ";
  s.push_back('\x80');
  s += "\r\n";
  return s;
}

std::string three_parts() {
  return "--XyZzY\r\n"
         "Content-Disposition: form-data; name=\"request\"\r\n"
         "Content-Type: application/json\r\n"
         "\r\n"
         "{\"image\": {\"width\": 64}}\r\n"
         "--XyZzY\r\n"
         "content-disposition: form-data; name=\"scene\"; filename=\"box.gltf\"\r\n"
         "Content-Type: model/gltf+json\r\n"
         "\r\n"
         "{\"asset\": {\"version\": \"2.0\"}}\r\n"
         "--XyZzY\r\n"
         "Content-Disposition: form-data; name=\"buffer\"; filename=\"box.bin\"\r\n"
         "Content-Type: application/octet-stream\r\n"
         "\r\n" +
         binary_payload() +
         "\r\n"
         "--XyZzY--\r\n";
}

Part file_part(const std::string& name, const std::string& filename, const std::string& content) {
  Part p;
  p.name = name;
  p.filename = filename;
  p.bytes = bytes_of(content);
  return p;
}

Part field_part(const std::string& name, const std::string& content) {
  return file_part(name, "", content);
}

TEST(Multipart, ThreeParts) {
  auto parts = parse_multipart(kType, three_parts());
  ASSERT_TRUE(parts) << parts.error().message;
  ASSERT_EQ(parts->size(), 3u);
  const Part& a = (*parts)[0];
  EXPECT_EQ(a.name, "request");
  EXPECT_EQ(a.filename, "");
  EXPECT_EQ(a.content_type, "application/json");
  EXPECT_EQ(a.bytes, bytes_of("{\"image\": {\"width\": 64}}"));
  const Part& b = (*parts)[1];
  EXPECT_EQ(b.name, "scene");
  EXPECT_EQ(b.filename, "box.gltf");
  EXPECT_EQ(b.content_type, "model/gltf+json");
  const Part& c = (*parts)[2];
  EXPECT_EQ(c.filename, "box.bin");
  EXPECT_EQ(c.bytes, bytes_of(binary_payload()));
  EXPECT_EQ(c.bytes.size(), binary_payload().size());
}

TEST(Multipart, QuotedBoundaryPreambleAndEpilogue) {
  const std::string body =
      "This is the preamble.\r\n"
      "--a b:c'd\r\n"
      "Content-Disposition: form-data; name=\"x\"\r\n"
      "\r\n"
      "one\r\n"
      "--a b:c'd   \r\n"  // transport padding
      "Content-Disposition: form-data; filename=\"semi;colon \\\"q\\\".glb\"; name=y\r\n"
      "\r\n"
      "\r\n"
      "--a b:c'd--\r\n"
      "epilogue --a b:c'd junk";
  auto parts = parse_multipart("Multipart/Form-Data ; charset=utf-8; BOUNDARY=\"a b:c'd\"", body);
  ASSERT_TRUE(parts) << parts.error().message;
  ASSERT_EQ(parts->size(), 2u);
  EXPECT_EQ((*parts)[0].name, "x");
  EXPECT_EQ((*parts)[0].bytes, bytes_of("one"));
  EXPECT_EQ((*parts)[1].name, "y");
  EXPECT_EQ((*parts)[1].filename, "semi;colon \"q\".glb");
  EXPECT_TRUE((*parts)[1].bytes.empty());
}

TEST(Multipart, NoPartsAtAll) {
  auto parts = parse_multipart(kType, "--XyZzY--\r\n");
  ASSERT_TRUE(parts) << parts.error().message;
  EXPECT_TRUE(parts->empty());
}

TEST(Multipart, MissingFinalBoundary) {
  std::string body = three_parts();
  body.resize(body.size() - std::string("--XyZzY--\r\n").size());
  auto parts = parse_multipart(kType, body);
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::invalid_argument);
  EXPECT_NE(parts.error().message.find("truncated"), std::string::npos) << parts.error().message;

  // Ends right after a delimiter line.
  parts = parse_multipart(
      kType, "--XyZzY\r\nContent-Disposition: form-data; name=\"a\"\r\n\r\nx\r\n--XyZzY");
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::invalid_argument);
}

TEST(Multipart, EveryTruncationFailsCleanly) {
  const std::string body = three_parts();
  for (std::size_t n = 0; n + 1 < body.size(); ++n) {
    // The close delimiter's own CRLF is optional: the body is complete from there on.
    const bool complete = n >= body.size() - 2;
    auto parts = parse_multipart(kType, body.substr(0, n));
    EXPECT_EQ(parts.has_value(), complete) << "prefix of " << n << " bytes";
    if (!parts) {
      EXPECT_EQ(parts.error().code, ErrorCode::invalid_argument) << n;
    }
  }
}

TEST(Multipart, MissingBoundaryParameter) {
  for (const char* type :
       {"multipart/form-data", "multipart/form-data; charset=utf-8",
        "multipart/form-data; boundary=", "multipart/form-data; boundary=\"\""}) {
    auto parts = parse_multipart(type, three_parts());
    ASSERT_FALSE(parts) << type;
    EXPECT_EQ(parts.error().code, ErrorCode::invalid_argument) << type;
    EXPECT_NE(parts.error().message.find("boundary"), std::string::npos) << parts.error().message;
  }
  auto parts = parse_multipart("multipart/form-data; boundary=\"XyZzY", three_parts());
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::invalid_argument);
  parts = parse_multipart("multipart/form-data; boundary=" + std::string(71, 'a'), three_parts());
  ASSERT_FALSE(parts);
}

TEST(Multipart, NotMultipartIsUnsupportedMedia) {
  auto parts = parse_multipart("application/json", "{}");
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::unsupported_media);
  parts = parse_multipart("multipart/mixed; boundary=XyZzY", three_parts());
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::unsupported_media);
}

TEST(Multipart, PartWithoutContentDisposition) {
  const std::string with_headers =
      "--XyZzY\r\nContent-Type: text/plain\r\n\r\nhello\r\n--XyZzY--\r\n";
  auto parts = parse_multipart(kType, with_headers);
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::invalid_argument);
  EXPECT_NE(parts.error().message.find("Content-Disposition"), std::string::npos);

  const std::string no_headers = "--XyZzY\r\n\r\nhello\r\n--XyZzY--\r\n";
  parts = parse_multipart(kType, no_headers);
  ASSERT_FALSE(parts);
  EXPECT_NE(parts.error().message.find("Content-Disposition"), std::string::npos);

  const std::string no_name = "--XyZzY\r\nContent-Disposition: form-data\r\n\r\nx\r\n--XyZzY--\r\n";
  EXPECT_FALSE(parse_multipart(kType, no_name));
  const std::string attachment =
      "--XyZzY\r\nContent-Disposition: attachment; name=\"a\"\r\n\r\nx\r\n--XyZzY--\r\n";
  EXPECT_FALSE(parse_multipart(kType, attachment));
  const std::string bad_header = "--XyZzY\r\nnonsense\r\n\r\nx\r\n--XyZzY--\r\n";
  EXPECT_FALSE(parse_multipart(kType, bad_header));
}

TEST(Multipart, BadFraming) {
  // No delimiter anywhere.
  EXPECT_FALSE(parse_multipart(kType, "hello"));
  EXPECT_FALSE(parse_multipart(kType, ""));
  // Junk after a delimiter on its line.
  EXPECT_FALSE(parse_multipart(
      kType, "--XyZzYjunk\r\nContent-Disposition: form-data; name=\"a\"\r\n\r\nx\r\n--XyZzY--"));
  // Headers that never end.
  EXPECT_FALSE(parse_multipart(kType, "--XyZzY\r\nContent-Disposition: form-data; name=\"a\"\r\n"));
}

TEST(Multipart, MaxParts) {
  auto parts = parse_multipart(kType, three_parts(), 2);
  ASSERT_FALSE(parts);
  EXPECT_EQ(parts.error().code, ErrorCode::limit_exceeded);
  EXPECT_TRUE(parse_multipart(kType, three_parts(), 3));
}

// ---------------------------------------------------------------------------------------------
// Parts -> bodies.

TEST(MultipartBodies, RenderWithSceneFiles) {
  auto parts = parse_multipart(kType, three_parts());
  ASSERT_TRUE(parts);
  bool malformed = true;
  auto r = render_body_from_parts(*parts, {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(r->request.image.width, 64);
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::files);
  EXPECT_EQ(r->scene.main_file, "box.gltf");
  ASSERT_EQ(r->scene.files.size(), 2u);
  EXPECT_EQ(r->scene.files.at("box.bin"), bytes_of(binary_payload()));
}

TEST(MultipartBodies, RenderDefaultsAndBuiltin) {
  bool malformed = true;
  auto r = render_body_from_parts({}, {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::builtin);
  EXPECT_EQ(r->request.image.width, 512);

  r = render_body_from_parts({field_part("request", R"({"observer": {"velocity": [0, 0, -0.5]}})")},
                             {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->scene.kind, SceneSpec::Kind::builtin);
  EXPECT_EQ(r->request.observer.velocity.z, -0.5);

  // A .glb alone; subfolder names are kept as given (the loader resolves URIs).
  r = render_body_from_parts(
      {file_part("scene", "Model.GLB", "glTF"), file_part("tex", "textures/a.png", "png")}, {},
      &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->scene.main_file, "Model.GLB");
  EXPECT_EQ(r->scene.files.count("textures/a.png"), 1u);
}

TEST(MultipartBodies, RenderErrors) {
  bool malformed = false;
  // "scene" in the request part may hold only "background".
  auto r = render_body_from_parts(
      {field_part("request", R"({"scene": {"id": "sha256:00"}})"), file_part("s", "a.glb", "x")},
      {}, &malformed);
  ASSERT_FALSE(r);
  EXPECT_TRUE(malformed);
  EXPECT_EQ(r.error().field, "scene.id");
  r = render_body_from_parts(
      {field_part("request", R"({"scene": {}})"), file_part("s", "a.glb", "x")}, {}, &malformed);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().field, "scene");

  // An unknown non-file part is named.
  malformed = false;
  r = render_body_from_parts({field_part("colour", "red")}, {}, &malformed);
  ASSERT_FALSE(r);
  EXPECT_TRUE(malformed);
  EXPECT_EQ(r.error().field, "colour");
  EXPECT_NE(r.error().message.find("colour"), std::string::npos);

  // Several main files, none, a file twice, two request parts.
  r = render_body_from_parts({file_part("a", "a.gltf", "{}"), file_part("b", "b.glb", "x")}, {},
                             &malformed);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  r = render_body_from_parts({file_part("a", "a.bin", "x")}, {}, &malformed);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  r = render_body_from_parts({file_part("a", "a.glb", "x"), file_part("b", "a.glb", "y")}, {},
                             &malformed);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  r = render_body_from_parts({field_part("request", "{}"), field_part("request", "{}")}, {},
                             &malformed);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);

  // The request JSON's own errors keep their path and flag.
  r = render_body_from_parts({field_part("request", R"({"image": {"format": "gif"}})")}, {},
                             &malformed);
  ASSERT_FALSE(r);
  EXPECT_FALSE(malformed);
  EXPECT_EQ(r.error().field, "image.format");
  r = render_body_from_parts({field_part("request", R"({"image": )")}, {}, &malformed);
  ASSERT_FALSE(r);
  EXPECT_TRUE(malformed);

  // Scene files over the byte limit.
  JsonLimits limits;
  limits.max_scene_bytes = 4;
  r = render_body_from_parts({file_part("a", "a.glb", "12345")}, limits, &malformed);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::too_large);
}

TEST(MultipartBodies, Batch) {
  const std::string json_text = R"({"frames": [{}, {"image": {"width": 8}}]})";
  bool malformed = true;
  auto b = batch_body_from_parts({field_part("request", json_text), file_part("s", "s.glb", "g")},
                                 {}, &malformed);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_FALSE(malformed);
  EXPECT_EQ(b->frames.size(), 2u);
  EXPECT_EQ(b->frames[1].image.width, 8);
  EXPECT_EQ(b->scene.kind, SceneSpec::Kind::files);
  EXPECT_EQ(b->scene.main_file, "s.glb");
  EXPECT_EQ(b->source_json, json_text);

  // The request part is required; "scene" is not allowed in it.
  b = batch_body_from_parts({file_part("s", "s.glb", "g")}, {}, &malformed);
  ASSERT_FALSE(b);
  EXPECT_TRUE(malformed);
  EXPECT_EQ(b.error().field, "request");
  b = batch_body_from_parts({field_part("request", R"({"scene": {}, "frames": [{}]})")}, {},
                            &malformed);
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().field, "scene");
  JsonLimits limits;
  limits.max_frames = 1;
  b = batch_body_from_parts({field_part("request", json_text)}, limits, &malformed);
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().code, ErrorCode::limit_exceeded);
  EXPECT_FALSE(malformed);
}

TEST(MultipartBodies, SceneUpload) {
  auto s = scene_from_parts({file_part("scene", "a.gltf", "{}"), file_part("b", "a.bin", "xyz")});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->kind, SceneSpec::Kind::files);
  EXPECT_EQ(s->main_file, "a.gltf");
  EXPECT_EQ(s->files.size(), 2u);

  s = scene_from_parts({});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::invalid_argument);
  s = scene_from_parts({field_part("request", "{}")});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::invalid_argument);
  s = scene_from_parts({file_part("x", "a.bin", "x")});
  ASSERT_FALSE(s);
}

TEST(MultipartBodies, BackgroundEnvironmentFromAPart) {
  bool malformed = true;
  auto r = render_body_from_parts(
      {field_part("request", R"({"scene": {"background": {"environment": "sky.png"}}})"),
       file_part("s", "a.glb", "x"), file_part("e", "sky.png", "PNGDATA")},
      {}, &malformed);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(malformed);
  const auto& bg = r->request.background;
  EXPECT_EQ(bg.kind, terrell::pipeline::Background::Kind::environment);
  ASSERT_TRUE(bg.environment);
  EXPECT_EQ(std::string(bg.environment->begin(), bg.environment->end()), "PNGDATA");
  // A name that no part carries is left for validate() to name.
  auto missing = render_body_from_parts(
      {field_part("request", R"({"scene": {"background": {"environment": "nope.png"}}})"),
       file_part("s", "a.glb", "x")},
      {}, &malformed);
  ASSERT_TRUE(missing);
  const auto st = validate(missing->request);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().field, "scene.background.environment");
}

}  // namespace
}  // namespace terrell::api
