# The Monte Carlo ground truth: exact Embree visibility, the normal-mapped cosine, a
# lat-long environment and the sun, with standard errors (prt.ground_truth).
add_library(prt_ground_truth STATIC src/ground_truth.cpp)
target_include_directories(prt_ground_truth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(prt_ground_truth PUBLIC prt_raytrace)
target_compile_options(prt_ground_truth PRIVATE -Wall -Wextra -Wpedantic -Wshadow)

if(PRT_BUILD_PYTHON)
  pybind11_add_module(_ground_truth python/ground_truth_binding.cpp)
  target_link_libraries(_ground_truth PRIVATE prt_ground_truth)
  target_include_directories(_ground_truth PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../raytrace/python)  # albedo_arrays.h
  target_compile_options(_ground_truth PRIVATE -Wall -Wextra)
  install(TARGETS _ground_truth LIBRARY DESTINATION prt COMPONENT python)
endif()
