# Run by terrell_gtest_suites() after a test executable is built (cmake -P): writes OUT, a ctest
# file with one add_test per GoogleTest suite of EXE. Arguments: EXE, OUT, TIMEOUT, RUN_SERIAL,
# EXCLUDE (a GoogleTest filter of tests to leave out, or empty).
execute_process(COMMAND "${EXE}" --gtest_list_tests
                OUTPUT_VARIABLE listing ERROR_VARIABLE errors RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${EXE} --gtest_list_tests failed (${rc}): ${errors}")
endif()
string(REPLACE "\n" ";" lines "${listing}")
set(content "")
set(count 0)
foreach(line IN LISTS lines)
  # A suite line: "Suite." or "Prefix/Suite." (a test line starts with spaces), perhaps with
  # "  # TypeParam = ..." after it. A suite whose every test skipped (no GL context, say) is
  # reported as skipped, as gtest_discover_tests reports a skipped test.
  if(line MATCHES "^([^ #][^ ]*)\\.( .*)?$")
    set(suite "${CMAKE_MATCH_1}")
    set(filter "${suite}.*")
    if(EXCLUDE)
      string(APPEND filter "-${EXCLUDE}")
    endif()
    string(APPEND content
           "add_test([==[${suite}]==] [==[${EXE}]==] [==[--gtest_filter=${filter}]==])\n"
           "set_tests_properties([==[${suite}]==] PROPERTIES TIMEOUT ${TIMEOUT}"
           " RUN_SERIAL ${RUN_SERIAL} SKIP_REGULAR_EXPRESSION"
           " [==[\\[  PASSED  \\] 0 tests\\.\n\\[  SKIPPED \\]]==])\n")
    math(EXPR count "${count} + 1")
  endif()
endforeach()
if(count EQUAL 0)
  message(FATAL_ERROR "${EXE} lists no test suites")
endif()
file(WRITE "${OUT}" "${content}")
