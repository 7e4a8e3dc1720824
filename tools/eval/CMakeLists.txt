rigrecon_add_executable(rigrecon-eval SOURCES main.cc DEPS rigrecon::common rigrecon::planar_cli rigrecon::refplane_cli CLI11::CLI11)
