# Dense decompositions instantiated once (linalg.h says why).
rigrecon_add_library(linalg SOURCES linalg.cc DEPS Eigen3::Eigen)
if(RIGRECON_SANITIZE)
  # Eigen's kernels are third-party code: not instrumented (the callers are). Source options follow the
  # target's, so this switch wins over rigrecon::build_options' -fsanitize. Eigen picks its allocator by
  # __SANITIZE_ADDRESS__ (handmade aligned malloc under ASan, plain malloc otherwise): this file must use the
  # same one as the instrumented callers that free its matrices, hence the definition.
  set_source_files_properties(linalg.cc PROPERTIES
    COMPILE_OPTIONS "-fno-sanitize=all"
    COMPILE_DEFINITIONS "EIGEN_MALLOC_ALREADY_ALIGNED=0")
endif()
rigrecon_add_test(linalg_test SOURCES linalg_test.cc DEPS rigrecon::linalg)
