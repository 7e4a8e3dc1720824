# rigrecon-view: the rig's messages folded into one state (view_state.h), a web page drawing it, served with
# civetweb over HTTP + WebSocket (view_server.h), from the live bus or a log (log_player.h).
# Debian's civetweb CMake config also imports the civetweb server binary (package civetweb), so it fails
# without it: find the library and header directly.
find_library(RIGRECON_CIVETWEB_LIBRARY NAMES civetweb)
find_path(RIGRECON_CIVETWEB_INCLUDE civetweb.h)
if(NOT RIGRECON_CIVETWEB_LIBRARY OR NOT RIGRECON_CIVETWEB_INCLUDE)
  message(STATUS "rigrecon-view: libcivetweb-dev not found; lib/view and rigrecon-view are skipped")
  return()
endif()
if(NOT TARGET rigrecon_civetweb)
  add_library(rigrecon_civetweb UNKNOWN IMPORTED)
  set_target_properties(rigrecon_civetweb PROPERTIES IMPORTED_LOCATION "${RIGRECON_CIVETWEB_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${RIGRECON_CIVETWEB_INCLUDE}" INTERFACE_LINK_LIBRARIES "${CMAKE_DL_LIBS}")
endif()
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/web/index.html" RIGRECON_VIEW_PAGE)
configure_file(view_page.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/view/view_page.h" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/web/index.html")
rigrecon_add_library(view
  SOURCES view_state.cc view_server.cc log_player.cc
  DEPS rigrecon::bus rigrecon::common rigrecon::lcmtypes LCM::lcm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS rigrecon_civetweb)
target_include_directories(rigrecon_view PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
rigrecon_add_test(view_state_test SOURCES view_state_test.cc DEPS rigrecon::view)
