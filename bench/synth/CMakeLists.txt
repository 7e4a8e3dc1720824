rigrecon_add_benchmark(synth_bench SOURCES synth_bench.cc DEPS rigrecon::synth opencv_imgcodecs)
