include(GoogleTest)

# Unit tests: one binary, every tests/unit/*.cpp, each test a CTest entry labelled "unit".
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(unit_tests ${UNIT_TEST_SOURCES})
target_link_libraries(unit_tests PRIVATE greenmps_core GTest::gtest GTest::gtest_main)
target_compile_definitions(unit_tests PRIVATE GREENMPS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

find_program(SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SYSTEM_PYTHON)
  find_program(SYSTEM_PYTHON NAMES python3)
endif()
set(GREENMPS_PYTHON ${SYSTEM_PYTHON} PARENT_SCOPE)

# The VTU writer read back by an independent reader (VTK's, through Debian's python3-vtk9).
add_executable(write_sample_vtu tools/write_sample_vtu.cpp)
target_link_libraries(write_sample_vtu PRIVATE greenmps_core)
set(_vtu ${CMAKE_CURRENT_BINARY_DIR}/sample_vtu)
add_test(NAME vtu_write_sample
         COMMAND write_sample_vtu ${_vtu}.vtu ${_vtu}_expected.csv ${_vtu}.pvd)
add_test(NAME vtu_reader_check
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/check_vtu.py
                 ${_vtu}.vtu ${_vtu}_expected.csv --time 0.125)
add_test(NAME vtu_pvd_check
         COMMAND ${SYSTEM_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/python/check_vtu.py --pvd ${_vtu}.pvd)
set_tests_properties(vtu_write_sample PROPERTIES FIXTURES_SETUP sample_vtu LABELS unit)
set_tests_properties(vtu_reader_check vtu_pvd_check PROPERTIES FIXTURES_REQUIRED sample_vtu LABELS unit)
