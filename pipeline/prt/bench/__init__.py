"""The benchmarks, one module each, run as `prt-bench NAME` (prt.bench.main). Each prints
its figures next to its baseline and the machine's limit and can write them as JSON."""
