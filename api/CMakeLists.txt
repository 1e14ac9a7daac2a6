# Request types, validation and (later) the OpenAPI document. No civetweb, no GL calls.
add_library(terrell_api STATIC render_request.cpp render_job.cpp)
target_link_libraries(terrell_api PUBLIC terrell_pipeline terrell_scene terrell_physics terrell_image
                      PRIVATE nlohmann_json::nlohmann_json)
terrell_warnings(terrell_api)
