if(TARGET rigrecon::view)
  rigrecon_add_executable(rigrecon-view SOURCES main.cc DEPS rigrecon::view rigrecon::config CLI11::CLI11)
endif()
