# FindSuiteSparse: Debian 12 ships SuiteSparse 5.12 with headers in include/suitesparse/ and neither a CMake
# config nor a pkg-config file. Components: CHOLMOD, SPQR (and their support libraries).
# Defines SuiteSparse::CHOLMOD and SuiteSparse::SPQR. Include as <cholmod.h>, <SuiteSparseQR.hpp>.
find_path(SuiteSparse_INCLUDE_DIR NAMES cholmod.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_CONFIG_LIBRARY NAMES suitesparseconfig)
find_library(SuiteSparse_AMD_LIBRARY NAMES amd)
find_library(SuiteSparse_CAMD_LIBRARY NAMES camd)
find_library(SuiteSparse_COLAMD_LIBRARY NAMES colamd)
find_library(SuiteSparse_CCOLAMD_LIBRARY NAMES ccolamd)
find_library(SuiteSparse_CHOLMOD_LIBRARY NAMES cholmod)
find_library(SuiteSparse_SPQR_LIBRARY NAMES spqr)

set(_ss_version "")
if(SuiteSparse_INCLUDE_DIR AND EXISTS "${SuiteSparse_INCLUDE_DIR}/SuiteSparse_config.h")
  file(STRINGS "${SuiteSparse_INCLUDE_DIR}/SuiteSparse_config.h" _ss_lines
       REGEX "#define SUITESPARSE_(MAIN|SUB)_VERSION[ \t]+[0-9]+")
  string(REGEX REPLACE ".*MAIN_VERSION[ \t]+([0-9]+).*" "\\1" _ss_major "${_ss_lines}")
  string(REGEX REPLACE ".*SUB_VERSION[ \t]+([0-9]+).*" "\\1" _ss_minor "${_ss_lines}")
  set(_ss_version "${_ss_major}.${_ss_minor}")
endif()

set(_ss_required SuiteSparse_INCLUDE_DIR SuiteSparse_CONFIG_LIBRARY)
foreach(comp IN LISTS SuiteSparse_FIND_COMPONENTS)
  if(SuiteSparse_${comp}_LIBRARY)
    set(SuiteSparse_${comp}_FOUND TRUE)
  endif()
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(SuiteSparse REQUIRED_VARS ${_ss_required} VERSION_VAR _ss_version HANDLE_COMPONENTS)

if(SuiteSparse_FOUND AND NOT TARGET SuiteSparse::config)
  add_library(SuiteSparse::config UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::config PROPERTIES IMPORTED_LOCATION "${SuiteSparse_CONFIG_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}")
  foreach(lib AMD CAMD COLAMD CCOLAMD)
    if(SuiteSparse_${lib}_LIBRARY)
      add_library(SuiteSparse::${lib} UNKNOWN IMPORTED)
      set_target_properties(SuiteSparse::${lib} PROPERTIES IMPORTED_LOCATION "${SuiteSparse_${lib}_LIBRARY}"
        INTERFACE_LINK_LIBRARIES SuiteSparse::config)
    endif()
  endforeach()
  if(SuiteSparse_CHOLMOD_LIBRARY)
    add_library(SuiteSparse::CHOLMOD UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::CHOLMOD PROPERTIES IMPORTED_LOCATION "${SuiteSparse_CHOLMOD_LIBRARY}"
      INTERFACE_LINK_LIBRARIES "SuiteSparse::config;SuiteSparse::AMD;SuiteSparse::COLAMD")
  endif()
  if(SuiteSparse_SPQR_LIBRARY)
    add_library(SuiteSparse::SPQR UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::SPQR PROPERTIES IMPORTED_LOCATION "${SuiteSparse_SPQR_LIBRARY}"
      INTERFACE_LINK_LIBRARIES "SuiteSparse::CHOLMOD")
  endif()
endif()
mark_as_advanced(SuiteSparse_INCLUDE_DIR SuiteSparse_CONFIG_LIBRARY SuiteSparse_AMD_LIBRARY SuiteSparse_CAMD_LIBRARY
  SuiteSparse_COLAMD_LIBRARY SuiteSparse_CCOLAMD_LIBRARY SuiteSparse_CHOLMOD_LIBRARY SuiteSparse_SPQR_LIBRARY)
