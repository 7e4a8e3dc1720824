# The reference-plane solver on rigrecon-synth's renders (the synth library: a test-only dependency of refplane).
if(RIGRECON_BUILD_TESTS)
  rigrecon_add_test(refplane_real_like_test SOURCES real_like_test.cc DEPS rigrecon::refplane rigrecon::synth rigrecon::io)
endif()
