include(GoogleTest)
file(GLOB _support CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(jr_test_support STATIC ${_support})
target_include_directories(jr_test_support PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(jr_test_support PUBLIC jr_io GTest::gtest)
target_compile_definitions(jr_test_support PUBLIC JR_SOURCE_DIR="${CMAKE_SOURCE_DIR}" JR_BIN_DIR="${CMAKE_BINARY_DIR}/bin")

# One test binary per module folder, linked against that module (and what it needs).
set(_mods core geometry io scene render frontend registration mapping pipeline eval cli batch report)
foreach(m ${_mods})
  set(_dep "")
  if(TARGET jr_${m})
    set(_dep jr_${m})
  endif()
  jr_add_test_dir(NAME ${m} DEPS ${_dep} jr_io)
endforeach()
# The front-end tests annotate with the scoring layer's annotator and score a shipped scene.
if(TARGET test_frontend AND TARGET jr_eval)
  target_link_libraries(test_frontend PRIVATE jr_eval jr_scene)
endif()
target_link_libraries(test_registration PRIVATE jr_render jr_scene jr_frontend)  # rendered-frame tests
