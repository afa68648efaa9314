# Every third-party library is found here, once, and wrapped in an INTERFACE target whose
# include directories are SYSTEM (OpenCV 4.6 headers warn under C++20 -Wextra).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenCV 4.5 REQUIRED COMPONENTS core imgproc imgcodecs features2d flann calib3d)

add_library(jr_dep_opencv INTERFACE)
target_include_directories(jr_dep_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(jr_dep_opencv INTERFACE ${OpenCV_LIBS})

find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
add_library(jr_dep_osmesa INTERFACE)
target_link_libraries(jr_dep_osmesa INTERFACE PkgConfig::OSMESA)

find_package(Ceres QUIET)
if(Ceres_FOUND)
  add_library(jr_dep_ceres INTERFACE)
  target_link_libraries(jr_dep_ceres INTERFACE Ceres::ceres)
endif()

if(JR_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(JR_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
