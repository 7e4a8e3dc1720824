# Google Benchmark of the reference-plane null-space paths on band-structured visibility (issue 4).
rigrecon_add_benchmark(refplane_sparse_benchmark SOURCES refplane_sparse_benchmark.cc DEPS rigrecon::refplane)
