// Terrell service: who may use which route (see access_policy.h).
#include "service/access_policy.h"

#include <algorithm>

namespace terrell::service {

namespace {

// The path as the router matches it: empty segments dropped ("//metrics/" is "/metrics").
std::string normalised(const std::string& path) {
  std::string out;
  std::size_t i = 0;
  while (i < path.size()) {
    const std::size_t j = std::min(path.find('/', i), path.size());
    if (j > i) out += "/" + path.substr(i, j - i);
    i = j + 1;
  }
  return out.empty() ? std::string("/") : out;
}

const BearerTokens* tokens_for(const AccessPolicy& policy, const std::string& path) {
  const std::string p = normalised(path);
  if (p == "/healthz" || p == "/readyz") return nullptr;
  if (p == "/metrics") return policy.metrics;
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
