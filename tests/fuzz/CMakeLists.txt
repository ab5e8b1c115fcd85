# libFuzzer targets (the fuzz preset: clang, ASan + UBSan, every library compiled with
# -fsanitize=fuzzer-no-link for coverage). socnav_fuzzers builds them all; each is a ctest
# Fuzz.<name> that replays its kept regression inputs (regressions/<name>/) and then fuzzes for
# SOCNAV_FUZZ_SECONDS from its seeds (seeds/<name>/ when there are any; the config target starts
# from deploy/configs). tests/fuzz/run_fuzzers.sh
# runs them longer.
set(SOCNAV_FUZZ_SECONDS 8 CACHE STRING "seconds each Fuzz.* test fuzzes for")
add_custom_target(socnav_fuzzers)

# socnav_add_fuzzer(NAME src [SEEDS dir] LIBS lib...): the executable socnav_fuzz_<NAME> and its
# test; SEEDS defaults to seeds/<NAME>.
function(socnav_add_fuzzer name src)
  cmake_parse_arguments(ARG "" "SEEDS" "LIBS" ${ARGN})
  if(NOT ARG_SEEDS)
    set(ARG_SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${name})
  endif()
  add_executable(socnav_fuzz_${name} ${src})
  target_link_libraries(socnav_fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(socnav_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(socnav_fuzzers socnav_fuzz_${name})
  add_test(NAME Fuzz.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:socnav_fuzz_${name}>
                   ${SOCNAV_FUZZ_SECONDS} ${ARG_SEEDS}
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  set_tests_properties(Fuzz.${name} PROPERTIES TIMEOUT 120)
endfunction()

socnav_add_fuzzer(config config_fuzz.cc SEEDS ${PROJECT_SOURCE_DIR}/deploy/configs LIBS socnav_common)
socnav_add_fuzzer(imagined imagined_fuzz.cc LIBS socnav_replay)
socnav_add_fuzzer(log_codec log_codec_fuzz.cc LIBS socnav_replay)
socnav_add_fuzzer(segment_log segment_log_fuzz.cc LIBS socnav_replay)
socnav_add_fuzzer(transition_batch transition_batch_fuzz.cc LIBS socnav_dds)
socnav_add_fuzzer(sample_reply sample_reply_fuzz.cc LIBS socnav_replay_wire)
if(Torch_FOUND)
  socnav_add_fuzzer(tensor_bundle tensor_bundle_fuzz.cc LIBS socnav_bundle)
endif()
