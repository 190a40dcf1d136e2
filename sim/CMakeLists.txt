# Debian's mujoco target lists /usr/include/libqhull_r in its include path, so
# libqhull-dev must be installed for the generate step (DEPS.md).
find_package(mujoco 2.2 REQUIRED)

fpr_add_library(sim
  SOURCES src/mjcf.cc src/mujoco_model.cc
  PUBLIC_DEPS fpr::model mujoco::mujoco)
