if(RIGRECON_BUILD_TOOLS)
  rigrecon_add_executable(rigrecon-reconstruct SOURCES main.cc DEPS rigrecon::reconstruct_solvers CLI11::CLI11)
endif()
