rigrecon_add_executable(rigrecon-logstat SOURCES main.cc DEPS rigrecon::monitor rigrecon::io CLI11::CLI11)
