find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(lumitex_tests
  test_raster.cpp
  test_shading.cpp
  test_tonemap.cpp
  test_falsecolor.cpp
  test_pack.cpp
  test_density.cpp
  test_reader.cpp
  test_reader_draco.cpp
  test_cli.cpp
  test_examples.cpp
  test_writers.cpp
  test_bad_inputs.cpp
  test_fuzz_regressions.cpp
  test_render_view3dscene.cpp)
target_link_libraries(lumitex_tests PRIVATE lumitex_cli lumitex_formats draco::draco ZLIB::ZLIB nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(lumitex_tests PRIVATE
  LUMITEX_SOURCE_DIR="${CMAKE_SOURCE_DIR}" LUMITEX_BINARY="$<TARGET_FILE:lumitex>")
add_dependencies(lumitex_tests lumitex)
gtest_discover_tests(lumitex_tests DISCOVERY_TIMEOUT 60)
