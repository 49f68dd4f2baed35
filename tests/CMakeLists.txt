include(GoogleTest)
add_executable(testbed_tests
  parser_test.cpp)
target_link_libraries(testbed_tests PRIVATE testbed_jobs GTest::gtest_main)
target_compile_definitions(testbed_tests PRIVATE TESTBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(testbed_tests DISCOVERY_TIMEOUT 60)
