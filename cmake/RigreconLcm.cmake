# Code generation from lcmtypes/*.lcm into the build tree (nothing generated is committed):
#   C++ headers  (Debian's lcm-gen, --cpp-std c++11)          -> target rigrecon::lcmtypes (INTERFACE)
#   layout table (cmake/scripts/lcm_layout_gen.py)           -> used by lib/bus to validate before decoding
#   Java jar     rigrecon_lcmtypes.jar (javac + lcm.jar)      -> for lcm-spy and the Java decode test
#   Python       (lcm-gen >= 1.4 only: 1.3.1's Python is broken on Python 3) -> build/lcmtypes/python

set(RIGRECON_PYTHON_VENV "${PROJECT_SOURCE_DIR}/build/venv" CACHE PATH
  "Python virtual environment with the PyPI 'lcm' package (made by tools/bootstrap); its lcm-gen emits the Python types")

function(rigrecon_lcm_types)
  cmake_parse_arguments(ARG "" "PACKAGE" "FILES" ${ARGN})
  set(out "${PROJECT_BINARY_DIR}/lcmtypes")
  set(cpp_dir "${out}/cpp")
  set(cpp_headers "")
  set(java_sources "")
  set(py_sources "")
  foreach(f IN LISTS ARG_FILES)
    get_filename_component(stem "${f}" NAME_WE)
    list(APPEND cpp_headers "${cpp_dir}/${ARG_PACKAGE}/${stem}.hpp")
    list(APPEND java_sources "${out}/java/${ARG_PACKAGE}/${stem}.java")
    list(APPEND py_sources "${out}/python/${ARG_PACKAGE}/${stem}.py")
  endforeach()

  add_custom_command(OUTPUT ${cpp_headers}
    COMMAND ${CMAKE_COMMAND} -E make_directory "${cpp_dir}"
    COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std c++11 --cpp-hpath "${cpp_dir}" ${ARG_FILES}
    DEPENDS ${ARG_FILES} WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
    COMMENT "lcm-gen: C++ message types" VERBATIM)
  set(layout_header "${cpp_dir}/rigrecon_lcm_layouts.h")
  add_custom_command(OUTPUT "${layout_header}"
    COMMAND ${Python3_EXECUTABLE} "${PROJECT_SOURCE_DIR}/cmake/scripts/lcm_layout_gen.py" "${layout_header}" ${ARG_FILES}
    DEPENDS ${ARG_FILES} "${PROJECT_SOURCE_DIR}/cmake/scripts/lcm_layout_gen.py"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}" COMMENT "Wire layout table of the message types" VERBATIM)
  add_custom_target(rigrecon_lcmtypes_cpp_gen DEPENDS ${cpp_headers} "${layout_header}")

  add_library(rigrecon_lcmtypes INTERFACE)
  add_library(rigrecon::lcmtypes ALIAS rigrecon_lcmtypes)
  add_dependencies(rigrecon_lcmtypes rigrecon_lcmtypes_cpp_gen)
  target_include_directories(rigrecon_lcmtypes SYSTEM INTERFACE "${cpp_dir}")
  target_link_libraries(rigrecon_lcmtypes INTERFACE LCM::lcm)

  # Java: a jar lcm-spy can load.
  if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
    set(jar "${out}/rigrecon_lcmtypes.jar")
    add_custom_command(OUTPUT "${jar}"
      COMMAND ${CMAKE_COMMAND} -E rm -rf "${out}/java" "${out}/classes"
      COMMAND ${CMAKE_COMMAND} -E make_directory "${out}/java" "${out}/classes"
      COMMAND ${LCM_GEN_EXECUTABLE} --java --jpath "${out}/java" ${ARG_FILES}
      COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -encoding UTF-8 -cp "${LCM_JAR}" -d "${out}/classes" ${java_sources}
      COMMAND ${Java_JAR_EXECUTABLE} cf "${jar}" -C "${out}/classes" .
      DEPENDS ${ARG_FILES} WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
      COMMENT "lcm-gen + javac: rigrecon_lcmtypes.jar" VERBATIM)
    add_custom_target(rigrecon_lcmtypes_java ALL DEPENDS "${jar}")
    set(RIGRECON_LCMTYPES_JAR "${jar}" CACHE INTERNAL "")
  else()
    message(STATUS "rigrecon: no javac/jar or lcm.jar: the Java message types (lcm-spy) are not built")
    set(RIGRECON_LCMTYPES_JAR "" CACHE INTERNAL "")
  endif()

  # Python: only with an lcm-gen newer than 1.3.x (whose Python output is broken on Python 3).
  find_program(RIGRECON_PYTHON_LCM_GEN NAMES lcm-gen HINTS "${RIGRECON_PYTHON_VENV}/bin" NO_DEFAULT_PATH)
  set(py_ok FALSE)
  if(RIGRECON_PYTHON_LCM_GEN)
    execute_process(COMMAND "${RIGRECON_PYTHON_LCM_GEN}" --version OUTPUT_VARIABLE v ERROR_QUIET)
    if(v MATCHES "lcm-gen ([0-9]+\\.[0-9]+\\.[0-9]+)" AND CMAKE_MATCH_1 VERSION_GREATER_EQUAL 1.4)
      set(py_ok TRUE)
    endif()
  endif()
  if(py_ok)
    add_custom_command(OUTPUT ${py_sources}
      COMMAND ${CMAKE_COMMAND} -E make_directory "${out}/python"
      COMMAND "${RIGRECON_PYTHON_LCM_GEN}" --python --ppath "${out}/python" ${ARG_FILES}
      DEPENDS ${ARG_FILES} WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
      COMMENT "lcm-gen (${RIGRECON_PYTHON_LCM_GEN}): Python message types" VERBATIM)
    add_custom_target(rigrecon_lcmtypes_python ALL DEPENDS ${py_sources})
    set(RIGRECON_LCMTYPES_PYTHON_DIR "${out}/python" CACHE INTERNAL "")
    set(RIGRECON_PYTHON "${RIGRECON_PYTHON_VENV}/bin/python3" CACHE INTERNAL "")
  else()
    message(STATUS "rigrecon: no lcm-gen >= 1.4 in ${RIGRECON_PYTHON_VENV}: the Python message types are skipped")
    set(RIGRECON_LCMTYPES_PYTHON_DIR "" CACHE INTERNAL "")
  endif()
endfunction()
