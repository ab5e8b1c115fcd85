# TD3 and (later) the socnav-learner process.
if(Torch_FOUND)
# --- td3 ---
add_library(socnav_td3 STATIC td3.cc)
target_include_directories(socnav_td3 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_td3 PUBLIC socnav_policy)
# --- end td3 ---
endif()
