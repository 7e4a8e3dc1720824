rigrecon_add_benchmark(planar_bench SOURCES planar_bench.cc DEPS rigrecon::planar)
if(TARGET planar_bench)
  # The table-rig window of the cold-solve benchmark lives in the source tree (tests/data/planar).
  target_compile_definitions(planar_bench PRIVATE RIGRECON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
