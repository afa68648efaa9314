# jr_add_module(NAME <name> DEPS <targets...>): one static library per module folder, from
# every .cpp in that folder. Headers are included as "<module>/<file>.h" from src/ (or eval/).
function(jr_add_module)
  cmake_parse_arguments(M "" "NAME" "DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_library(jr_${M_NAME} STATIC ${_srcs})
  target_include_directories(jr_${M_NAME} PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR})
  target_link_libraries(jr_${M_NAME} PUBLIC ${M_DEPS})
  set_target_properties(jr_${M_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# jr_add_test_dir(<module> DEPS <targets...>): one GoogleTest binary per tests/<module> folder.
function(jr_add_test_dir)
  cmake_parse_arguments(T "" "NAME" "DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${T_NAME}/*.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(test_${T_NAME} ${_srcs})
  target_link_libraries(test_${T_NAME} PRIVATE jr_test_support ${T_DEPS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(test_${T_NAME} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       PROPERTIES ENVIRONMENT "JR_SOURCE_DIR=${CMAKE_SOURCE_DIR};JR_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
                       DISCOVERY_TIMEOUT 60)
endfunction()
