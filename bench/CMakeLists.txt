# Benchmarks arrive with the stages they time (issue 3 on).
