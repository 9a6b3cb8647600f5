# Embree 3 device, scene and ray queries shared by the baker and the Monte Carlo reference.
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)

add_library(prt_raytrace STATIC src/embree_scene.cpp src/prebuilt_scene.cpp)
target_include_directories(prt_raytrace PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${EMBREE_INCLUDE_DIRS})
target_link_libraries(prt_raytrace PUBLIC ${EMBREE_LIBRARY} TBB::tbb)
target_compile_options(prt_raytrace PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
