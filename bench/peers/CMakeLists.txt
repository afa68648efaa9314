# jointrecon-peers (docs/peers.md): Open3D and OpenCV contrib RGB-D odometry written as run folders
# for `jointrecon eval`. Its own executable: Open3D brings OpenGL/GLFW, which must never share a
# process with the OSMesa renderer, so this links neither jr_render nor jr_report.
add_executable(jointrecon-peers peers_main.cpp)
# Open3D::Open3D is an imported target: its include directory is SYSTEM (no warnings under -Werror).
target_link_libraries(jointrecon-peers PRIVATE jr_io Open3D::Open3D opencv_rgbd)

# The peers recover the camera motion of a short static rendered sequence (rendered at test time
# by `jointrecon render`, a separate process).
if(JR_BUILD_TESTS AND TARGET jr_test_support AND TARGET jointrecon)
  add_executable(test_peers peers_test.cpp)
  target_link_libraries(test_peers PRIVATE jr_test_support jr_io GTest::gtest GTest::gtest_main)
  add_dependencies(test_peers jointrecon jointrecon-peers)
  gtest_discover_tests(test_peers WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       PROPERTIES ENVIRONMENT "JR_SOURCE_DIR=${CMAKE_SOURCE_DIR};JR_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
                       DISCOVERY_TIMEOUT 60)
endif()
