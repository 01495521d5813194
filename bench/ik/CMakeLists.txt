# kin-ikbench: the TRAC-IK protocol runner (ours vs Orocos KDL in the same binary).
add_executable(kin-ikbench ik_bench.cc)
target_link_libraries(kin-ikbench PRIVATE kin_lib kin_kdl_peer absl::time)
target_compile_definitions(kin-ikbench PRIVATE
  KIN_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
