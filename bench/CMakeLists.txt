# Google Benchmark suites, one binary per area; names stay put (DESIGN.md §9). Each area adds its
# sources with target_sources in its block.
add_executable(socnav_bench_sim bench_main.cc)
target_link_libraries(socnav_bench_sim PRIVATE benchmark::benchmark)

# --- world (Bullet) ---
# --- end world ---

# --- encoders ---
# --- end encoders ---
