"""Push recovery by stepping on the LIPM: the capturability bounds, the reachable region, the stepping support."""
