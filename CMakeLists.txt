cmake_minimum_required(VERSION 3.25)
project(raylanes VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(top_level OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(top_level ON)
endif()
option(RAYLANES_TESTS "Build the Catch2 tests" ${top_level})
option(RAYLANES_BENCH "Build the Google Benchmark suite" ${top_level})
option(RAYLANES_FUZZ "Build the libFuzzer targets and their ctests (clang; the fuzz preset)" OFF)

find_package(Threads REQUIRED)
find_package(xsimd REQUIRED)            # Debian 12: xsimd 8.1, target `xsimd`
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tinyobjloader REQUIRED)    # Debian 12: libtinyobjloader-dev ships a compiled libtinyobjloader.so (float)
find_package(ZLIB REQUIRED)              # the PNG writer (src/image/png.cpp)
find_package(OpenEXR 3 QUIET)            # optional: `-o out.exr` (src/image/exr.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# ---- flag-only targets ---------------------------------------------------------------
add_library(rt_warnings INTERFACE)
target_compile_options(rt_warnings INTERFACE -Wall -Wextra -Wpedantic)

# Identical images across widths need IEEE rounding of every operation: no contraction
# into FMA, no fast-math. (docs/design-notes.md, "Determinism across widths".)
add_library(rt_fp INTERFACE)
target_compile_options(rt_fp INTERFACE -ffp-contract=off -fno-fast-math)

add_library(rt_simd INTERFACE)
target_include_directories(rt_simd INTERFACE ${PROJECT_SOURCE_DIR})
# Debian's xsimd target lists `xtl` as a link library without providing it; xsimd is
# header-only, so take only its include directory.
get_target_property(RT_XSIMD_INCLUDE xsimd INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(rt_simd SYSTEM INTERFACE ${RT_XSIMD_INCLUDE})

# ---- per-ISA kernels: one OBJECT library per ISA, each in namespace rt::<isa> -------------
set(RT_ISAS sse42 avx2 avx512)
set(RT_ISA_FLAGS_sse42 -msse4.2 -mpopcnt)
set(RT_ISA_FLAGS_avx2 -mavx2 -mfma -mbmi -mbmi2 -mpopcnt)
# -Wno-(maybe-)uninitialized: g++ 12 warns inside its own avx512fintrin.h (the _mm512_undefined
# operand of the masked intrinsics xsimd uses, e.g. in rt::exp's float/int conversions), not in
# our code; which of the two it says depends on inlining. (clang, for the fuzz preset, has no
# -Wmaybe-uninitialized.)
set(RT_ISA_FLAGS_avx512 -mavx512f -mavx512cd -mavx512dq -mavx512bw -mavx2 -mfma -mbmi -mbmi2 -mpopcnt
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> -Wno-uninitialized)
# rt_isa_<isa>_aov: the same ISA's renderers with AOV counters (render/kernels_counted.h), in their
# own objects so that the product's kernels compile exactly as without them.
foreach(isa IN LISTS RT_ISAS)
  foreach(part IN ITEMS "" "_aov")
    add_library(rt_isa_${isa}${part} OBJECT src/render/isa_${isa}${part}.cpp)
    target_include_directories(rt_isa_${isa}${part} PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_compile_definitions(rt_isa_${isa}${part} PRIVATE RT_ISA_NAME=${isa})
    target_compile_options(rt_isa_${isa}${part} PRIVATE ${RT_ISA_FLAGS_${isa}})
    target_link_libraries(rt_isa_${isa}${part} PRIVATE rt_simd rt_warnings rt_fp)
  endforeach()
endforeach()

# ---- the core library: everything but main ----------------------------------------------
file(GLOB RT_CORE_SOURCES CONFIGURE_DEPENDS
  src/core/*.cpp src/geometry/*.cpp src/bvh/*.cpp src/shading/*.cpp src/render/*.cpp
  src/scene/*.cpp src/image/*.cpp simd/*.cpp)
list(FILTER RT_CORE_SOURCES EXCLUDE REGEX "isa_[a-z0-9_]+\\.cpp$")

# The built-in default scene is scenes/showcase.json, embedded at build time.
file(READ ${PROJECT_SOURCE_DIR}/scenes/showcase.json RT_SHOWCASE_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS scenes/showcase.json)
configure_file(src/scene/default_scene.cpp.in ${PROJECT_BINARY_DIR}/generated/default_scene.cpp @ONLY)

add_library(rt_core STATIC ${RT_CORE_SOURCES} ${PROJECT_BINARY_DIR}/generated/default_scene.cpp
  $<TARGET_OBJECTS:rt_isa_sse42> $<TARGET_OBJECTS:rt_isa_avx2> $<TARGET_OBJECTS:rt_isa_avx512>
  $<TARGET_OBJECTS:rt_isa_sse42_aov> $<TARGET_OBJECTS:rt_isa_avx2_aov> $<TARGET_OBJECTS:rt_isa_avx512_aov>)
target_include_directories(rt_core PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rt_core PUBLIC rt_simd rt_fp Threads::Threads
  PRIVATE rt_warnings nlohmann_json::nlohmann_json PkgConfig::STB tinyobjloader::tinyobjloader ZLIB::ZLIB)
target_compile_definitions(rt_core PUBLIC RT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(OpenEXR_FOUND)
  target_link_libraries(rt_core PRIVATE OpenEXR::OpenEXR)
  set_property(SOURCE src/image/exr.cpp APPEND PROPERTY COMPILE_DEFINITIONS RT_HAVE_OPENEXR=1)
endif()

file(GLOB RT_APP_SOURCES CONFIGURE_DEPENDS src/app/*.cpp)
list(FILTER RT_APP_SOURCES EXCLUDE REGEX "/distributed_(mpi|none)\\.cpp$")
add_executable(raylanes ${RT_APP_SOURCES})
target_link_libraries(raylanes PRIVATE rt_core rt_warnings nlohmann_json::nlohmann_json)
# The machine block of --stats and --report (src/app/machine.cpp): version, build type, commit.
find_package(Git QUIET)
set(RT_GIT_COMMIT unknown)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE rt_commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rt_git_result)
  if(rt_git_result EQUAL 0 AND rt_commit)
    set(RT_GIT_COMMIT ${rt_commit})
  endif()
endif()
set_source_files_properties(src/app/machine.cpp PROPERTIES COMPILE_DEFINITIONS
  "RT_VERSION=\"${PROJECT_VERSION}\";RT_GIT_COMMIT=\"${RT_GIT_COMMIT}\";RT_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")

# ---- MPI: one frame over the ranks of an mpirun job (docs/distributed.md) ------------------
# Optional: without MPI (Debian: openmpi-bin, libopenmpi-dev) raylanes renders in one process.
# FindMPI's C component needs the C language (only to probe the MPI library; no C sources).
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(MPI COMPONENTS C QUIET)
endif()
if(MPI_C_FOUND)
  target_sources(raylanes PRIVATE src/app/distributed_mpi.cpp)
  target_link_libraries(raylanes PRIVATE MPI::MPI_C)
  # The C API from C++: no deprecated C++ bindings (Open MPI: OMPI_SKIP_MPICXX, MPICH: MPICH_SKIP_MPICXX).
  target_compile_definitions(raylanes PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  message(STATUS "raylanes: MPI ${MPI_C_VERSION} found, mpirun renders one frame over many ranks")
  if(RAYLANES_BENCH)
    # Tile requests per second of the dispenser (docs/distributed.md); not part of bench_smoke.
    add_executable(raylanes_mpi_dispatch_bench bench/mpi/dispatch_bench.cpp)
    target_include_directories(raylanes_mpi_dispatch_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(raylanes_mpi_dispatch_bench PRIVATE MPI::MPI_C Threads::Threads rt_warnings)
    target_compile_definitions(raylanes_mpi_dispatch_bench PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  endif()
else()
  target_sources(raylanes PRIVATE src/app/distributed_none.cpp)
  message(STATUS "raylanes: MPI not found, raylanes renders in one process")
endif()

# Tests and benchmarks need Catch2 and Google Benchmark, which rendering does not: without them
# (`bash scripts/setup.sh` installs only what rendering needs) the renderer still builds.
# `bash scripts/test.sh` installs them, and its ctest presets fail when no test was found.
if(RAYLANES_TESTS)
  find_package(Catch2 2 QUIET)
  if(NOT Catch2_FOUND)
    message(WARNING "raylanes: Catch2 not found, the tests are not built (bash scripts/setup.sh test installs it)")
    set(RAYLANES_TESTS OFF)
  endif()
endif()
if(RAYLANES_BENCH)
  find_package(benchmark QUIET)
  if(NOT benchmark_FOUND)
    message(WARNING "raylanes: Google Benchmark not found, the benchmarks are not built (bash scripts/setup.sh test installs it)")
    set(RAYLANES_BENCH OFF)
  endif()
endif()

if(RAYLANES_TESTS)
  enable_testing()
  include(Catch)
  file(GLOB RT_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
  add_executable(raylanes_tests ${RT_TEST_SOURCES})
  target_link_libraries(raylanes_tests PRIVATE rt_core rt_warnings Catch2::Catch2 nlohmann_json::nlohmann_json PkgConfig::STB ZLIB::ZLIB)
  target_compile_definitions(raylanes_tests PRIVATE
    RT_RAYLANES_EXE="$<TARGET_FILE:raylanes>" RT_TEST_TMP="${PROJECT_BINARY_DIR}/test-tmp"
    RT_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
  add_dependencies(raylanes_tests raylanes)
  if(OpenEXR_FOUND)
    target_link_libraries(raylanes_tests PRIVATE OpenEXR::OpenEXR)
    target_compile_definitions(raylanes_tests PRIVATE RT_HAVE_OPENEXR=1)
  endif()
  # Test names become CMake list items: no ";" in a name, and none may start with "-".
  catch_discover_tests(raylanes_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # One binary for every x86-64 CPU: no per-ISA start-up code; runs where AVX-512 is missing.
  add_test(NAME portability_without_avx512
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/portability.sh $<TARGET_FILE:raylanes>
                   $<TARGET_OBJECTS:rt_isa_sse42> $<TARGET_OBJECTS:rt_isa_avx2> $<TARGET_OBJECTS:rt_isa_avx512>
                   $<TARGET_OBJECTS:rt_isa_sse42_aov> $<TARGET_OBJECTS:rt_isa_avx2_aov> $<TARGET_OBJECTS:rt_isa_avx512_aov>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # Exit 77: skipped (the valgrind part, on objects built with AddressSanitizer).
  set_tests_properties(portability_without_avx512 PROPERTIES COMMAND_EXPAND_LISTS TRUE SKIP_RETURN_CODE 77)
  # Distributed frames: same bytes over 2 and 3 ranks, a bad scene, a killed rank.
  if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
    add_test(NAME mpi_distributed_frames
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/mpi_test.sh $<TARGET_FILE:raylanes> ${MPIEXEC_EXECUTABLE}
                     ${PROJECT_BINARY_DIR}/test-tmp/mpi
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(mpi_distributed_frames PROPERTIES TIMEOUT 900)
  endif()
endif()

if(RAYLANES_BENCH)
  file(GLOB RT_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  # The Embree comparison (bench/embree_bench.cpp) is built only when Embree 3 is installed;
  # raylanes never needs it.
  list(FILTER RT_BENCH_SOURCES EXCLUDE REGEX "/embree_bench\\.cpp$")
  find_package(embree 3 QUIET)
  add_executable(raylanes_bench ${RT_BENCH_SOURCES})
  target_link_libraries(raylanes_bench PRIVATE rt_core rt_warnings benchmark::benchmark)
  if(embree_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/bench/embree_bench.cpp)
    target_sources(raylanes_bench PRIVATE bench/embree_bench.cpp)
    target_link_libraries(raylanes_bench PRIVATE embree)
    target_compile_definitions(raylanes_bench PRIVATE RT_HAVE_EMBREE=1)
  endif()
  if(RAYLANES_TESTS)
    # A short smoke run so the benchmarks cannot rot.
    add_test(NAME bench_smoke COMMAND raylanes_bench --benchmark_min_time=0.01 --benchmark_filter=Smoke|sphere|triangle
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
endif()

# Stand-alone experiments behind docs/benchmarks.md's kernel cost attribution (bench/experiments/):
# cmake --preset release -DRAYLANES_EXPERIMENTS=ON, then build/release/experiments/<name>_<isa> GHZ.
# The loop variants are built for every ISA with that ISA's kernel flags (RT_ISA_FLAGS_<isa>);
# uop_probe is AVX-512 assembly. Each is run by hand on a CPU that has its ISA.
option(RAYLANES_EXPERIMENTS "Build the kernel experiments of bench/experiments" OFF)
if(RAYLANES_EXPERIMENTS)
  set(RT_EXPERIMENT_ARCH_sse42 "xsimd::sse4_2")
  set(RT_EXPERIMENT_ARCH_avx2 "xsimd::fma3<xsimd::avx2>")
  set(RT_EXPERIMENT_ARCH_avx512 "xsimd::avx512dq")
  foreach(experiment IN ITEMS sphere_loop_variants triangle_loop_variants uop_probe)
    set(isas ${RT_ISAS})
    if(experiment STREQUAL "uop_probe")
      set(isas avx512)
    endif()
    foreach(isa IN LISTS isas)
      set(target rt_experiment_${experiment}_${isa})
      add_executable(${target} bench/experiments/${experiment}.cpp)
      set_target_properties(${target} PROPERTIES OUTPUT_NAME ${experiment}_${isa}
                            RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/experiments)
      target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
      target_compile_definitions(${target} PRIVATE RT_ISA_NAME=${isa} "ARCH=${RT_EXPERIMENT_ARCH_${isa}}")
      target_compile_options(${target} PRIVATE ${RT_ISA_FLAGS_${isa}})
      target_link_libraries(${target} PRIVATE rt_simd rt_warnings rt_fp)
    endforeach()
  endforeach()
endif()

if(RAYLANES_FUZZ)
  # libFuzzer targets and one time-boxed ctest each (docs/security.md, Fuzzing).
  enable_testing()
  add_subdirectory(fuzz)
endif()
