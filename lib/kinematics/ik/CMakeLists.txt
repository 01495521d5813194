# Owned by the IK work: target_sources(kin_lib PRIVATE ...) for lib/kinematics/ik/*.cc
