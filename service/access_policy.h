// Terrell service: who may use which route. With no tokens every route is open and every
// request acts as the principal "". With API tokens (--auth-tokens-file) every route but the
// health checks (/healthz, /readyz) and the viewer's page (/, /viewer, /viewer/*: static files,
// the same for everyone) needs "Authorization: Bearer <token>" naming one of them;
// /metrics is open unless it has tokens of its own (--metrics-tokens-file), so a scraper's
// token cannot render. The principal a request acts as owns what it makes (scenes, batches).
#pragma once

#include <string>

#include "renderer/core/result.h"
#include "service/bearer_tokens.h"

namespace terrell::service {

struct AccessPolicy {
  const BearerTokens* api = nullptr;      // null: the API is open
  const BearerTokens* metrics = nullptr;  // null: /metrics is open
};

struct Credentials {
  std::string principal;  // who the request acts as ("" on an open route)
};

// The principal of a request to `path` with this Authorization header value, or an
// ErrorCode::unauthorized error saying what was missing or wrong (never the token).
Result<Credentials> authenticate(const AccessPolicy& policy, const std::string& path,
                                 const std::string& authorization);

// The WWW-Authenticate value of a 401 (RFC 6750 section 3): the realm, and error="invalid_token"
// when a bearer token came and was refused (none for no credentials or another scheme's).
std::string www_authenticate(bool token_sent);

}  // namespace terrell::service
