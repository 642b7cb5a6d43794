find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(lumitex_tests
  test_raster.cpp
  test_shading.cpp
  test_charts.cpp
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
  test_tonemap_cli.cpp
  test_measure.cpp
  test_hard_cases.cpp
  test_seams.cpp
  test_lightmap_scene.cpp
  test_simplify.cpp
  test_png.cpp
  test_deflate.cpp)
target_link_libraries(lumitex_tests PRIVATE lumitex_cli lumitex_formats draco::draco ZLIB::ZLIB nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main PkgConfig::OIIO ${CMAKE_DL_LIBS})
target_compile_definitions(lumitex_tests PRIVATE
  LUMITEX_SOURCE_DIR="${CMAKE_SOURCE_DIR}" LUMITEX_BINARY="$<TARGET_FILE:lumitex>" LUMITEX_EXTERN_DRACO="$<TARGET_FILE:extern_draco>")
add_dependencies(lumitex_tests lumitex extern_draco lumitex_oiio)
# Seams.SceneNamedByTheEnvironment is a measurement on a scene the environment
# names (tests/test_seams.cpp), run by hand; ctest would only see it skip.
gtest_discover_tests(lumitex_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-Seams.SceneNamedByTheEnvironment")

# The illumination map's noise filter, on synthetic maps (numpy, no Blender);
# labelled blender so the sanitizer pass, which cannot see into Python, skips it.
add_test(NAME blender_map_filter COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/blender/test_map_filter.py)
set_tests_properties(blender_map_filter PROPERTIES LABELS blender)

# Blender round trips (ctest -L blender). scripts/test.sh installs Blender; a
# machine without it gets one failing test that says so, not a silent pass.
find_program(LUMITEX_BLENDER blender)
if(LUMITEX_BLENDER)
  add_test(NAME blender_calibration
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/calibration.sh ${CMAKE_BINARY_DIR})
  foreach(scene spot_room indirect_room furnished_room)
    add_test(NAME blender_render_${scene}
             COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/render_check.sh ${scene} ${CMAKE_BINARY_DIR})
  endforeach()
  add_test(NAME blender_bake_peer
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/bake_peer_check.sh ${CMAKE_BINARY_DIR})
  add_test(NAME blender_compile_scripts
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/compile_scripts_check.sh)
  add_test(NAME blender_addon
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/addon_check.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(blender_calibration blender_render_spot_room blender_render_indirect_room
                       blender_render_furnished_room blender_bake_peer blender_compile_scripts blender_addon
                       PROPERTIES LABELS blender TIMEOUT 600)
else()
  add_test(NAME blender_missing COMMAND sh -c "echo 'blender not found: apt-get install blender python3-numpy python3-pil'; exit 1")
  set_tests_properties(blender_missing PROPERTIES LABELS blender)
endif()

# Browser clients (ctest -L browser): three.js and X_ITE in headless Chromium on
# loopback. scripts/test.sh installs chromium and the npm packages; without
# them the test fails saying so.
# Every example; spot_room also proves that the chart-mixing check can fail,
# lit_panel is exported from an oddly named file (percent-encoded urls).
add_test(NAME browser_spot_room COMMAND bash ${CMAKE_SOURCE_DIR}/tests/browser/browser_check.sh ${CMAKE_BINARY_DIR} spot_room --proof)
add_test(NAME browser_curved_spot COMMAND bash ${CMAKE_SOURCE_DIR}/tests/browser/browser_check.sh ${CMAKE_BINARY_DIR} curved_spot)
add_test(NAME browser_lit_panel COMMAND bash ${CMAKE_SOURCE_DIR}/tests/browser/browser_check.sh ${CMAKE_BINARY_DIR} lit_panel --odd-name)
set_tests_properties(browser_spot_room browser_curved_spot browser_lit_panel PROPERTIES LABELS browser TIMEOUT 600)
