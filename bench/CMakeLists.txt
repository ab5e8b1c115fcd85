# Google Benchmark suites, one binary per area; names stay put (DESIGN.md §9).
# --- sim ---
# --- end sim ---
