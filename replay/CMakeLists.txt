# Replay tables, samplers, rate limiter, segment log (DDS-free); later the socnav-replay process.
# --- replay library ---
# --- end replay library ---
