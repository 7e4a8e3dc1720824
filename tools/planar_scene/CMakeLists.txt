rigrecon_add_executable(rigrecon-planar-scene SOURCES main.cc DEPS rigrecon::planar CLI11::CLI11)
