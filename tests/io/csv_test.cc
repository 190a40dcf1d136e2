// CSV files: columns by name, bad cells named, numbers that read back exactly.
#include "fpr/io/csv.h"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/common/config.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;

TEST(Csv, ReadsByColumnNameAndNamesBadCells) {
  const std::string path = test::TempPath("t.csv");
  std::ofstream(path) << "file, t_ns\nimages/a.png,10\n\nimages/b.png , 20\r\n";
  const CsvTable t = CsvTable::Load(path);
  ASSERT_EQ(t.Rows(), 2u);
  EXPECT_EQ(t.Cell(1, t.Column("file")), "images/b.png");
  EXPECT_EQ(t.Int64(1, t.Column("t_ns")), 20);
  test::ExpectConfigError([&] { (void)t.Column("x"); }, "no column 'x' (columns: file, t_ns)");
  std::ofstream(path) << "t_ns,v\n1,2.5\n2,abc\n";
  const CsvTable bad = CsvTable::Load(path);
  EXPECT_EQ(bad.Double(0, 1), 2.5);
  test::ExpectConfigError([&] { (void)bad.Double(1, 1); }, path + ":3: column 'v': 'abc' is not a number");
  std::ofstream(path) << "a,b\n1\n";
  test::ExpectConfigError([&] { (void)CsvTable::Load(path); }, path + ":2: 1 fields where the header has 2");
  test::ExpectConfigError([&] { (void)CsvTable::Load("/no/such.csv"); }, "/no/such.csv: cannot open");
  // A second column of a name would be shadowed by the first (the CSV fuzz target checks this too).
  std::ofstream(path) << "t_ns,x,t_ns\n1,2,3\n";
  test::ExpectConfigError([&] { (void)CsvTable::Load(path); },
                          path + ":1: column 't_ns' appears twice in the header (columns 1 and 3)");
}

TEST(Csv, NumbersRoundTripExactly) {
  const std::string path = test::TempPath("n.csv");
  const double values[] = {0.1, -1e-300, 123456789.123456789, std::numbers::pi};
  {
    CsvWriter w(path, {"v"});
    for (double v : values) w.Row({CsvWriter::Num(v)});
    EXPECT_THROW(w.Row({"a,b"}), std::invalid_argument);
    EXPECT_THROW(w.Row({"1", "2"}), std::invalid_argument);
  }
  const CsvTable t = CsvTable::Load(path);
  ASSERT_EQ(t.Rows(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(t.Double(i, 0), values[i]);
}

}  // namespace
}  // namespace fpr::io
