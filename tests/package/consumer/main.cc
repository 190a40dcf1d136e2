// Loads the installed robot file and checks that hover thrusts carry its weight.
#include <cmath>
#include <cstdio>
#include <fpr/model/robot_model.h>
#include <fpr/model/statics.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer ROBOT.yaml\n");
    return 2;
  }
  const fpr::model::RobotModel model(fpr::model::LoadRobotDescription(argv[1]));
  const fpr::model::StaticThrusts hover = fpr::model::ComputeStaticThrusts(model, model.NominalConfiguration());
  double vertical = 0.0;
  for (int i = 0; i < model.num_legs(); ++i) vertical += hover.f(3 * i + 2);
  const double weight = model.description().TotalMass() * fpr::model::kGravity;
  std::printf("consumer: %d legs, weight %.4f N, vertical thrust %.4f N\n", model.num_legs(), weight, vertical);
  return std::abs(vertical - weight) < 1e-9 ? 0 : 1;
}
