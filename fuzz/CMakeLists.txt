# libFuzzer targets for the untrusted-input readers, and one time-boxed ctest per target (docs/security.md, Fuzzing).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RAYLANES_FUZZ needs clang with libFuzzer: cmake --preset fuzz")
endif()

set(RAYLANES_FUZZ_SECONDS 45 CACHE STRING "How long each fuzz ctest runs its fuzzer, in seconds")

# stb_image comes from Debian as a prebuilt (uninstrumented) shared library; compiling its
# implementation into each fuzz executable overrides those symbols, so the fuzzers get coverage
# feedback and sanitizer checks inside the decoder too.
add_library(rt_fuzz_deps OBJECT instrumented_deps.cpp)
target_link_libraries(rt_fuzz_deps PRIVATE PkgConfig::STB)
# stb_image calls memcpy(NULL, src, 0) for empty PNG chunks (UB by the letter, harmless; found by
# the image fuzzer, docs/security.md): not a finding of ours, so that one check is off in stb.
target_compile_options(rt_fuzz_deps PRIVATE -fno-sanitize=nonnull-attribute)

set(RT_FUZZ_TARGETS scene obj image)
# -max_len per target: scenes and meshes are text of a few KiB; the image seeds are tiny files.
set(RT_FUZZ_MAX_LEN_scene 8192)
set(RT_FUZZ_MAX_LEN_obj 8192)
set(RT_FUZZ_MAX_LEN_image 8192)
set(RT_FUZZ_DICT_scene ${CMAKE_CURRENT_SOURCE_DIR}/scene.dict)
set(RT_FUZZ_DICT_obj ${CMAKE_CURRENT_SOURCE_DIR}/obj.dict)
set(RT_FUZZ_DICT_image -)
# Seed corpora: DIR=NAME-PATTERN pairs, copied (files under 128 KiB) into a scratch corpus each run.
set(RT_FUZZ_SEEDS_scene ${CMAKE_CURRENT_SOURCE_DIR}/corpus/scene=* ${PROJECT_SOURCE_DIR}/scenes=*.json)
set(RT_FUZZ_SEEDS_obj ${CMAKE_CURRENT_SOURCE_DIR}/corpus/obj=* ${PROJECT_SOURCE_DIR}/scenes/meshes=*.obj
    /usr/share/assimp/models/OBJ=*.obj /usr/share/assimp/models/invalid=*.obj)
set(RT_FUZZ_SEEDS_image ${CMAKE_CURRENT_SOURCE_DIR}/corpus/image=*)

foreach(target IN LISTS RT_FUZZ_TARGETS)
  add_executable(fuzz_${target} fuzz_${target}.cpp $<TARGET_OBJECTS:rt_fuzz_deps>)
  target_link_libraries(fuzz_${target} PRIVATE rt_scene rt_image rt_src rt_warnings)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${target}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${target}>
                   ${CMAKE_CURRENT_BINARY_DIR}/work/${target} ${RAYLANES_FUZZ_SECONDS}
                   ${RT_FUZZ_MAX_LEN_${target}} ${RT_FUZZ_DICT_${target}} ${RT_FUZZ_SEEDS_${target}}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # The fuzzer's own time box plus start-up, corpus loading and the final merge of its report.
  math(EXPR timeout "${RAYLANES_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz_${target} PROPERTIES TIMEOUT ${timeout} LABELS fuzz)
  # Every reproducer saved under findings/ must stop failing once its bug is fixed, and stay so.
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/findings/${target})
    add_test(NAME fuzz_${target}_findings
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay_findings.sh $<TARGET_FILE:fuzz_${target}>
                     ${CMAKE_CURRENT_SOURCE_DIR}/findings/${target}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(fuzz_${target}_findings PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
endforeach()
