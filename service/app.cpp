// Terrell service: HTTP routes and handlers (see app.h).
#include "service/app.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <exception>
#include <sstream>

#include <nlohmann/json.hpp>

#include "api/base64.h"
#include "api/batch_request_json.h"
#include "api/multipart.h"
#include "api/multipart_request.h"
#include "api/openapi.h"
#include "api/problem.h"
#include "api/render_request_json.h"
#include "api/timings_json.h"
#include "renderer/core/clock.h"
#include "renderer/pipeline/renderer.h"
#include "service/allocator.h"
#include "service/path_segments.h"
#include "service/viewer_assets.h"

namespace terrell::service {

namespace {

using json = nlohmann::ordered_json;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The media type of a Content-Type header, lower-case, without parameters.
std::string media_type(const std::string& content_type) {
  std::string t = lower(content_type.substr(0, content_type.find(';')));
  t.erase(0, t.find_first_not_of(" \t"));
  t.erase(t.find_last_not_of(" \t") + 1);
  return t;
}

HttpResponse json_response(int status, const json& body) {
  HttpResponse r;
  r.status = status;
  r.set("Content-Type", "application/json");
  r.body = body.dump();
  return r;
}

// The stages as api::timings_to_json writes them, plus the service's own two.
json timings_object(const pipeline::StageTimings& t, double queue_ms, double scene_load_ms) {
  json j = api::timings_to_json(t);
  j["queue"] = queue_ms;
  j["scene_load"] = scene_load_ms;
  return j;
}

// The stages as Server-Timing metrics; with `tiles`, a metric "tiles" whose description counts
// the atlas tiles rendered and reused.
std::string server_timing(const pipeline::StageTimings& t, double queue_ms, double scene_load_ms,
                          const pipeline::TileCounts* tiles = nullptr) {
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << "faces_render;dur=" << t.faces_render
    << ", faces_transfer;dur=" << t.faces_transfer << ", sphere;dur=" << t.sphere
    << ", readback;dur=" << t.readback << ", encode;dur=" << t.encode << ", total;dur=" << t.total
    << ", queue;dur=" << queue_ms << ", scene_load;dur=" << scene_load_ms;
  if (tiles != nullptr) {
    s << ", tiles;desc=\"" << tiles->rendered << " rendered, " << tiles->reused << " reused"
      << (tiles->sky_cache ? "" : ", no sky cache") << "\"";
  }
  return s.str();
}

json scene_summary(const StoredScene& s) {
  json j;
  j["id"] = s.id;
  j["bytes"] = s.scene->stats.bytes;
  j["nodes"] = s.scene->stats.nodes;
  j["meshes"] = s.scene->stats.meshes;
  j["triangles"] = s.scene->stats.triangles;
  j["materials"] = s.scene->stats.materials;
  j["textures"] = s.scene->stats.textures;
  j["memory_bytes"] = s.bytes;
  return j;
}

// A batch's status as GET /v1/batches/{id} and the list show it.
json batch_status_json(const BatchStatus& st) {
  json j;
  j["id"] = st.id;
  j["state"] = to_string(st.state);
  j["frames_done"] = st.frames_done;
  j["frames_total"] = st.frames_total;
  j["timings"] = timings_object(st.totals, 0.0, 0.0);
  j["timings"].erase("queue");
  j["timings"].erase("scene_load");
  j["tiles"] = api::tiles_to_json(st.tiles);
  if (!st.error.empty()) j["error"] = st.error;
  return j;
}

// The most scenes or batches a list answer holds.
constexpr std::size_t kListLimit = 100;

// A page of the viewer: its own origin only, no inline script or style, never framed.
HttpResponse viewer_response(const ViewerAsset& asset) {
  HttpResponse r;
  r.set("Content-Type", asset.content_type);
  r.set("Content-Security-Policy",
        "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "
        "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'");
  r.set("X-Content-Type-Options", "nosniff");
  r.set("Referrer-Policy", "no-referrer");
  r.set("Cache-Control", "no-cache");
  r.body = std::string(asset.body);
  return r;
}

// The answer to a method the resource does not take: OPTIONS gets 204 with what it allows
// (GET implies HEAD; OPTIONS itself is always allowed), anything else 405 with Allow.
HttpResponse refuse_method(const std::string& method, std::string allow) {
  if (allow.rfind("GET", 0) == 0) allow.insert(3, ", HEAD");
  allow += ", OPTIONS";
  HttpResponse r;
  r.set("Allow", allow);
  if (method == "OPTIONS") {
    r.status = 204;
    return r;
  }
  r.status = 405;
  r.set("Content-Type", "application/problem+json");
  r.body = api::to_json(
      api::make_problem(405, "Method Not Allowed", "this resource allows " + allow, "method"));
  return r;
}

}  // namespace

HttpResponse problem_response(const Error& error, bool malformed) {
  const api::Problem p = api::problem_from_error(error, malformed);
  HttpResponse r;
  r.status = p.status;
  r.set("Content-Type", "application/problem+json");
  if (p.retry_after_s > 0) r.set("Retry-After", std::to_string(p.retry_after_s));
  r.body = api::to_json(p);
  return r;
}

App::App(const ServiceConfig& config, FrameRenderer& renderer, Readiness& readiness,
         SceneStore& scenes, BatchManager* batches, Metrics& metrics, std::string batches_error,
         const MemoryBudget* memory, AccessPolicy access)
    : config_(config),
      renderer_(renderer),
      readiness_(readiness),
      scenes_(scenes),
      batches_(batches),
      metrics_(metrics),
      batches_error_(std::move(batches_error)),
      memory_(memory),
      access_(access) {}

std::optional<HttpResponse> App::refuse_unauthorized(const HttpRequest& request,
                                                     std::string* principal) const {
  const std::string authorization = request.header("authorization");
  auto who = authenticate(access_, request.path, authorization);
  if (who) {
    *principal = who->principal;
    return std::nullopt;
  }
  HttpResponse r = problem_response(who.error());
  r.set("WWW-Authenticate", www_authenticate(bearer_token(authorization).has_value()));
  return r;
}

HttpResponse App::handle(const HttpRequest& request) {
  std::string route_name = "unmatched";
  HttpResponse r;
  try {
    std::string who;
    if (request.principal) {
      who = *request.principal;
    } else if (auto refused = refuse_unauthorized(request, &who)) {
      metrics_.count_request(request.method, "unauthorized", refused->status);
      return *refused;
    }
    r = route(request, who, &route_name);
  } catch (const std::exception& e) {
    r = problem_response(
        make_error(ErrorCode::internal, std::string("internal error: ") + e.what()));
  } catch (...) {
    r = problem_response(make_error(ErrorCode::internal, "internal error"));
  }
  if (r.status == 503 || r.status == 429) {
    if (r.header("Retry-After").empty())
      r.set("Retry-After", std::to_string(config_.retry_after_s));
  }
  metrics_.count_request(request.method, route_name, r.status);
  return r;
}

HttpResponse App::handle_rejected(const HttpRequest& request, HttpResponse response) {
  metrics_.count_request(request.method, "rejected", response.status);
  return response;
}

HttpResponse App::route(const HttpRequest& req, const std::string& who, std::string* name) {
  const auto seg = path_segments(req.path);
  // HEAD is GET without the body (the server leaves it out); every resource answers OPTIONS.
  const std::string m = req.method == "HEAD" ? std::string("GET") : req.method;
  const auto method_not_allowed = [&](const char* allow) {
    return refuse_method(req.method, allow);
  };
  auto only = [&](const char* method, const char* route_name) {
    *name = route_name;
    return m == method;
  };
  if (is_viewer_path(seg)) {
    if (const ViewerAsset* asset = viewer_asset(seg)) {
      if (!only("GET", seg.size() <= 1 ? "/viewer" : "/viewer/{asset}"))
        return method_not_allowed("GET");
      return viewer_response(*asset);
    }
  }
  if (seg.size() == 1 && seg[0] == "healthz") {
    if (!only("GET", "/healthz")) return method_not_allowed("GET");
    return json_response(200, json{{"status", "alive"}});
  }
  if (seg.size() == 1 && seg[0] == "readyz") {
    if (!only("GET", "/readyz")) return method_not_allowed("GET");
    return ready();
  }
  if (seg.size() == 1 && seg[0] == "metrics") {
    if (!only("GET", "/metrics")) return method_not_allowed("GET");
    metrics_.set_queue_depth(readiness_.queue_depth());
    metrics_.set_busy_workers(readiness_.busy_workers());
    metrics_.set_scene_cache_bytes(static_cast<double>(scenes_.bytes()));
    if (batches_ != nullptr) {
      metrics_.set_batches_pending(static_cast<double>(batches_->batches_pending()));
      metrics_.set_batch_disk_bytes(static_cast<double>(batches_->disk_bytes()));
    }
    metrics_.set_gl_objects(static_cast<double>(pipeline::live_gl_objects()));
    metrics_.set_gpu_scene_cache_bytes(readiness_.gpu_scene_bytes());
    metrics_.set_memory_held(static_cast<double>(process_rss_bytes()),
                             readiness_.contexts_recycled());
    const context::ContextInfo gl = readiness_.context_info();
    metrics_.set_build_info({{"version", TERRELL_VERSION},
                             {"mesa", gl.mesa},
                             {"gl_renderer", gl.renderer},
                             {"backend", gl.backend}});
    if (memory_ != nullptr) {
      metrics_.set_memory_budget(
          static_cast<double>(memory_->used()), static_cast<double>(memory_->peak()),
          static_cast<double>(memory_->limit()), static_cast<double>(memory_->refusals()));
    }
    HttpResponse r;
    r.set("Content-Type", "text/plain; version=0.0.4");
    r.body = metrics_.text();
    return r;
  }
  if (seg.size() >= 2 && seg[0] == "v1") {
    if (seg.size() == 2 && seg[1] == "render") {
      if (!only("POST", "/v1/render")) return method_not_allowed("POST");
      return post_render(req, who);
    }
    if (seg.size() == 2 && seg[1] == "info") {
      if (!only("GET", "/v1/info")) return method_not_allowed("GET");
      return info();
    }
    if (seg.size() == 2 && seg[1] == "openapi.yaml") {
      if (!only("GET", "/v1/openapi.yaml")) return method_not_allowed("GET");
      HttpResponse r;
      r.set("Content-Type", "application/yaml");
      r.body = api::openapi_yaml();
      return r;
    }
    if (seg[1] == "scenes") {
      if (seg.size() == 2) {
        *name = "/v1/scenes";
        if (m == "GET") return list_scenes(who);
        if (m == "POST") return post_scene(req, who);
        return method_not_allowed("GET, POST");
      }
      if (seg.size() == 3) {
        *name = "/v1/scenes/{id}";
        if (m == "GET") return get_scene(seg[2], who);
        if (m == "DELETE") return delete_scene(seg[2], who);
        return method_not_allowed("GET, DELETE");
      }
    }
    if (seg[1] == "batches") {
      if (seg.size() == 2) {
        *name = "/v1/batches";
        if (m == "GET") return list_batches(who);
        if (m == "POST") return post_batch(req, who);
        return method_not_allowed("GET, POST");
      }
      if (seg.size() == 3) {
        *name = "/v1/batches/{id}";
        if (m == "GET") return get_batch(seg[2], who);
        if (m == "DELETE") return delete_batch(seg[2], who);
        return method_not_allowed("GET, DELETE");
      }
      if (seg.size() == 4 && seg[3] == "archive") {
        if (!only("GET", "/v1/batches/{id}/archive")) return method_not_allowed("GET");
        return get_batch_archive(seg[2], who);
      }
      if (seg.size() == 5 && seg[3] == "frames") {
        if (!only("GET", "/v1/batches/{id}/frames/{n}")) return method_not_allowed("GET");
        return get_batch_frame(seg[2], seg[4], who);
      }
    }
  }
  return problem_response(make_error(ErrorCode::not_found, "no such resource: " + req.path));
}

HttpResponse App::ready() {
  if (!readiness_.ready()) {
    return problem_response(make_error(ErrorCode::unavailable, "not ready: " + readiness_.why()));
  }
  return json_response(200, json{{"status", "ready"}});
}

HttpResponse App::info() {
  json j;
  j["service"] = "terrell";
  j["version"] = TERRELL_VERSION;
  j["renderer"] = json::parse(readiness_.info_json());
  j["ready"] = readiness_.ready();
  if (!readiness_.ready()) j["not_ready_reason"] = readiness_.why();
  j["methods"] = {"sphere", "cubemap", "exact", "polygon", "plain"};
  j["formats"] = {"png", "exr"};
  json l;
  l["max_body_bytes"] = config_.max_body_bytes;
  l["max_image_dimension"] = config_.limits.max_image_dimension;
  l["max_image_pixels"] = config_.limits.max_image_pixels;
  l["max_face_size"] = config_.limits.max_face_size;
  l["max_tessellation"] = config_.limits.max_tessellation;
  l["max_frames_per_batch"] = config_.json.max_frames;
  l["max_json_depth"] = config_.json.max_depth;
  l["max_scene_bytes"] = config_.json.max_scene_bytes;
  l["max_batches_queued"] = config_.batch.max_batches_queued;
  l["batch_ttl_s"] = config_.batch.ttl_s;
  l["max_disk_bytes"] = config_.batch.max_disk_bytes;
  l["min_free_bytes"] = config_.batch.min_free_bytes;
  l["scene_cache_bytes"] = config_.scene_cache_bytes;
  l["request_timeout_ms"] = config_.request_timeout_ms;
  l["queue_capacity"] = config_.queue_capacity;
  l["memory_budget_bytes"] = config_.memory_budget_bytes;
  l["gpu_cache_bytes_per_worker"] = config_.gpu_cache_bytes;
  l["sky_cache_bytes_per_worker"] = config_.sky_cache_bytes;
  l["max_concurrent_loads"] = config_.max_concurrent_loads;
  l["http_threads"] = config_.http_threads;
  l["header_timeout_ms"] = config_.header_timeout_ms;
  l["max_requests_per_client"] = config_.max_requests_per_client;
  l["keep_alive_timeout_ms"] = config_.keep_alive_timeout_ms;
  l["keep_idle_memory"] = config_.keep_idle_memory;
  l["recycle_rss_bytes"] = config_.recycle_rss_bytes;
  l["max_requests_per_connection"] = config_.max_requests_per_connection;
  l["drain_timeout_ms"] = config_.drain_timeout_ms;
  const scene::LoadLimits& s = config_.scene_limits;
  l["scene"] = {{"max_total_bytes", s.max_total_bytes},
                {"max_nodes", s.max_nodes},
                {"max_node_depth", s.max_node_depth},
                {"max_primitives", s.max_primitives},
                {"max_vertices", s.max_vertices},
                {"max_triangles", s.max_triangles},
                {"max_texture_dimension", s.max_texture_dimension},
                {"max_decoded_texture_bytes", s.max_decoded_texture_bytes}};
  j["limits"] = l;
  j["batches"] = batches_ != nullptr ? json("enabled") : json("disabled: " + batches_error_);
  j["auth"] = {{"api", access_.api != nullptr ? "bearer" : "open"},
               {"metrics", access_.metrics != nullptr ? "bearer" : "open"}};
  return json_response(200, j);
}

namespace {

// Parses a render or batch body of either content type.
template <class Body, class FromJson, class FromParts>
Result<Body> parse_body(const HttpRequest& req, const api::JsonLimits& limits, bool* malformed,
                        FromJson from_json, FromParts from_parts) {
  const std::string type = media_type(req.header("content-type"));
  // curl -d sends application/x-www-form-urlencoded: accept it when the body is a JSON object.
  const bool json_like =
      type.empty() || type == "application/json" ||
      (type == "application/x-www-form-urlencoded" && !req.body.empty() && req.body[0] == '{');
  if (json_like)
    return from_json(req.body.empty() ? std::string("{}") : req.body, limits, malformed);
  if (type == "multipart/form-data") {
    auto parts = api::parse_multipart(req.header("content-type"), req.body);
    if (!parts) {
      *malformed = true;
      return parts.error();
    }
    return from_parts(*parts, limits, malformed);
  }
  return make_error(
      ErrorCode::unsupported_media,
      "Content-Type '" + type + "' is not supported; use application/json or multipart/form-data",
      "Content-Type");
}

}  // namespace

HttpResponse App::post_render(const HttpRequest& req, const std::string& who) {
  const auto t_start = Clock::now();
  double scene_load_ms = 0.0;
  // A refused render says how long it took too (what was spent before the refusal).
  const auto refused = [&](HttpResponse r) {
    std::ostringstream t;
    t.precision(3);
    t << std::fixed << "total;dur=" << ms_since(t_start) << ", scene_load;dur=" << scene_load_ms;
    r.set("Server-Timing", t.str());
    return r;
  };
  bool malformed = false;
  auto body = parse_body<api::RenderBody>(req, config_.json, &malformed, api::parse_render_json,
                                          api::render_body_from_parts);
  if (!body) return refused(problem_response(body.error(), malformed));
  if (auto st = api::validate(body->request, config_.limits); !st)
    return refused(problem_response(st.error()));
  // One deadline for the whole request: loading the scene counts against it too.
  const auto deadline = t_start + std::chrono::milliseconds(config_.request_timeout_ms);
  const auto t_scene = Clock::now();
  RenderTask task;
  auto s = scenes_.load(body->scene, &task.scene_key, StopToken{deadline, nullptr}, who);
  scene_load_ms = ms_since(t_scene);
  if (!s) return refused(problem_response(s.error()));
  task.scene = *s;
  task.request = body->request;
  task.deadline = deadline;
  auto result = renderer_.render(task);
  if (!result) return refused(problem_response(result.error()));
  const RenderOutput& out = result->output;
  metrics_.observe_render(out.timings, result->queue_ms, scene_load_ms);

  HttpResponse r;
  r.set("Server-Timing", server_timing(out.timings, result->queue_ms, scene_load_ms, &out.tiles));
  if (lower(req.header("accept")).find("application/json") != std::string::npos) {
    json j;
    j["format"] = api::to_string(out.format);
    j["content_type"] = api::content_type(out.format);
    j["width"] = out.view.width;
    j["height"] = out.view.height;
    j["timings"] = timings_object(out.timings, result->queue_ms, scene_load_ms);
    j["view"] = {{"position", {out.view.position.x, out.view.position.y, out.view.position.z}},
                 {"orientation",
                  {out.view.orientation.x, out.view.orientation.y, out.view.orientation.z,
                   out.view.orientation.w}},
                 {"velocity", {out.view.velocity.x, out.view.velocity.y, out.view.velocity.z}},
                 {"fov_y", out.view.fov_y * 180.0 / 3.14159265358979323846}};
    j["face_size"] = out.face_size;
    j["tessellation"] = out.tessellation;
    j["tiles"] = api::tiles_to_json(out.tiles);
    j["scene"] = task.scene_key;
    j["image_base64"] = api::encode_base64(out.bytes);
    r.set("Content-Type", "application/json");
    r.body = j.dump();
    return r;
  }
  r.set("Content-Type", api::content_type(out.format));
  r.body.assign(out.bytes.begin(), out.bytes.end());
  return r;
}

HttpResponse App::post_scene(const HttpRequest& req, const std::string& who) {
  bool malformed = false;
  const std::string type = media_type(req.header("content-type"));
  Result<api::SceneSpec> spec = make_error(ErrorCode::internal, "unparsed");
  if (type.empty() || type == "application/json") {
    spec = api::parse_scene_json(req.body, config_.json, &malformed);
  } else if (type == "multipart/form-data") {
    auto parts = api::parse_multipart(req.header("content-type"), req.body);
    if (!parts) return problem_response(parts.error(), true);
    spec = api::scene_from_parts(*parts);
  } else {
    return problem_response(make_error(ErrorCode::unsupported_media,
                                       "Content-Type '" + type +
                                           "' is not supported; use application/json or "
                                           "multipart/form-data",
                                       "Content-Type"));
  }
  if (!spec) return problem_response(spec.error(), malformed);
  const auto deadline = Clock::now() + std::chrono::milliseconds(config_.request_timeout_ms);
  auto stored = scenes_.put(*spec, StopToken{deadline, nullptr}, who);
  if (!stored) return problem_response(stored.error());
  HttpResponse r = json_response(stored->created ? 201 : 200, scene_summary(*stored));
  r.set("Location", "/v1/scenes/" + stored->id);
  return r;
}

HttpResponse App::get_scene(const std::string& id, const std::string& who) {
  auto s = scenes_.get(id, who);
  if (!s) return problem_response(s.error());
  return json_response(200, scene_summary(*s));
}

HttpResponse App::list_scenes(const std::string& who) {
  json list = json::array();
  for (const StoredScene& s : scenes_.list(who, kListLimit)) list.push_back(scene_summary(s));
  return json_response(200, json{{"scenes", list}});
}

HttpResponse App::delete_scene(const std::string& id, const std::string& who) {
  if (!scenes_.erase(id, who))
    return problem_response(make_error(ErrorCode::not_found, "no scene with id '" + id + "'"));
  HttpResponse r;
  r.status = 204;
  return r;
}

HttpResponse App::post_batch(const HttpRequest& req, const std::string& who) {
  if (batches_ == nullptr) {
    return problem_response(
        make_error(ErrorCode::unavailable, "batches are disabled: " + batches_error_));
  }
  bool malformed = false;
  auto body = parse_body<api::BatchBody>(req, config_.json, &malformed, api::parse_batch_json,
                                         api::batch_body_from_parts);
  if (!body) return problem_response(body.error(), malformed);
  for (std::size_t i = 0; i < body->frames.size(); ++i) {
    if (auto st = api::validate(body->frames[i], config_.limits); !st) {
      Error e = st.error();
      e.field = "frames[" + std::to_string(i) + "]." + e.field;
      e.message = "frames[" + std::to_string(i) + "]: " + e.message;
      return problem_response(e);
    }
  }
  // The scene must load before the batch is accepted, and every frame's view must resolve in
  // it (a look_at on the position, an up along the view): errors belong to this request.
  std::string key;
  const auto deadline = Clock::now() + std::chrono::milliseconds(config_.request_timeout_ms);
  auto scene = scenes_.load(body->scene, &key, StopToken{deadline, nullptr}, who);
  if (!scene) return problem_response(scene.error());
  for (std::size_t i = 0; i < body->frames.size(); ++i) {
    if (auto view = api::resolve_view(body->frames[i], **scene); !view) {
      Error e = view.error();
      e.field = "frames[" + std::to_string(i) + "]." + e.field;
      e.message = "frames[" + std::to_string(i) + "]: " + e.message;
      return problem_response(e);
    }
  }
  auto id = batches_->create(*body, who);
  if (!id) return problem_response(id.error());
  json j;
  j["id"] = *id;
  j["state"] = "queued";
  j["frames_total"] = body->frames.size();
  HttpResponse r = json_response(202, j);
  r.set("Location", "/v1/batches/" + *id);
  return r;
}

HttpResponse App::get_batch(const std::string& id, const std::string& who) {
  if (batches_ == nullptr)
    return problem_response(
        make_error(ErrorCode::unavailable, "batches are disabled: " + batches_error_));
  auto st = own_batch(id, who);
  if (!st) return problem_response(st.error());
  return json_response(200, batch_status_json(*st));
}

HttpResponse App::list_batches(const std::string& who) {
  if (batches_ == nullptr)
    return problem_response(
        make_error(ErrorCode::unavailable, "batches are disabled: " + batches_error_));
  json list = json::array();
  for (const BatchStatus& st : batches_->list(who, kListLimit))
    list.push_back(batch_status_json(st));
  return json_response(200, json{{"batches", list}});
}

HttpResponse App::delete_batch(const std::string& id, const std::string& who) {
  if (batches_ == nullptr)
    return problem_response(
        make_error(ErrorCode::unavailable, "batches are disabled: " + batches_error_));
  if (auto own = own_batch(id, who); !own) return problem_response(own.error());
  if (auto st = batches_->remove(id); !st) return problem_response(st.error());
  HttpResponse r;
  r.status = 204;
  return r;
}

HttpResponse App::get_batch_frame(const std::string& id, const std::string& n,
                                  const std::string& who) {
  if (batches_ == nullptr)
    return problem_response(
        make_error(ErrorCode::unavailable, "batches are disabled: " + batches_error_));
  if (n.empty() || n.size() > 9 ||
      !std::all_of(n.begin(), n.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return problem_response(
        make_error(ErrorCode::not_found, "frame '" + n + "' is not a frame number"));
  }
  if (auto own = own_batch(id, who); !own) return problem_response(own.error());
  std::string type;
  auto bytes = batches_->frame(id, static_cast<std::size_t>(std::stoul(n)), &type);
  if (!bytes) return problem_response(bytes.error());
  HttpResponse r;
  r.set("Content-Type", type);
  r.body.assign(bytes->begin(), bytes->end());
  return r;
}

HttpResponse App::get_batch_archive(const std::string& id, const std::string& who) {
  if (batches_ == nullptr)
    return problem_response(
        make_error(ErrorCode::unavailable, "batches are disabled: " + batches_error_));
  if (auto own = own_batch(id, who); !own) return problem_response(own.error());
  auto parts = batches_->archive(id);
  if (!parts) return problem_response(parts.error());
  HttpResponse r;
  r.set("Content-Type", "application/x-tar");
  r.set("Content-Disposition", "attachment; filename=\"" + id + ".tar\"");
  r.parts = std::move(*parts);
  return r;
}

Result<BatchStatus> App::own_batch(const std::string& id, const std::string& who) const {
  auto st = batches_->status(id);
  if (st && st->owner != who) {
    return make_error(ErrorCode::not_found, "no batch '" + id + "'", "id");
  }
  return st;
}

}  // namespace terrell::service
