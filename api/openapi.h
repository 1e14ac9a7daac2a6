// Terrell api: the v1 OpenAPI 3.1 document (api/openapi.yaml), embedded into the binary at build
// time so GET /v1/openapi.yaml serves exactly the file in the repository.
#pragma once

namespace terrell::api {

extern const char* const kOpenApiYaml;

// The document as YAML text (NUL-terminated, static storage).
const char* openapi_yaml();

}  // namespace terrell::api
