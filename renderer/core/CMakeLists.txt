add_library(terrell_core STATIC result.cpp)
target_include_directories(terrell_core PUBLIC ${PROJECT_SOURCE_DIR})
terrell_warnings(terrell_core)
