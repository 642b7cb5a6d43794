find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(lumitex_tests
  test_raster.cpp)
target_link_libraries(lumitex_tests PRIVATE lumitex_formats GTest::gtest GTest::gtest_main)
target_compile_definitions(lumitex_tests PRIVATE
  LUMITEX_SOURCE_DIR="${CMAKE_SOURCE_DIR}" LUMITEX_BINARY="$<TARGET_FILE:lumitex>")
gtest_discover_tests(lumitex_tests DISCOVERY_TIMEOUT 60)
