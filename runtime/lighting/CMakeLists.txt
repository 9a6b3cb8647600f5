# Distant lighting: the Preetham sky and its sun, lat-long OpenEXR probes, the day cycle.
find_package(OpenEXR CONFIG REQUIRED)
add_library(prt_lighting STATIC src/sky.cpp src/probe.cpp src/day_cycle.cpp)
target_include_directories(prt_lighting PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(prt_lighting PUBLIC prt_sh PRIVATE OpenEXR::OpenEXR)
target_compile_options(prt_lighting PRIVATE ${PRT_RUNTIME_WARNINGS})
