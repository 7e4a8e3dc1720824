# FindLCM: prefer the CMake config that LCM >= 1.4 installs (`find_package(lcm CONFIG)`); Debian 12's 1.3.1 has
# none, so fall back to the header, liblcm.so and lcm-gen directly (lcm.pc needs glib's .pc files, which we
# do not require: plain -llcm links).
# Defines: LCM::lcm (C/C++ library), LCM_GEN_EXECUTABLE, LCM_JAR (lcm.jar, may be empty), LCM_VERSION.
find_package(lcm CONFIG QUIET)
if(lcm_FOUND AND TARGET lcm::lcm)
  if(NOT TARGET LCM::lcm)
    add_library(LCM::lcm INTERFACE IMPORTED)
    set_target_properties(LCM::lcm PROPERTIES INTERFACE_LINK_LIBRARIES lcm::lcm)
  endif()
  if(TARGET lcm::lcm-gen)
    get_target_property(LCM_GEN_EXECUTABLE lcm::lcm-gen LOCATION)
  endif()
  set(LCM_VERSION "${lcm_VERSION}")
endif()

if(NOT TARGET LCM::lcm)
  find_path(LCM_INCLUDE_DIR NAMES lcm/lcm-cpp.hpp)
  find_library(LCM_LIBRARY NAMES lcm)
  if(LCM_INCLUDE_DIR AND EXISTS "${LCM_INCLUDE_DIR}/lcm/lcm_version.h")
    file(STRINGS "${LCM_INCLUDE_DIR}/lcm/lcm_version.h" _lcm_v REGEX "#define LCM_VERSION_(MAJOR|MINOR|PATCH) ")
    string(REGEX REPLACE ".*MAJOR ([0-9]+).*" "\\1" _maj "${_lcm_v}")
    string(REGEX REPLACE ".*MINOR ([0-9]+).*" "\\1" _min "${_lcm_v}")
    string(REGEX REPLACE ".*PATCH ([0-9]+).*" "\\1" _pat "${_lcm_v}")
    set(LCM_VERSION "${_maj}.${_min}.${_pat}")
  endif()
  if(LCM_INCLUDE_DIR AND LCM_LIBRARY)
    add_library(LCM::lcm UNKNOWN IMPORTED)
    set_target_properties(LCM::lcm PROPERTIES IMPORTED_LOCATION "${LCM_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${LCM_INCLUDE_DIR}")
  endif()
endif()

if(NOT LCM_GEN_EXECUTABLE)
  find_program(LCM_GEN_EXECUTABLE NAMES lcm-gen)
endif()
find_file(LCM_JAR NAMES lcm.jar PATHS /usr/share/java /usr/local/share/java PATH_SUFFIXES lcm)
find_program(LCM_LOGGER_EXECUTABLE NAMES lcm-logger)
find_program(LCM_LOGPLAYER_EXECUTABLE NAMES lcm-logplayer)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(LCM REQUIRED_VARS LCM_GEN_EXECUTABLE VERSION_VAR LCM_VERSION)
mark_as_advanced(LCM_INCLUDE_DIR LCM_LIBRARY LCM_GEN_EXECUTABLE LCM_JAR)
