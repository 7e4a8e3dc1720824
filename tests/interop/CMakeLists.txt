# Java / Python decoding of C++-encoded messages, field for field.
if(RIGRECON_BUILD_TESTS)
  add_executable(interop_writer interop_writer.cc)
  target_link_libraries(interop_writer PRIVATE rigrecon::build_options rigrecon::bus)
  set_target_properties(interop_writer PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  if(RIGRECON_LCMTYPES_JAR AND Java_JAVA_EXECUTABLE)
    set(py_dir "${RIGRECON_LCMTYPES_PYTHON_DIR}")
    set(py_exe "${RIGRECON_PYTHON}")
    if(NOT py_dir)
      set(py_exe "")
    endif()
    rigrecon_add_script_test(lcm_interop_test
      COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/interop_test.sh" $<TARGET_FILE:interop_writer> "${RIGRECON_LCMTYPES_JAR}"
              "${LCM_JAR}" "${Java_JAVAC_EXECUTABLE}" "${Java_JAVA_EXECUTABLE}" "${py_dir}" "${py_exe}"
      LABELS integration)
  endif()
endif()
# Export / import through the binaries (pycolmap from build/venv when installed there).
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS AND TARGET rigrecon-export AND TARGET rigrecon-import)
  rigrecon_add_script_test(export_import_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/export_import_test.sh" "${PROJECT_BINARY_DIR}/bin"
            $<TARGET_FILE:reconstruct_make_scene> "${RIGRECON_PYTHON_VENV}/bin/python3"
    LABELS integration TIMEOUT 300)
endif()
