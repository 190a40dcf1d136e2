fpr_add_library(control
  SOURCES src/wrench_observer.cc src/impedance_controller.cc src/thrust_command.cc src/centralized_controller.cc src/teleop_reference.cc src/drone_agent.cc src/messages.cc src/network_faults.cc
  PUBLIC_DEPS fpr::common fpr::model fpr::estimation Eigen3::Eigen)
