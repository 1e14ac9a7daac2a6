# terrell_gtest_suites(<target> [TIMEOUT s] [RUN_SERIAL]): one ctest test per GoogleTest suite
# of <target>, named as the suite and running `<target> --gtest_filter=<Suite>.*`, found after
# each build of it by listing the executable's tests (list_gtest_suites.cmake).
#
# Why not one test per test (gtest_discover_tests): each of our test executables takes 0.3-0.6 s
# to start before it runs anything (the initialisers of the ~260 shared libraries OpenImageIO
# and Mesa bring), which over ~550 tests was minutes of every run, and an e2e suite's shared
# server was started again for each of its tests. A failing suite's output names its tests.
#
# TERRELL_GTEST_EXCLUDE, a GoogleTest filter ("Suite.Test:Other.*"), leaves tests out of every
# suite's run (scripts/sanitized-tree.sh uses it).
set(TERRELL_GTEST_EXCLUDE "" CACHE STRING "GoogleTest filter of tests that ctest leaves out")
set(TERRELL_GTEST_SUITES_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/list_gtest_suites.cmake)

function(terrell_gtest_suites target)
  cmake_parse_arguments(arg "RUN_SERIAL" "TIMEOUT" "" ${ARGN})
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 900)
  endif()
  set(serial FALSE)
  if(arg_RUN_SERIAL)
    set(serial TRUE)
  endif()
  set(list_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_suites.cmake")
  set(include_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_include.cmake")
  # Listed again whenever the executable (or this listing's arguments) changes.
  add_custom_command(OUTPUT ${list_file}
    COMMAND ${CMAKE_COMMAND} -D "EXE=$<TARGET_FILE:${target}>" -D "OUT=${list_file}"
            -D "TIMEOUT=${arg_TIMEOUT}" -D "RUN_SERIAL=${serial}"
            -D "EXCLUDE=${TERRELL_GTEST_EXCLUDE}" -P ${TERRELL_GTEST_SUITES_SCRIPT}
    DEPENDS ${target} ${TERRELL_GTEST_SUITES_SCRIPT}
    COMMENT "Listing the test suites of ${target}"
    VERBATIM)
  add_custom_target(${target}_suites ALL DEPENDS ${list_file})
  file(WRITE ${include_file}
       "if(EXISTS \"${list_file}\")\n"
       "  include(\"${list_file}\")\n"
       "else()\n"
       "  add_test(${target}_NOT_BUILT ${target}_NOT_BUILT)\n"
       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${include_file})
endfunction()
