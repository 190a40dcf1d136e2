// fpr-keys as a lab runs it: a key set made, shown, refused when it exists,
// a participant issued from it, bad command lines named (exit 2).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>

#include "../support/command.h"

namespace fpr {
namespace {

namespace fs = std::filesystem;

TEST(FprKeysCli, InitShowIssue) {
  const std::string d = test::FreshPath("fpr_keys_cli");
  const test::CommandResult init = test::RunTool("fpr-keys", "init --out " + d + " --drones 4 --domain 7 --days 30");
  ASSERT_EQ(init.exit_code, 0) << init.out << init.err;
  for (const char* who : {"drone0", "drone3", "operator", "identity CA", "permissions CA"}) {
    EXPECT_NE(init.out.find(who), std::string::npos) << who << " in:\n" << init.out;
  }
  EXPECT_EQ(init.out.find("NOT VALID"), std::string::npos) << init.out;
  struct stat st {};
  ASSERT_EQ(::stat((d + "/drone3/key.pem").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const test::CommandResult again = test::RunTool("fpr-keys", "init --out " + d);
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("already holds a key set"), std::string::npos) << again.err;
  const test::CommandResult issue =
      test::RunTool("fpr-keys", "issue --keys " + d + " --name spare1 --drone 1 --domain 7");
  EXPECT_EQ(issue.exit_code, 0) << issue.err;
  EXPECT_TRUE(fs::exists(d + "/spare1/permissions.p7s"));
  EXPECT_NE(test::ReadTextFile(d + "/spare1/permissions.xml").find("rt/fpr/drone1/zeta"), std::string::npos);
  const test::CommandResult show = test::RunTool("fpr-keys", "show " + d);
  EXPECT_EQ(show.exit_code, 0) << show.err;
  EXPECT_NE(show.out.find("spare1"), std::string::npos) << show.out;
  const test::CommandResult both = test::RunTool("fpr-keys", "issue --keys " + d + " --name x --drone 1 --operator");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("exactly one of --drone I and --operator"), std::string::npos) << both.err;
  // Revocation: the list is made, show marks the revoked one only.
  const test::CommandResult revoke = test::RunTool("fpr-keys", "revoke --keys " + d + " --name drone2");
  ASSERT_EQ(revoke.exit_code, 0) << revoke.out << revoke.err;
  EXPECT_TRUE(fs::exists(d + "/identity_crl.pem"));
  std::size_t revoked_lines = 0;
  for (std::size_t at = revoke.out.find("REVOKED"); at != std::string::npos; at = revoke.out.find("REVOKED", at + 1)) {
    ++revoked_lines;
  }
  EXPECT_EQ(revoked_lines, 1u) << revoke.out;
  const std::size_t line = revoke.out.rfind('\n', revoke.out.find("REVOKED"));
  EXPECT_NE(revoke.out.substr(line, revoke.out.find("REVOKED") - line).find("drone2"), std::string::npos) << revoke.out;
  EXPECT_EQ(test::RunTool("fpr-keys", "revoke --keys " + d + " --name drone9").exit_code, 2) << "no such participant";
  EXPECT_EQ(test::RunTool("fpr-keys", "show " + d + "/nothing").exit_code, 2);
  EXPECT_EQ(test::RunTool("fpr-keys", "init --out " + d + "2 --drones 0").exit_code, 2);
}

}  // namespace
}  // namespace fpr
