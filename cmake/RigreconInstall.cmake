# Installation and the Debian package (docs/deploy.md): `cmake --install build --prefix /usr/local` or
# `cd build && cpack -G DEB` (a package for /usr). Included last by the top-level CMakeLists.txt, when every
# target exists.
#   bin/                         the programs and the tools/rigrecon-* scripts
#   share/java/                  rigrecon_lcmtypes.jar (the message types for Java and lcm-spy)
#   lib/python3/dist-packages/   the Python message types (package `rigrecon`), when they were generated
#   lib/systemd/system/          rigrecon-capture@.service, rigrecon-reconstruct.service with the installed paths
#   share/doc/rigrecon/          README, docs/, example rig YAMLs
include(GNUInstallDirs)

set(rigrecon_programs rigrecon-capture rigrecon-reconstruct rigrecon-synth rigrecon-solve rigrecon-eval
    rigrecon-plot rigrecon-logstat rigrecon-import rigrecon-export rigrecon-view)
foreach(p IN LISTS rigrecon_programs)
  if(TARGET ${p})
    install(TARGETS ${p} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT rigrecon)
  endif()
endforeach()
install(PROGRAMS tools/rigrecon-record tools/rigrecon-replay tools/rigrecon-spy
        DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT rigrecon)

if(RIGRECON_LCMTYPES_JAR)
  install(FILES "${RIGRECON_LCMTYPES_JAR}" DESTINATION ${CMAKE_INSTALL_DATADIR}/java COMPONENT rigrecon)
endif()
if(RIGRECON_LCMTYPES_PYTHON_DIR)
  install(DIRECTORY "${RIGRECON_LCMTYPES_PYTHON_DIR}/rigrecon" DESTINATION lib/python3/dist-packages
          COMPONENT rigrecon FILES_MATCHING PATTERN "*.py")
endif()

# The units name the installed programs: the path is filled in at install time, when CMAKE_INSTALL_PREFIX is the
# final one (cpack installs with /usr, `cmake --install --prefix P` with P).
foreach(unit capture/rigrecon-capture@.service reconstruct/rigrecon-reconstruct.service)
  get_filename_component(name "${unit}" NAME)
  install(CODE "
    set(RIGRECON_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
    configure_file(\"${PROJECT_SOURCE_DIR}/services/${unit}\" \"${PROJECT_BINARY_DIR}/systemd/${name}\" @ONLY)"
    COMPONENT rigrecon)
  install(FILES "${PROJECT_BINARY_DIR}/systemd/${name}" DESTINATION lib/systemd/system COMPONENT rigrecon)
endforeach()

install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT rigrecon)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT rigrecon)

# Debian package: `cpack -G DEB` in the build tree. Shared-library dependencies come from dpkg-shlibdeps; the
# tools the scripts call are named.
set(CPACK_PACKAGE_NAME rigrecon)
set(CPACK_PACKAGE_VENDOR "rigrecon")
set(CPACK_PACKAGE_CONTACT "rigrecon maintainers <rigrecon@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "AprilTag tracking with static cameras and closed-form planar / reference-plane reconstruction")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "liblcm-bin, liblcm-java, default-jre-headless | java-runtime-headless, libjchart2d-java")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "chromium | firefox-esr")
set(CPACK_STRIP_FILES ON)
include(CPack)
