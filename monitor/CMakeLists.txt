# socnav-monitor. socnav_monitor: the latest Stats per process and recent EpisodeResults, the live
# table, the liveness file and the CSV (DDS-free but for the wire converters); the executable feeds
# them from DDS.
add_library(socnav_monitor STATIC monitor_state.cc monitor_render.cc csv_sink.cc from_wire.cc)
target_link_libraries(socnav_monitor PUBLIC socnav_dds PRIVATE fmt::fmt)
add_executable(socnav-monitor socnav_monitor_main.cc)
target_link_libraries(socnav-monitor PRIVATE socnav_monitor socnav_process spdlog::spdlog)
