# libapriltag's tag families by name (shared by lib/capture and lib/synth).
rigrecon_add_library(tagfamily SOURCES tag_family.cc DEPS rigrecon::common apriltag::apriltag)
