rigrecon_add_executable(rigrecon-capture SOURCES main.cc DEPS rigrecon::capture)
