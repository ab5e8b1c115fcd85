# Config loading and validation (later: DDS wrappers, tensor bundles, policy network, logging).
add_library(socnav_common STATIC config_loader.cc)
target_include_directories(socnav_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_common PUBLIC socnav_idl_proto fmt::fmt)
