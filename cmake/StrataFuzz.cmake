# strata_add_fuzzer(NAME SOURCES src... LIBRARIES lib... [DICT file] [MAX_LEN bytes])
#
# A libFuzzer harness (a source defining LLVMFuzzerTestOneInput) and its inputs, kept beside the
# code it tests in fuzz/NAME/:
#   seeds/        the starting corpus (committed: small files from the tests and ../shared/data)
#   regressions/  every input that once crashed, hung or blew memory (committed with its fix)
#   NAME.dict     optional: tokens for the binary formats (DICT)
# With tests (the normal build): NAME_replay, the harness driven by fuzz/replay_main.cpp, and the
# ctest fuzz.NAME.replay over seeds/ and regressions/. With STRATA_FUZZ (clang): NAME_fuzz, the
# libFuzzer binary, with ASan and UBSan; scripts/fuzz runs them.
function(strata_add_fuzzer name)
  cmake_parse_arguments(F "" "DICT;MAX_LEN" "SOURCES;LIBRARIES" ${ARGN})
  set(dir ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${name})
  if(STRATA_FUZZ)
    add_executable(${name}_fuzz ${F_SOURCES})
    target_link_libraries(${name}_fuzz PRIVATE ${F_LIBRARIES})
    target_include_directories(${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    if(NOT F_MAX_LEN)
      set(F_MAX_LEN 4096)
    endif()
    set(dict "")
    if(F_DICT)
      set(dict ${CMAKE_CURRENT_SOURCE_DIR}/${F_DICT})
    endif()
    # One line per harness for scripts/fuzz (bin/NAME_fuzz): name, inputs folder, max_len,
    # dictionary. The root CMakeLists.txt empties the list and adds the target `fuzzers`.
    file(APPEND ${PROJECT_BINARY_DIR}/fuzzers.txt "${name} ${dir} ${F_MAX_LEN} ${dict}\n")
    set_property(GLOBAL APPEND PROPERTY STRATA_FUZZERS ${name}_fuzz)
  endif()
  if(STRATA_BUILD_TESTS)
    # The replay driver, compiled once and on its own (it needs nothing of what it drives).
    if(NOT TARGET strata_fuzz_replay)
      add_library(strata_fuzz_replay STATIC ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
    endif()
    add_executable(${name}_replay ${F_SOURCES})
    target_link_libraries(${name}_replay PRIVATE ${F_LIBRARIES} strata_fuzz_replay)
    target_include_directories(${name}_replay PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
    add_test(NAME fuzz.${name}.replay COMMAND ${name}_replay ${dir}/seeds ${dir}/regressions)
    set_tests_properties(fuzz.${name}.replay PROPERTIES TIMEOUT 120)
  endif()
endfunction()
