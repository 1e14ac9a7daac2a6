# The `terrell` program: the CLI (render, info, batch) and the HTTP service (serve, civetweb).
find_package(civetweb REQUIRED)
find_package(prometheus-cpp REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CLI11 REQUIRED)
# The viewer (service/viewer/*) -> a generated .cpp holding each file as a raw string literal
# (regenerated whenever one changes: terrell_raw_string).
set(TERRELL_VIEWER_CPP ${CMAKE_CURRENT_BINARY_DIR}/viewer_files.cpp)
set(TERRELL_VIEWER_TABLE "")
foreach(f IN ITEMS index.html viewer.js viewer.css favicon.svg)
  terrell_raw_string(literal ${CMAKE_CURRENT_SOURCE_DIR}/viewer/${f} terrell_viewer)
  string(APPEND TERRELL_VIEWER_TABLE "    {\"${f}\", ${literal}},\n")
endforeach()
file(CONFIGURE OUTPUT ${TERRELL_VIEWER_CPP} @ONLY CONTENT
"// Generated from service/viewer/* by service/CMakeLists.txt; do not edit.
#include \"service/viewer_assets.h\"

namespace terrell::service {

const ViewerFile kViewerFiles[] = {
@TERRELL_VIEWER_TABLE@};
const std::size_t kViewerFileCount = sizeof(kViewerFiles) / sizeof(kViewerFiles[0]);

}  // namespace terrell::service
")

add_library(terrell_service STATIC allocator.cpp cli.cpp crash_report.cpp options.cpp
                                   output_file.cpp progress.cpp render_sequence.cpp scene_files.cpp)
target_sources(terrell_service PRIVATE access_log.cpp access_policy.cpp bearer_tokens.cpp)
target_sources(terrell_service PRIVATE app.cpp config.cpp http_server.cpp metrics.cpp render_pool.cpp
                                       memory_budget.cpp scene_store.cpp serve.cpp)
target_sources(terrell_service PRIVATE batch_manager.cpp batch_cli.cpp batch_folder.cpp
                                       batch_runner.cpp batch_spec.cpp batch_store.cpp file_io.cpp
                                       tar_stream.cpp render_job.cpp)
target_sources(terrell_service PRIVATE viewer_assets.cpp ${TERRELL_VIEWER_CPP})
# Public: what the service's headers name (the tests include them); the rest private.
target_link_libraries(terrell_service PUBLIC terrell_api terrell_pipeline terrell_context
                      terrell_scene terrell_image CLI11::CLI11 Threads::Threads
                      PRIVATE civetweb::civetweb prometheus-cpp::core OpenSSL::Crypto
                      nlohmann_json::nlohmann_json)
target_compile_definitions(terrell_service PRIVATE TERRELL_VERSION="${PROJECT_VERSION}")
terrell_warnings(terrell_service)

add_executable(terrell main.cpp)
target_link_libraries(terrell PRIVATE terrell_service)
terrell_warnings(terrell)
install(TARGETS terrell RUNTIME DESTINATION bin)
