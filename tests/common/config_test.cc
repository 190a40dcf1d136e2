#include "fpr/common/config.h"
#include "fpr/common/files.h"

#include <gtest/gtest.h>

#include <cmath>

#include <unistd.h>
#include <cstdio>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fpr {
namespace {

// Expects a ConfigError whose message contains every one of `parts`.
template <typename F>
void ExpectConfigError(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

const char* kText = R"(
name: test
mass: 1.5
count: 3
flag: true
kind: beta
vec: [1, 2, 3]
diag: [1, 2, 3]
full: [[1, 0, 0], [0, 2, 0], [0, 0, 3]]
nested:
  inner: [4, 5]
)";

TEST(Config, ReadsTypedValues) {
  const ConfigNode root = ConfigNode::LoadString(kText, "t.yaml");
  EXPECT_EQ(root.GetString("name"), "test");
  EXPECT_DOUBLE_EQ(root.GetDouble("mass", Range::Positive()), 1.5);
  EXPECT_EQ(root.GetInt("count", 0, 10), 3);
  EXPECT_TRUE(root.Child("flag").AsBool());
  EXPECT_EQ(root.Child("kind").AsEnum({"alpha", "beta"}), "beta");
  EXPECT_EQ(root.GetVector3("vec"), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(root.Child("diag").AsMatrix3(), root.Child("full").AsMatrix3());
  EXPECT_EQ(root.Child("nested").Child("inner").AsDoubleList(Range::Any(), 2), (std::vector<double>{4, 5}));
  EXPECT_TRUE(root.Has("mass"));
  EXPECT_FALSE(root.Has("missing"));
  EXPECT_FALSE(root.OptionalChild("missing").has_value());
}

TEST(Config, ErrorsNameFileLineKeyAndRange) {
  const ConfigNode root = ConfigNode::LoadString(kText, "t.yaml");
  ExpectConfigError([&] { root.GetDouble("mass", Range::Closed(2, 3)); }, {"t.yaml:3", "'mass'", "1.5", "in [2, 3]"});
  ExpectConfigError([&] { root.GetDouble("name"); }, {"t.yaml:2", "'name'", "'test' is not a finite number"});
  ExpectConfigError([&] { root.GetInt("mass"); }, {"'mass'", "not an integer"});
  ExpectConfigError([&] { root.GetInt("count", 5, 9); }, {"'count'", "[5, 9]"});
  ExpectConfigError([&] { root.Child("missing"); }, {"t.yaml", "missing required key 'missing'"});
  ExpectConfigError([&] { root.Child("nested").Child("inner").AsDoubleList(Range::Any(), 3); },
                    {"'nested.inner'", "expected 3 numbers, got 2"});
  ExpectConfigError([&] { root.Child("kind").AsEnum({"alpha", "gamma"}); }, {"'kind'", "alpha, gamma"});
  ExpectConfigError([&] { root.Child("vec").At(1).AsDouble(Range::Closed(5, 6)); }, {"'vec[1]'"});
  ExpectConfigError(
      [&] {
        root.ExpectOnlyKeys({"name", "mass"});
      },
      {"unknown key 'count'", "allowed here: name, mass"});
}

TEST(Config, RejectsNonFiniteNumbers) {
  const ConfigNode root = ConfigNode::LoadString("a: .nan\nb: .inf\nc: 1e999\n", "nf.yaml");
  ExpectConfigError([&] { root.GetDouble("a"); }, {"'a'", "not a finite number"});
  ExpectConfigError([&] { root.GetDouble("b"); }, {"'b'", "not a finite number"});
  ExpectConfigError([&] { root.GetDouble("c"); }, {"'c'", "not a finite number"});
}

TEST(Config, RangeDescriptions) {
  EXPECT_EQ(Range::Positive().Describe(), "> 0");
  EXPECT_EQ(Range::NonNegative().Describe(), ">= 0");
  EXPECT_EQ(Range::Open(0, 180).Describe(), "in (0, 180)");
  EXPECT_TRUE(Range::Closed(1, 2).Contains(2));
  EXPECT_FALSE(Range::Open(1, 2).Contains(2));
  EXPECT_FALSE(Range::Any().Contains(std::numeric_limits<double>::quiet_NaN()));
}

// Aliases are fine in moderation; a nest of them that would expand to
// billions of nodes (a 3 KB "billion laughs") is refused from the parser's
// events, before any tree is built or walked.
TEST(Config, AnAliasBombIsRefusedAndModestAliasesAreKept) {
  const ConfigNode ok = ConfigNode::LoadString("base: &b [1, 2, 3]\ncopy: *b\n", "ok.yaml");
  EXPECT_EQ(ok.Child("copy").AsVector3(), Eigen::Vector3d(1, 2, 3));
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 9; ++k) {
    bomb += "a" + std::to_string(k) + ": &a" + std::to_string(k) + " [";
    for (int j = 0; j < 10; ++j) bomb += (j ? ", *a" : "*a") + std::to_string(k - 1);
    bomb += "]\n";
  }
  ASSERT_LT(bomb.size(), 3000u);
  ExpectConfigError([&] { ConfigNode::LoadString(bomb, "bomb.yaml"); }, {"bomb.yaml", "alias bomb"});
}

// Files a loader may read, and files a writer may replace: only regular ones.
TEST(Files, OnlyRegularFilesAreReadOrReplaced) {
  ExpectConfigError([] { ReadRegularFile("/dev/zero", 1024, "YAML file"); }, {"/dev/zero", "character device"});
  ExpectConfigError([] { ConfigNode::LoadFile("/dev/urandom"); }, {"/dev/urandom", "not a regular file"});
  const std::string dir = testing::TempDir() + "files_test_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  ExpectConfigError([&] { WriteFileAtomically(dir, "x"); }, {dir, "is a folder"});
  ExpectConfigError([] { WriteFileAtomically("/dev/null", "x"); }, {"/dev/null", "character device"});
  std::ofstream(dir + "/target") << "old";
  std::filesystem::create_symlink(dir + "/target", dir + "/link");
  ExpectConfigError([&] { WriteFileAtomically(dir + "/link", "new"); }, {"symbolic link"});
  WriteFileAtomically(dir + "/secret", "k", 0600);
  EXPECT_EQ(std::filesystem::status(dir + "/secret").permissions() & std::filesystem::perms::all,
            std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  WriteFileAtomically(dir + "/target", "new");
  std::ifstream in(dir + "/target");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "new");
  ExpectConfigError([&] { ReadRegularFile(dir + "/target", 2, "file"); }, {"3 bytes", "more than the 2"});
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 3)
      << "no temporary left";
  std::filesystem::remove_all(dir);
}

