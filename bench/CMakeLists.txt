# Benchmarks are scripts here for now (bench/exchange.sh).
