# Request types, validation, request parsing (JSON, multipart), problem details, batch paths and
# the OpenAPI document. No civetweb, no GL.

# api/openapi.yaml -> a generated .cpp holding it as a raw string literal. Regenerated (at
# configure time, which a change to the YAML triggers) whenever the YAML changes.
set(TERRELL_OPENAPI_YAML ${CMAKE_CURRENT_SOURCE_DIR}/openapi.yaml)
set(TERRELL_OPENAPI_CPP ${CMAKE_CURRENT_BINARY_DIR}/openapi_yaml.cpp)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TERRELL_OPENAPI_YAML})
file(READ ${TERRELL_OPENAPI_YAML} TERRELL_OPENAPI_TEXT)
string(FIND "${TERRELL_OPENAPI_TEXT}" ")terrell_openapi\"" TERRELL_OPENAPI_DELIM_AT)
if(NOT TERRELL_OPENAPI_DELIM_AT EQUAL -1)
  message(FATAL_ERROR "api/openapi.yaml contains the raw string delimiter )terrell_openapi\"")
endif()
file(CONFIGURE OUTPUT ${TERRELL_OPENAPI_CPP} @ONLY CONTENT
"// Generated from api/openapi.yaml by api/CMakeLists.txt; do not edit.
#include \"api/openapi.h\"

namespace terrell::api {

const char* const kOpenApiYaml = R\"terrell_openapi(@TERRELL_OPENAPI_TEXT@)terrell_openapi\";

const char* openapi_yaml() { return kOpenApiYaml; }

}  // namespace terrell::api
")

add_library(terrell_api STATIC render_request.cpp problem.cpp base64.cpp
                               json_document.cpp json_reader.cpp render_request_json.cpp
                               batch_request_json.cpp multipart.cpp multipart_request.cpp
                               batch_path.cpp ${TERRELL_OPENAPI_CPP})
# GL-free: the request types name the frame's plain data (renderer/pipeline/frame.h, header
# only) and link no pipeline, context or GL (scripts/check_layers.py checks the includes).
target_link_libraries(terrell_api PUBLIC terrell_scene terrell_physics terrell_image
                      nlohmann_json::nlohmann_json)
terrell_warnings(terrell_api)
