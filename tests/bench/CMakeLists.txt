# Benchmarks: see each target.
