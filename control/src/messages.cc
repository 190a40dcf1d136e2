#include "fpr/control/messages.h"

namespace fpr::control {

const char* ToString(OperatorAction a) {
  switch (a) {
    case OperatorAction::kArm:
      return "arm";
    case OperatorAction::kLand:
      return "land";
    case OperatorAction::kKill:
      return "kill";
    case OperatorAction::kHold:
      return "hold";
    case OperatorAction::kAllowRejoin:
      return "allow-rejoin";
  }
  return "unknown";
}

}  // namespace fpr::control
