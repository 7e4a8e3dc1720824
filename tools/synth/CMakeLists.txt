if(RIGRECON_BUILD_TOOLS)
  rigrecon_add_executable(rigrecon-synth SOURCES main.cc DEPS rigrecon::synth rigrecon::common CLI11::CLI11)
endif()
