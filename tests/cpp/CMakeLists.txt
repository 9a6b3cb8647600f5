# C++ unit tests (GoogleTest, run by ctest): prt_runtime_tests for the SH core, LH table and
# bundle reader; prt_gl_tests for the GL layer's context-free contracts; the bundle fuzzer.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(prt_runtime_tests
  test_quadrature.cpp
  test_sh.cpp
  test_sh_projection.cpp
  test_gaunt.cpp
  test_clamped_cosine.cpp
  test_sh_rotation.cpp
  test_sh_window.cpp
  test_bundle_reader.cpp
  test_lh_table.cpp
)
find_package(ZLIB REQUIRED)  # the bundle tests write their own CRCs
target_link_libraries(prt_runtime_tests PRIVATE prt_lh prt_bundle ZLIB::ZLIB GTest::gtest GTest::gtest_main)
target_compile_options(prt_runtime_tests PRIVATE -Wall -Wextra)
gtest_discover_tests(prt_runtime_tests)

# The AVX-512 LH kernels checked on CPUs without AVX-512, through SIMDe's portable AVX-512
# (Debian's libsimde-dev, headers only), in an executable of their own: its code is built
# for AVX2 + FMA + F16C, and the test skips where the CPU lacks them.
find_path(SIMDE_INCLUDE_DIR simde/x86/avx512.h REQUIRED)
add_executable(prt_lh_emulated_avx512_tests test_lh_avx512_emulated.cpp)
target_include_directories(prt_lh_emulated_avx512_tests PRIVATE ${SIMDE_INCLUDE_DIR} ${PROJECT_SOURCE_DIR}/runtime/lh/src)
target_link_libraries(prt_lh_emulated_avx512_tests PRIVATE prt_sh GTest::gtest GTest::gtest_main)
# no contraction: an emulated multiply then add stays two roundings, as on the hardware
target_compile_options(prt_lh_emulated_avx512_tests PRIVATE -mavx2 -mfma -mf16c -ffp-contract=off -Wall -Wextra)
target_include_directories(prt_lh_emulated_avx512_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/lh/include)
gtest_discover_tests(prt_lh_emulated_avx512_tests)

# The GL layer's contracts that need no context (render_method.h).
add_executable(prt_gl_tests test_render_method.cpp)
target_link_libraries(prt_gl_tests PRIVATE prt_gl GTest::gtest GTest::gtest_main)
target_compile_options(prt_gl_tests PRIVATE -Wall -Wextra)
gtest_discover_tests(prt_gl_tests)

# Structure-aware fuzzer of the bundle reader; pytest runs a short session on seeds it
# writes (tests/test_bundle_fuzz.py), scripts/fuzz-bundle.sh a long one under sanitizers.
add_executable(prt_bundle_fuzz fuzz_bundle.cpp)
target_link_libraries(prt_bundle_fuzz PRIVATE prt_gl ZLIB::ZLIB)  # the bundle reader and the camera hint (scene_view)
target_compile_options(prt_bundle_fuzz PRIVATE -Wall -Wextra)
