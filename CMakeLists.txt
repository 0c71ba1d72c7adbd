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
find_package(ZLIB REQUIRED)              # the PNG writer (src/image/png.cpp)
find_package(OpenEXR 3 QUIET)            # optional: `-o out.exr` (the module raylanes_exr.so, src/image/exr_module.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# ---- flag-only targets ---------------------------------------------------------------
add_library(rt_warnings INTERFACE)
target_compile_options(rt_warnings INTERFACE -Wall -Wextra -Wpedantic)

# Identical images across widths need IEEE rounding of every operation: no contraction
# into FMA, no fast-math. (docs/design-notes.md, "Determinism across widths".)
add_library(rt_fp INTERFACE)
target_compile_options(rt_fp INTERFACE -ffp-contract=off -fno-fast-math)

# xsimd is header-only, and Debian's xsimd target lists `xtl` as a link library without providing
# it: take only its include directory.
get_target_property(RT_XSIMD_INCLUDE xsimd INTERFACE_INCLUDE_DIRECTORIES)
add_library(rt_xsimd INTERFACE)
target_include_directories(rt_xsimd SYSTEM INTERFACE ${RT_XSIMD_INCLUDE})
# Code outside the layers (tests, benchmarks, fuzzers): every header as "layer/file.h" from src/,
# "simd/file.h" and "bench/file.h" from the repository root.
add_library(rt_simd INTERFACE)
target_include_directories(rt_simd INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(rt_simd INTERFACE rt_xsimd)
add_library(rt_src INTERFACE)
target_include_directories(rt_src INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(rt_src INTERFACE rt_simd)

# ---- the layers: one library per folder, each seeing only the layers below it ----------------
# RT_LAYER_DEPS_<layer> lists the layers a layer uses directly (each must come earlier in
# RT_LAYERS); it sees those, their own, and so on. A layer's sources and headers are compiled with
# an include root of its own, build/layers/<layer>/, holding symlinks to the folders it sees and
# nothing else, so that an include of a layer it does not see fails to build. Every header is also
# compiled alone, with its layer's root (rt_<layer>_headers): header-only layers are checked too,
# and every header must be self-contained. docs/design-notes.md, "How the layers are enforced".
set(RT_LAYERS lanes core geometry bvh shading scene image render app)
set(RT_LAYER_DEPS_lanes)
set(RT_LAYER_DEPS_core lanes)
set(RT_LAYER_DEPS_geometry core)
set(RT_LAYER_DEPS_bvh geometry)
set(RT_LAYER_DEPS_shading geometry)
set(RT_LAYER_DEPS_scene shading)
set(RT_LAYER_DEPS_image core)
set(RT_LAYER_DEPS_render bvh scene image)
set(RT_LAYER_DEPS_app render)

# Third-party libraries whose headers a layer's headers include (usage requirements of the layer).
set(RT_LAYER_LIBS_lanes rt_xsimd rt_fp)
set(RT_LAYER_LIBS_bvh Threads::Threads)
set(RT_LAYER_LIBS_scene nlohmann_json::nlohmann_json)
set(RT_LAYER_LIBS_app nlohmann_json::nlohmann_json)

set(RT_LAYER_DIR_lanes simd)
foreach(layer IN LISTS RT_LAYERS)
  if(NOT layer STREQUAL "lanes")
    set(RT_LAYER_DIR_${layer} src/${layer})
  endif()
  get_filename_component(RT_LAYER_FOLDER_${layer} ${RT_LAYER_DIR_${layer}} NAME)  # as in "simd/lanes.h"
  set(RT_LAYER_OF_${RT_LAYER_FOLDER_${layer}} ${layer})
  # What the layer sees: itself and, recursively, its dependencies (all defined before it).
  set(RT_LAYER_SEES_${layer} ${layer})
  foreach(dep IN LISTS RT_LAYER_DEPS_${layer})
    if(NOT DEFINED RT_LAYER_SEES_${dep})
      message(FATAL_ERROR "raylanes: layer ${layer} depends on ${dep}, which is not below it in RT_LAYERS")
    endif()
    list(APPEND RT_LAYER_SEES_${layer} ${RT_LAYER_SEES_${dep}})
  endforeach()
  list(REMOVE_DUPLICATES RT_LAYER_SEES_${layer})
endforeach()

set(RT_LAYER_ROOTS ${PROJECT_BINARY_DIR}/layers)
foreach(layer IN LISTS RT_LAYERS)
  set(root ${RT_LAYER_ROOTS}/${layer})
  file(REMOVE_RECURSE ${root} ${root}.denied)
  file(MAKE_DIRECTORY ${root})
  set(seen_folders)
  foreach(seen IN LISTS RT_LAYER_SEES_${layer})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${RT_LAYER_DIR_${seen}} ${root}/${RT_LAYER_FOLDER_${seen}} SYMBOLIC)
    list(APPEND seen_folders ${RT_LAYER_FOLDER_${seen}}/)
  endforeach()
  foreach(header IN LISTS RT_LAYER_EXTRA_HEADERS_${layer})
    string(REGEX REPLACE "/.*" "" folder ${header})
    get_filename_component(name ${header} NAME)
    file(MAKE_DIRECTORY ${root}/${folder})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${RT_LAYER_DIR_${RT_LAYER_OF_${folder}}}/${name} ${root}/${header} SYMBOLIC)
  endforeach()
  # Searched after the root (-idirafter): one stub per header the layer may not include, so that
  # such an include stops with a message saying why rather than "No such file or directory".
  string(REPLACE ";" " " seen_text "${seen_folders}")
  foreach(other IN LISTS RT_LAYERS)
    if(other IN_LIST RT_LAYER_SEES_${layer})
      continue()
    endif()
    file(GLOB other_headers RELATIVE ${PROJECT_SOURCE_DIR}/${RT_LAYER_DIR_${other}} ${PROJECT_SOURCE_DIR}/${RT_LAYER_DIR_${other}}/*.h)
    foreach(header IN LISTS other_headers)
      file(WRITE ${root}.denied/${RT_LAYER_FOLDER_${other}}/${header}
           "#error \"layers: ${RT_LAYER_FOLDER_${layer}}/ (layer ${layer}) may not include ${RT_LAYER_FOLDER_${other}}/${header}: layer ${other} is not below it; it sees ${seen_text} (CMakeLists.txt, RT_LAYER_DEPS_*; docs/design-notes.md, How the layers are enforced)\"\n")
    endforeach()
  endforeach()
endforeach()

# `target` is compiled with the include root of `layer`.
function(rt_use_layer_root target layer)
  target_include_directories(${target} PRIVATE ${RT_LAYER_ROOTS}/${layer})
  target_compile_options(${target} PRIVATE -idirafter ${RT_LAYER_ROOTS}/${layer}.denied)
endfunction()

# rt_<layer>: a static library of the layer's sources (RT_LAYER_SOURCES_<layer>), or an interface
# library for a header-only layer, linking the layers it uses; rt_<layer>_headers: one generated
# translation unit per header of the layer (minus RT_LAYER_UNCHECKED_<layer>), built with the
# layer and never linked.
# The per-header checks build with every layer unless RAYLANES_HEADER_CHECKS is OFF (the asan and
# fuzz presets: the release suite already checks every header, and the per-layer include roots
# still stop an upward include from any source file there).
option(RAYLANES_HEADER_CHECKS "Compile every header alone with its layer's include root" ON)
function(rt_add_layer layer)
  set(deps)
  set(libs ${RT_LAYER_LIBS_${layer}})
  foreach(dep IN LISTS RT_LAYER_DEPS_${layer})
    list(APPEND deps rt_${dep})
  endforeach()
  foreach(seen IN LISTS RT_LAYER_SEES_${layer})
    list(APPEND libs ${RT_LAYER_LIBS_${seen}})
  endforeach()
  list(REMOVE_DUPLICATES libs)
  if(RT_LAYER_SOURCES_${layer})
    add_library(rt_${layer} STATIC ${RT_LAYER_SOURCES_${layer}})
    rt_use_layer_root(rt_${layer} ${layer})
    target_link_libraries(rt_${layer} PUBLIC ${deps} ${RT_LAYER_LIBS_${layer}} PRIVATE rt_warnings rt_fp)
  else()
    add_library(rt_${layer} INTERFACE)
    target_link_libraries(rt_${layer} INTERFACE ${deps} ${RT_LAYER_LIBS_${layer}})
  endif()
  file(GLOB headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/${RT_LAYER_DIR_${layer}}
       ${PROJECT_SOURCE_DIR}/${RT_LAYER_DIR_${layer}}/*.h)
  set(checks)
  foreach(header IN LISTS headers)
    if(NOT header IN_LIST RT_LAYER_UNCHECKED_${layer})
      set(check ${RT_LAYER_ROOTS}/check/${layer}/${header}.cpp)
      file(CONFIGURE OUTPUT ${check} CONTENT
           "// Generated by CMakeLists.txt: ${RT_LAYER_FOLDER_${layer}}/${header} compiles alone with the include root of layer ${layer}.\n#include \"${RT_LAYER_FOLDER_${layer}}/${header}\"\n")
      list(APPEND checks ${check})
    endif()
  endforeach()
  add_library(rt_${layer}_headers OBJECT ${checks})
  rt_use_layer_root(rt_${layer}_headers ${layer})
  # Only declarations and uninstantiated templates: no need to optimise them.
  target_compile_options(rt_${layer}_headers PRIVATE -O0)
  target_link_libraries(rt_${layer}_headers PRIVATE ${libs} rt_warnings rt_fp)
  if(RAYLANES_HEADER_CHECKS)
    add_dependencies(rt_${layer} rt_${layer}_headers)
  else()
    set_target_properties(rt_${layer}_headers PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endfunction()

# ---- the layers' sources ------------------------------------------------------------------------
file(GLOB RT_LAYER_SOURCES_lanes CONFIGURE_DEPENDS simd/*.cpp)
file(GLOB RT_LAYER_SOURCES_core CONFIGURE_DEPENDS src/core/*.cpp)
file(GLOB RT_LAYER_SOURCES_geometry CONFIGURE_DEPENDS src/geometry/*.cpp)
file(GLOB RT_LAYER_SOURCES_bvh CONFIGURE_DEPENDS src/bvh/*.cpp)
file(GLOB RT_LAYER_SOURCES_shading CONFIGURE_DEPENDS src/shading/*.cpp)
file(GLOB RT_LAYER_SOURCES_image CONFIGURE_DEPENDS src/image/*.cpp)
list(FILTER RT_LAYER_SOURCES_image EXCLUDE REGEX "/exr_module\\.cpp$")  # the module raylanes_exr.so

# The built-in default scene is scenes/showcase.json, embedded at build time.
file(READ ${PROJECT_SOURCE_DIR}/scenes/showcase.json RT_SHOWCASE_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS scenes/showcase.json)
configure_file(src/scene/default_scene.cpp.in ${PROJECT_BINARY_DIR}/generated/default_scene.cpp @ONLY)
file(GLOB RT_LAYER_SOURCES_scene CONFIGURE_DEPENDS src/scene/*.cpp)
list(APPEND RT_LAYER_SOURCES_scene ${PROJECT_BINARY_DIR}/generated/default_scene.cpp)

# The render layer: its sources, the kernels of every ISA and the counted (AOV) renderers.
file(GLOB RT_LAYER_SOURCES_render CONFIGURE_DEPENDS src/render/*.cpp)
list(FILTER RT_LAYER_SOURCES_render EXCLUDE REGEX "/isa_[a-z0-9_]+\\.cpp$")
# The per-ISA kernels: one OBJECT library per ISA, each in namespace rt::<isa>.
set(RT_ISAS sse42 avx2 avx512)
set(RT_ISA_FLAGS_sse42 -msse4.2 -mpopcnt)
set(RT_ISA_FLAGS_avx2 -mavx2 -mfma -mbmi -mbmi2 -mpopcnt)
# -Wno-(maybe-)uninitialized: g++ 12 warns inside its own avx512fintrin.h (the _mm512_undefined
# operand of the masked intrinsics xsimd uses, e.g. in rt::exp's float/int conversions), not in
# our code; which of the two it says depends on inlining. (clang, for the fuzz preset, has no
# -Wmaybe-uninitialized.)
set(RT_ISA_FLAGS_avx512 -mavx512f -mavx512cd -mavx512dq -mavx512bw -mavx2 -mfma -mbmi -mbmi2 -mpopcnt
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> -Wno-uninitialized)
# An OBJECT library `target` of `source` compiled for `isa` (RT_ISA_NAME=<isa>, RT_ISA_FLAGS_<isa>):
# the product's kernels below, the tests' and benchmarks' probe kernels (tests/probes/).
function(rt_add_isa_object target isa source)
  add_library(${target} OBJECT ${source})
  target_compile_definitions(${target} PRIVATE RT_ISA_NAME=${isa})
  target_compile_options(${target} PRIVATE ${RT_ISA_FLAGS_${isa}})
  target_link_libraries(${target} PRIVATE rt_xsimd rt_warnings rt_fp)
  # Under AddressSanitizer (the asan preset) the per-ISA objects skip only its use-after-scope
  # checks: GCC 12 instruments every scope of their force-inlined traversal and kernel bodies, which
  # took the AVX-512 renderer 87 s to compile instead of 9 s; every other AddressSanitizer and
  # UndefinedBehaviorSanitizer check stays, and the rest of raylanes keeps use-after-scope too.
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
    target_compile_options(${target} PRIVATE -fno-sanitize-address-use-after-scope)
  endif()
endfunction()
# rt_isa_<isa>_aov: the same ISA's renderers with AOV counters (render/kernels_counted.h), in their
# own objects so that the product's kernels compile exactly as without them.
set(RT_ISA_OBJECTS)
foreach(isa IN LISTS RT_ISAS)
  foreach(part IN ITEMS "" "_aov")
    rt_add_isa_object(rt_isa_${isa}${part} ${isa} src/render/isa_${isa}${part}.cpp)
    rt_use_layer_root(rt_isa_${isa}${part} render)
    list(APPEND RT_LAYER_SOURCES_render $<TARGET_OBJECTS:rt_isa_${isa}${part}>)
    list(APPEND RT_ISA_OBJECTS $<TARGET_OBJECTS:rt_isa_${isa}${part}>)
  endforeach()
endforeach()

# The app layer: everything of the raylanes executable but main().
file(GLOB RT_LAYER_SOURCES_app CONFIGURE_DEPENDS src/app/*.cpp)
list(FILTER RT_LAYER_SOURCES_app EXCLUDE REGEX "/(main|distributed_mpi)\\.cpp$")
set(RT_LAYER_UNCHECKED_app mpi_tile_counter.h)  # it includes <mpi.h>: checked by the module raylanes_mpi.so

# ---- MPI: one frame over the ranks of an mpirun job (docs/distributed.md) ------------------
# Optional: without MPI (Debian: openmpi-bin, libopenmpi-dev) raylanes renders in one process.
# FindMPI's C component needs the C language (only to probe the MPI library; no C sources).
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(MPI COMPONENTS C QUIET)
endif()

foreach(layer IN LISTS RT_LAYERS)
  rt_add_layer(${layer})
endforeach()
target_link_libraries(rt_core PRIVATE Threads::Threads ${CMAKE_DL_LIBS})
# stb and zlib from their static archives where Debian ships them (libstb-dev, zlib1g-dev): two
# shared objects fewer for the loader to map and relocate at every start (docs/benchmarks.md,
# "Small frames and two threads, session 9"); the shared ones otherwise.
find_library(RT_STB_STATIC NAMES libstb.a)
find_library(RT_Z_STATIC NAMES libz.a)
if(RT_STB_STATIC AND RT_Z_STATIC AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  target_include_directories(rt_image SYSTEM PRIVATE ${STB_INCLUDE_DIRS} ${ZLIB_INCLUDE_DIRS})
  target_link_libraries(rt_image PRIVATE ${RT_STB_STATIC} ${RT_Z_STATIC})
else()
  target_link_libraries(rt_image PRIVATE PkgConfig::STB ZLIB::ZLIB)
endif()

# ---- optional libraries as modules (docs/design-notes.md, "Optional libraries as modules") --------
# OpenEXR and MPI are linked into shared modules next to the executable, not into it: a run opens
# raylanes_exr.so only to write a .exr and raylanes_mpi.so only when mpirun started several ranks,
# so no other run pays for loading and relocating those libraries (docs/benchmarks.md, "frames, session 6").
# `source` built as the module `name`.so in the executable's folder, compiled with the include
# root of `layer`; it may use nothing of raylanes that is not inline (--no-undefined).
function(rt_add_module name layer source)
  add_library(${name} MODULE ${source})
  rt_use_layer_root(${name} ${layer})
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(${name} PRIVATE -Wl,--no-undefined)
  target_link_libraries(${name} PRIVATE ${ARGN} rt_warnings rt_fp)
endfunction()
if(OpenEXR_FOUND)
  rt_add_module(raylanes_exr image src/image/exr_module.cpp OpenEXR::OpenEXR)
  set_property(SOURCE src/image/exr.cpp APPEND PROPERTY COMPILE_DEFINITIONS RT_HAVE_OPENEXR=1)
endif()
if(MPI_C_FOUND)
  rt_add_module(raylanes_mpi app src/app/distributed_mpi.cpp MPI::MPI_C nlohmann_json::nlohmann_json rt_xsimd
                Threads::Threads)
  # The C API from C++: no deprecated C++ bindings (Open MPI: OMPI_SKIP_MPICXX, MPICH: MPICH_SKIP_MPICXX).
  target_compile_definitions(raylanes_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  set_property(SOURCE src/app/distributed.cpp APPEND PROPERTY COMPILE_DEFINITIONS RT_HAVE_MPI_MODULE=1)
endif()

add_executable(raylanes src/app/main.cpp)
rt_use_layer_root(raylanes app)
target_link_libraries(raylanes PRIVATE rt_app rt_warnings)
# The C++ runtime linked in: the loader then binds none of libstdc++'s symbols at every start
# (2.31 M -> 0.51 M instructions for `raylanes --version`; docs/benchmarks.md, "Small frames and
# two threads, session 9"). The modules keep the shared one (OpenEXR needs it): the strings,
# vectors and frames that cross between them are allocated and freed through the one malloc, and
# exceptions unwind through both (tests/mpi_test.sh: a failing rank, a bad scene). Sanitizer
# builds keep the shared runtime, which their interceptors expect.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  target_link_options(raylanes PRIVATE -static-libstdc++ -static-libgcc)
endif()
foreach(module IN ITEMS raylanes_exr raylanes_mpi)
  if(TARGET ${module})
    add_dependencies(raylanes ${module})  # built with the executable it belongs beside
  endif()
endforeach()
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

if(MPI_C_FOUND)
  message(STATUS "raylanes: MPI ${MPI_C_VERSION} found, mpirun renders one frame over many ranks")
  if(RAYLANES_BENCH)
    # Tile requests per second of the dispenser (docs/distributed.md); not part of bench_smoke.
    add_executable(raylanes_mpi_dispatch_bench bench/mpi/dispatch_bench.cpp)
    target_include_directories(raylanes_mpi_dispatch_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(raylanes_mpi_dispatch_bench PRIVATE MPI::MPI_C Threads::Threads rt_warnings)
    target_compile_definitions(raylanes_mpi_dispatch_bench PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  endif()
else()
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

# ---- the probe kernels of the tests and benchmarks (tests/probes/) ----------------------------
# The renderer's lane kernels and queries, exposed per ISA for the lane-equivalence tests and the
# kernel benchmarks; compiled with the product's flags for each ISA (rt_add_isa_object), in objects
# of their own: the shipped kernel table (render/kernels.h) holds only what the renderer calls.
if(RAYLANES_TESTS OR RAYLANES_BENCH)
  set(RT_PROBE_OBJECTS)
  foreach(isa IN LISTS RT_ISAS)
    rt_add_isa_object(rt_probes_${isa} ${isa} tests/probes/isa_${isa}.cpp)
    target_include_directories(rt_probes_${isa} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    target_link_libraries(rt_probes_${isa} PRIVATE rt_src)
    list(APPEND RT_PROBE_OBJECTS $<TARGET_OBJECTS:rt_probes_${isa}>)
  endforeach()
  add_library(rt_probes STATIC tests/probes/probes_scalar.cpp ${RT_PROBE_OBJECTS})
  target_include_directories(rt_probes PUBLIC ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(rt_probes PUBLIC rt_render rt_src PRIVATE rt_warnings rt_fp)
endif()

if(RAYLANES_TESTS)
  enable_testing()
  include(Catch)
  find_package(tinyobjloader REQUIRED)  # the reference reader of tests/obj_strict_test.cpp (Debian: libtinyobjloader-dev)
  file(GLOB RT_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
  add_executable(raylanes_tests ${RT_TEST_SOURCES})
  target_link_libraries(raylanes_tests PRIVATE rt_render rt_probes rt_src rt_warnings Catch2::Catch2
    nlohmann_json::nlohmann_json PkgConfig::STB ZLIB::ZLIB tinyobjloader::tinyobjloader)
  target_compile_definitions(raylanes_tests PRIVATE RT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RT_RAYLANES_EXE="$<TARGET_FILE:raylanes>" RT_TEST_TMP="${PROJECT_BINARY_DIR}/test-tmp"
    RT_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
  add_dependencies(raylanes_tests raylanes)
  if(OpenEXR_FOUND)
    target_link_libraries(raylanes_tests PRIVATE OpenEXR::OpenEXR)
    target_compile_definitions(raylanes_tests PRIVATE RT_HAVE_OPENEXR=1)
  endif()
  # Test names become CMake list items: no ";" in a name, and none may start with "-".
  catch_discover_tests(raylanes_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # One binary for every x86-64 CPU: no per-ISA start-up code; runs where AVX-512 is missing. The
  # probe objects too: the tests must start on such a CPU.
  add_test(NAME portability_without_avx512
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/portability.sh $<TARGET_FILE:raylanes> ${RT_ISA_OBJECTS}
                   ${RT_PROBE_OBJECTS}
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
  target_link_libraries(raylanes_bench PRIVATE rt_render rt_probes rt_src rt_warnings benchmark::benchmark)
  target_compile_definitions(raylanes_bench PRIVATE RT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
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
# uop_probe is AVX-512 assembly, sphere_list_variants AVX-512 intrinsics. Each is run by hand on a CPU that has its ISA.
option(RAYLANES_EXPERIMENTS "Build the kernel experiments of bench/experiments" OFF)
if(RAYLANES_EXPERIMENTS)
  set(RT_EXPERIMENT_ARCH_sse42 "xsimd::sse4_2")
  set(RT_EXPERIMENT_ARCH_avx2 "xsimd::fma3<xsimd::avx2>")
  set(RT_EXPERIMENT_ARCH_avx512 "xsimd::avx512dq")
  foreach(experiment IN ITEMS sphere_loop_variants triangle_loop_variants uop_probe sphere_list_variants)
    set(isas ${RT_ISAS})
    if(experiment STREQUAL "uop_probe" OR experiment STREQUAL "sphere_list_variants")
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
