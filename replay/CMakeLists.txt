# Replay tables, selectors, rate limiter, segment log (DDS-free); later the socnav-replay process.
# --- replay library ---
# CRC-32 comes from zlib (zlib1g-dev, already in deploy/setup.sh).
find_package(ZLIB REQUIRED)
add_library(socnav_replay STATIC
  env_table.cc episode_store.cc fifo_bytes.cc imagined_codec.cc ingest_queue.cc model_table.cc
  rate_limiter.cc reorder_buffer.cc replay_service.cc sample.cc sample_batch.cc segment_log.cc
  log_codec.cc table.cc selectors/selector.cc selectors/fifo_selector.cc
  selectors/uniform_selector.cc)
target_include_directories(socnav_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_replay PUBLIC socnav_sim_encoders socnav_common ZLIB::ZLIB)
# --- end replay library ---

# --- replay process ---
# The DDS adapter around ReplayService and the socnav-replay executable.
# Sampled transitions to and from SampleReply: shared by the server and the client.
add_library(socnav_replay_wire STATIC sample_wire.cc)
target_link_libraries(socnav_replay_wire PUBLIC socnav_replay socnav_dds)

add_library(socnav_replay_dds STATIC dds_replay_server.cc policy_version_watch.cc)
target_link_libraries(socnav_replay_dds PUBLIC socnav_replay_wire socnav_dds spdlog::spdlog)
add_executable(socnav-replay socnav_replay_main.cc)
target_link_libraries(socnav-replay PRIVATE socnav_replay_dds socnav_process)
# jemalloc is the replay's malloc: with glibc's, its resident set grew faster than its bytes in
# use, around the tables, as the DDS layer's short-lived buffers cycled through the heap; under
# jemalloc it follows them (bench/soak.sh, docs/results/soak). Not in sanitizer builds, whose
# allocator must be the malloc.
if(JEMALLOC_LIBRARY AND NOT SOCNAV_SANITIZE)
  target_link_libraries(socnav-replay PRIVATE ${JEMALLOC_LIBRARY})
endif()
# --- end replay process ---

# --- replay client ---
# The learner's and the modelserver's side: sample requests and replies, imagined inserts.
add_library(socnav_replay_client STATIC replay_client.cc)
target_link_libraries(socnav_replay_client PUBLIC socnav_replay_wire spdlog::spdlog)
# --- end replay client ---
