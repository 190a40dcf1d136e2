#include "fpr/sim/mujoco_model.h"

#include <atomic>
#include <mutex>
#include <vector>

namespace fpr::sim {

namespace {

std::atomic<long> g_warning_count{0};
std::mutex g_warning_mutex;
std::string g_last_warning;

void ThrowingErrorHandler(const char* message) { throw MujocoError(std::string("MuJoCo error: ") + message); }

void CollectingWarningHandler(const char* message) {
  g_warning_count.fetch_add(1);
  std::lock_guard<std::mutex> lock(g_warning_mutex);
  g_last_warning = message;
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = &ThrowingErrorHandler;
    mju_user_warning = &CollectingWarningHandler;
  });
}

long MujocoWarningCount() { return g_warning_count.load(); }

std::string LastMujocoWarning() {
  std::lock_guard<std::mutex> lock(g_warning_mutex);
  return g_last_warning;
}

MujocoModel::MujocoModel(const std::string& xml) {
  InstallMujocoHandlers();
  // mjVFS is large (it holds fixed arrays of file names): keep it off the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kName = "model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(xml.size())) != 0) {
    mj_deleteVFS(vfs.get());
    throw MujocoError("MuJoCo: cannot create the in-memory file for the model");
  }
  std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs->filedata[vfs->nfile - 1]));
  std::vector<char> error(1024, '\0');
  mjModel* m = mj_loadXML(kName, vfs.get(), error.data(), static_cast<int>(error.size()));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) throw MujocoError(std::string("MuJoCo could not compile the model: ") + error.data());
  model_.reset(m);
  data_.reset(mj_makeData(m));
  if (!data_) throw MujocoError("MuJoCo: mj_makeData failed");
}

}  // namespace fpr::sim
