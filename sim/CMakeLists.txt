# The crowd simulator, its observation encoders and renderers. One library per job so that a
# process links only what it uses; socnav_sim gathers them all.

add_library(socnav_sim_core STATIC geometry.cc kinematics.cc laser_geometry.cc)
target_include_directories(socnav_sim_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_sim_core PUBLIC socnav_idl_proto)

# --- world (Bullet) ---
# --- end world ---

# --- encoders ---
# --- end encoders ---

# --- scenarios, reward, metrics ---
# --- end scenarios, reward, metrics ---

# --- render ---
# --- end render ---

# --- env and CLI ---
# --- end env and CLI ---
