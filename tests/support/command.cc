#include "command.h"

#include "fpr/common/config.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fpr::test {

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string TempPath(const std::string& name) { return testing::TempDir() + std::to_string(::getpid()) + "_" + name; }

std::string FreshPath(const std::string& name) {
  const std::string dir = TempPath(name);
  std::filesystem::remove_all(dir);
  return dir;
}

void ExpectConfigError(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no error, expected one with '" << needle << "'";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

CommandResult RunCommand(const std::string& command_line) {
  static int call = 0;
  const std::string stem = TempPath("command_" + std::to_string(++call));
  const std::string out = stem + ".out";
  const std::string err = stem + ".err";
  const std::string cmd = command_line + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadTextFile(out);
  r.err = ReadTextFile(err);
  std::remove(out.c_str());
  std::remove(err.c_str());
  return r;
}

CommandResult RunTool(const std::string& tool, const std::string& args) {
  return RunCommand(std::string(FPR_BINARY_DIR) + "/bin/" + tool + " " + args);
}

}  // namespace fpr::test
