rigrecon_add_benchmark(planar_bench SOURCES planar_bench.cc DEPS rigrecon::planar)
