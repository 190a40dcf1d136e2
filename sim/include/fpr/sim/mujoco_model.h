// Owning handle of a MuJoCo model and its data, loaded from an XML string.
//
// MuJoCo's default error handler prints and then waits for Enter on stdin, which
// hangs a headless run (seen with Debian's libmujoco 2.2). Loading installs handlers that throw
// MujocoError instead (libmujoco carries unwind tables on this platform, so the
// exception crosses its frames) and collect warnings.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace fpr::sim {

class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Installs the throwing error handler and the collecting warning handler.
// Idempotent and thread-safe; called by MujocoModel's constructor.
void InstallMujocoHandlers();

// Number of MuJoCo warnings reported through the handler since start-up, and the
// last message (for diagnostics).
long MujocoWarningCount();
std::string LastMujocoWarning();

class MujocoModel {
 public:
  // Compiles `xml`. Throws MujocoError with MuJoCo's message when it does not compile.
  explicit MujocoModel(const std::string& xml);

  mjModel* model() const { return model_.get(); }
  mjData* data() const { return data_.get(); }

 private:
  struct ModelDeleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };
  std::unique_ptr<mjModel, ModelDeleter> model_;
  std::unique_ptr<mjData, DataDeleter> data_;
};

}  // namespace fpr::sim
