# Dense decompositions instantiated once (linalg.h says why).
rigrecon_add_library(linalg SOURCES linalg.cc DEPS Eigen3::Eigen)
if(RIGRECON_SANITIZE)
  # Eigen's kernels are third-party code: not instrumented (the callers are). Source options follow the
  # target's, so this switch wins over rigrecon::build_options' -fsanitize. The allocator is the same as the
  # callers' (EIGEN_MALLOC_ALREADY_ALIGNED=1 from rigrecon::build_options, cmake/RigreconHelpers.cmake says why).
  set_source_files_properties(linalg.cc PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all")
endif()
rigrecon_add_test(linalg_test SOURCES linalg_test.cc DEPS rigrecon::linalg)
