// Terrell service: who may use which route (see access_policy.h).
#include "service/access_policy.h"

#include "service/path_segments.h"
#include "service/viewer_assets.h"

namespace terrell::service {

namespace {

const BearerTokens* tokens_for(const AccessPolicy& policy, const std::string& path) {
  const auto seg = path_segments(path);
  const std::string only = seg.size() == 1 ? seg[0] : std::string();
  if (only == "healthz" || only == "readyz") return nullptr;
  // The viewer's page and its script: the same bytes for everyone, no data of anyone's.
  if (is_viewer_path(seg)) return nullptr;
  if (only == "metrics") return policy.metrics;
  return policy.api;
}

}  // namespace

Result<Credentials> authenticate(const AccessPolicy& policy, const std::string& path,
                                 const std::string& authorization) {
  const BearerTokens* tokens = tokens_for(policy, path);
  if (tokens == nullptr) return Credentials{};
  if (authorization.empty()) {
    return make_error(ErrorCode::unauthorized,
                      "this service needs a bearer token: send Authorization: Bearer <token>",
                      "Authorization");
  }
  const auto token = bearer_token(authorization);
  if (!token) {
    return make_error(ErrorCode::unauthorized, "the Authorization header is not \"Bearer <token>\"",
                      "Authorization");
  }
  auto principal = tokens->principal(*token);
  if (!principal) {
    return make_error(ErrorCode::unauthorized, "the bearer token is not known to this service",
                      "Authorization");
  }
  return Credentials{*principal};
}

std::string www_authenticate(bool token_sent) {
  std::string v = "Bearer realm=\"terrell\"";
  if (token_sent) v += ", error=\"invalid_token\"";
  return v;
}

}  // namespace terrell::service
