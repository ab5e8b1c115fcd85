# libFuzzer targets (the fuzz preset: clang, ASan + UBSan, every library compiled with
# -fsanitize=fuzzer-no-link for coverage). socnav_fuzzers builds them all; each is a ctest
# Fuzz.<name> that replays its kept regression inputs (regressions/<name>/) and then fuzzes for
# SOCNAV_FUZZ_SECONDS from its committed seed corpus (corpus/<name>/: valid inputs written by
# socnav_make_fuzz_corpus; the config target also reads deploy/configs). The Fuzz.* tests run one
# at a time (RUN_SERIAL, even under ctest -j): no target shares CI's two cores with another (the
# tensor_bundle target runs LibTorch's threads), so each gets its whole time and the stage takes
# a predictable 7 x SOCNAV_FUZZ_SECONDS plus start-up. tests/fuzz/run_fuzzers.sh runs them longer.
set(SOCNAV_FUZZ_SECONDS 20 CACHE STRING "seconds each Fuzz.* test fuzzes for")
add_custom_target(socnav_fuzzers)

# socnav_add_fuzzer(NAME src [SEEDS dir...] LIBS lib...): the executable socnav_fuzz_<NAME> and
# its test; SEEDS defaults to corpus/<NAME>.
function(socnav_add_fuzzer name src)
  cmake_parse_arguments(ARG "" "" "SEEDS;LIBS" ${ARGN})
  if(NOT ARG_SEEDS)
    set(ARG_SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
  add_executable(socnav_fuzz_${name} ${src})
  target_link_libraries(socnav_fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(socnav_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(socnav_fuzzers socnav_fuzz_${name})
  add_test(NAME Fuzz.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:socnav_fuzz_${name}>
                   ${SOCNAV_FUZZ_SECONDS} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
                   ${ARG_SEEDS})
  # The fuzzing time plus start-up (LibTorch under ASan takes seconds) and the regressions.
  math(EXPR timeout "${SOCNAV_FUZZ_SECONDS} + 100")
  set_tests_properties(Fuzz.${name} PROPERTIES TIMEOUT ${timeout} RUN_SERIAL TRUE)
endfunction()

socnav_add_fuzzer(config config_fuzz.cc
                  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/config ${PROJECT_SOURCE_DIR}/deploy/configs
                  LIBS socnav_common)
socnav_add_fuzzer(imagined imagined_fuzz.cc LIBS socnav_replay)
socnav_add_fuzzer(log_codec log_codec_fuzz.cc LIBS socnav_replay)
socnav_add_fuzzer(segment_log segment_log_fuzz.cc LIBS socnav_replay)
socnav_add_fuzzer(transition_batch transition_batch_fuzz.cc LIBS socnav_dds)
socnav_add_fuzzer(sample_reply sample_reply_fuzz.cc LIBS socnav_replay_wire)
if(Torch_FOUND)
  socnav_add_fuzzer(tensor_bundle tensor_bundle_fuzz.cc LIBS socnav_bundle)
endif()

# The corpus generator (make_corpus.cc; tests/fuzz/make_corpus.sh rewrites corpus/ with it) and
# the check that every committed seed is still a valid input of its target. Not socnav_fuzz_*:
# run_fuzzers.sh takes those names for targets.
add_executable(socnav_make_fuzz_corpus make_corpus.cc)
target_link_libraries(socnav_make_fuzz_corpus PRIVATE socnav_common socnav_dds socnav_replay
                                                      socnav_replay_wire)
target_compile_definitions(socnav_make_fuzz_corpus PRIVATE SOCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(Torch_FOUND)
  target_link_libraries(socnav_make_fuzz_corpus PRIVATE socnav_bundle)
  target_compile_definitions(socnav_make_fuzz_corpus PRIVATE SOCNAV_FUZZ_TORCH)
endif()
add_dependencies(socnav_fuzzers socnav_make_fuzz_corpus)
add_test(NAME Fuzz.CorpusIsValid
         COMMAND socnav_make_fuzz_corpus --check ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(Fuzz.CorpusIsValid PROPERTIES TIMEOUT 120)
