rigrecon_add_executable(rigrecon-import SOURCES main.cc DEPS rigrecon::interop rigrecon::config CLI11::CLI11)