TEST(Config, FileErrors) {
  ExpectConfigError([] { ConfigNode::LoadFile("/nonexistent/robot.yaml"); },
                    {"/nonexistent/robot.yaml", "cannot open"});
  ExpectConfigError([] { ConfigNode::LoadString("", "empty.yaml"); }, {"empty.yaml", "empty"});
  ExpectConfigError([] { ConfigNode::LoadString("a: [1, 2\nb: 3\n", "bad.yaml"); }, {"bad.yaml:", "not valid YAML"});
  ExpectConfigError([] { ConfigNode::LoadString("- 1\n- 2\n", "list.yaml"); }, {"list.yaml", "map"});

  const std::string path = testing::TempDir() + "config_test_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << "x: 2\n";
  EXPECT_DOUBLE_EQ(ConfigNode::LoadFile(path).GetDouble("x"), 2.0);
  std::remove(path.c_str());
  // A folder is not an empty file.
  ExpectConfigError([] { ConfigNode::LoadFile(testing::TempDir()); }, {"is a folder"});
}

// yaml-cpp keeps the first of two equal keys; every file kind goes through
// LoadString, which refuses them with both lines, at any depth.
TEST(Config, AKeyGivenTwiceIsRefusedWithBothLines) {
  ExpectConfigError([] { ConfigNode::LoadString("mass: 1\nlegs: 3\nmass: 2\n", "d.yaml"); },
                    {"d.yaml:3", "'mass' given twice", "first at line 1"});
  ExpectConfigError([] { ConfigNode::LoadString("a:\n  b: 1\n  c: 2\n  b: 3\n", "d.yaml"); },
                    {"d.yaml:4", "'a.b' given twice", "line 2"});
  ExpectConfigError([] { ConfigNode::LoadString("l:\n  - {x: 1, x: 2}\n", "d.yaml"); }, {"'l[0].x' given twice"});
  ExpectConfigError([] { ConfigNode::LoadString("{p: [0, 0, 0], p: [1, 1, 1]}\n", "d.yaml"); }, {"'p' given twice"});
  EXPECT_NO_THROW(ConfigNode::LoadString("a: {b: 1}\nc: {b: 2}\n", "ok.yaml"));  // the same key in two maps
}

