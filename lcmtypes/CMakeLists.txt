file(GLOB lcm_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.lcm")
list(SORT lcm_files)
rigrecon_lcm_types(PACKAGE rigrecon FILES ${lcm_files})
