rigrecon_add_benchmark(timesync_bench SOURCES timesync_bench.cc DEPS rigrecon::timesync_scene rigrecon::planar)