// A map or a list as a key (YAML's "? " form): refused with the line, not
// yaml-cpp's bad conversion escaping the loader (the fuzz targets' find).
TEST(Config, AKeyThatIsNoNameIsRefused) {
  ExpectConfigError([] { ConfigNode::LoadString("mass: 1\n? [a, b]\n: 2\n", "d.yaml"); },
                    {"d.yaml:2", "not a plain name"});
  ExpectConfigError([] { ConfigNode::LoadString("legs:\n  ? {x: 1}\n  : 2\n", "d.yaml"); },
                    {"d.yaml:2", "in 'legs'", "not a plain name"});
}

// One pose rule for every file: {p, q}, q = [qw, qx, qy, qz] of unit norm
// within 1e-3, normalized on reading.
TEST(Config, PosesHaveOneRule) {
  const ConfigNode root = ConfigNode::LoadString(
      "a: {p: [1, 2, 3], q: [0.7071, 0.7071, 0, 0]}\n"
      "b: {p: [0, 0, 0], q: [0, 0, 0, 0]}\n"
      "c: {p: [0, 0, 0], q: [1, 0, 0]}\n"
      "d: {p: [0, 0, 0], q: [2, 0, 0, 0]}\n"
      "e: {p: [0, 0, 0], q: [1, 0, 0, 0], r: 1}\n",
      "poses.yaml");
  const Pose a = root.Child("a").AsPose();
  EXPECT_LT((a.translation() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-15);
  EXPECT_NEAR(Eigen::Quaterniond(a.linear()).norm(), 1.0, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(Eigen::Quaterniond(a.linear()),
                                   Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))),
              0.0, 1e-4);
  ExpectConfigError([&] { root.Child("b").AsPose(); }, {"'b.q'", "unit norm"});
  ExpectConfigError([&] { root.Child("c").AsPose(); }, {"'c.q'", "4"});
  ExpectConfigError([&] { root.Child("d").AsPose(); }, {"'d.q'", "unit norm"});
  ExpectConfigError([&] { root.Child("e").AsPose(); }, {"'e.r'", "unknown key"});
}

}  // namespace
// The one number parser: whole text, spaces around, locale-free, finite
// unless asked.
TEST(ParseNumber, WholeTextFiniteAndLocaleFree) {
  EXPECT_EQ(ParseNumber("0.25"), 0.25);
  EXPECT_EQ(ParseNumber(" -1e-3 "), -1e-3);
  EXPECT_EQ(ParseNumber("+2"), 2.0);
  EXPECT_FALSE(ParseNumber(""));
  EXPECT_FALSE(ParseNumber("1.5m"));
  EXPECT_FALSE(ParseNumber("1,5"));
  EXPECT_FALSE(ParseNumber("nan"));
  EXPECT_FALSE(ParseNumber("inf"));
  EXPECT_FALSE(ParseNumber("1e999"));
  EXPECT_TRUE(std::isnan(*ParseNumber("nan", true)));
  EXPECT_EQ(ParseInteger(" 42"), 42);
  EXPECT_FALSE(ParseInteger("4.2"));
  EXPECT_FALSE(ParseInteger("99999999999999999999"));
}

}  // namespace fpr
