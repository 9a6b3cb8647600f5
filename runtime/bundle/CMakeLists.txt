# Bundle format v1 and its mmap reader (CRC-32 of chunks through zlib, META checked as JSON).
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # META is validated as a JSON object
add_library(prt_bundle STATIC src/bundle_reader.cpp)
target_include_directories(prt_bundle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(prt_bundle PUBLIC prt_sh PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
target_compile_options(prt_bundle PRIVATE ${PRT_RUNTIME_WARNINGS})
