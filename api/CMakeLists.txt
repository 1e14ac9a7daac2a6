# Request types, validation, request parsing (JSON, multipart), problem details, batch paths and
# the OpenAPI document. No civetweb, no GL.

# api/openapi.yaml -> a generated .cpp holding it as a raw string literal (regenerated whenever
# the YAML changes: terrell_raw_string).
set(TERRELL_OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/openapi_yaml.cpp)
terrell_raw_string(TERRELL_OPENAPI_LITERAL ${CMAKE_CURRENT_SOURCE_DIR}/openapi.yaml terrell_openapi)
file(CONFIGURE OUTPUT ${TERRELL_OPENAPI_CPP} @ONLY CONTENT
"// Generated from api/openapi.yaml by api/CMakeLists.txt; do not edit.
#include \"api/openapi.h\"

namespace terrell::api {

const char* const kOpenApiYaml = @TERRELL_OPENAPI_LITERAL@;

const char* openapi_yaml() { return kOpenApiYaml; }

}  // namespace terrell::api
")

add_library(terrell_api STATIC render_request.cpp resolve_motion.cpp problem.cpp base64.cpp
                               json_document.cpp json_reader.cpp render_request_json.cpp
                               batch_request_json.cpp multipart.cpp multipart_request.cpp
                               batch_path.cpp ${TERRELL_OPENAPI_CPP})
# GL-free: the request types name the frame's plain data (renderer/pipeline/frame.h, header
# only) and link no pipeline, context or GL (scripts/check_layers.py checks the includes).
target_link_libraries(terrell_api PUBLIC terrell_scene terrell_physics terrell_image
                      nlohmann_json::nlohmann_json)
terrell_warnings(terrell_api)
