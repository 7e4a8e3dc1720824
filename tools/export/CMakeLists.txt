if(TARGET rigrecon::exporter)
  rigrecon_add_executable(rigrecon-export SOURCES main.cc DEPS rigrecon::exporter CLI11::CLI11)
endif()
