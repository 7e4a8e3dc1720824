rigrecon_add_benchmark(bus_decode_bench SOURCES bus_decode_bench.cc DEPS rigrecon::bus)
