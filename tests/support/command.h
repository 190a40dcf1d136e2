// Running the toolkit's commands from tests, as a user would, and small file helpers.
#pragma once

#include <functional>
#include <string>

namespace fpr::test {

struct CommandResult {
  int exit_code = -1;  // -1 when the command did not exit normally
  std::string out;
  std::string err;
};

// Runs a shell command line, capturing stdout and stderr.
CommandResult RunCommand(const std::string& command_line);

// Runs build/<preset>/bin/<tool> with `args` (a shell fragment), capturing
// stdout and stderr in per-process temporary files (ctest runs tests in
// parallel processes).
CommandResult RunTool(const std::string& tool, const std::string& args);

std::string ReadTextFile(const std::string& path);

// A path in the test temp dir, unique to this process.
std::string TempPath(const std::string& name);
// TempPath(name), removed if it exists: a fresh folder name.
std::string FreshPath(const std::string& name);

// f() throws ConfigError whose message contains `needle` (a test failure otherwise).
void ExpectConfigError(const std::function<void()>& f, const std::string& needle);

}  // namespace fpr::test
