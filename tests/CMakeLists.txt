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
  test_render_view3dscene.cpp
  test_extern_draco.cpp
  test_tonemap_cli.cpp)
target_link_libraries(lumitex_tests PRIVATE lumitex_cli lumitex_formats draco::draco ZLIB::ZLIB nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main PkgConfig::OIIO ${CMAKE_DL_LIBS})
target_compile_definitions(lumitex_tests PRIVATE
  LUMITEX_SOURCE_DIR="${CMAKE_SOURCE_DIR}" LUMITEX_BINARY="$<TARGET_FILE:lumitex>" LUMITEX_EXTERN_DRACO="$<TARGET_FILE:extern_draco>")
add_dependencies(lumitex_tests lumitex extern_draco)
gtest_discover_tests(lumitex_tests DISCOVERY_TIMEOUT 60)
