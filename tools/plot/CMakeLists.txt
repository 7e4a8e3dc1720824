rigrecon_add_executable(rigrecon-plot SOURCES main.cc DEPS rigrecon::viz CLI11::CLI11)
