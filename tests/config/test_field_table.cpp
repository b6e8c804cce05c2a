// The config library on a config of its own, so each error branch is pinned once here, whatever
// the project's loaders do with it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "flatfloor/config/dat_records.hpp"
#include "flatfloor/config/field_table.hpp"
#include "flatfloor/config/toml_table.hpp"
#include "temp_dir.hpp"

namespace flatfloor::config {
namespace {

using ::testing::HasSubstr;

struct Sample {
  double mass = 1.0;
  int count = 2;
  std::array<double, 3> position{};
  std::array<int, 4> channels{1, 2, 3, 4};
};

using Field = config::Field<Sample>;

const Check one_or_two{"1 or 2", [](double v) { return v == 1.0 || v == 2.0; }};

std::size_t channel_count(const Sample& s) { return 2 * static_cast<std::size_t>(s.count); }

const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      {"body", "mass", 1, &positive,
       Field::RealSlot{[](Sample& s, std::size_t) -> double& { return s.mass; }}},
      {"body", "count", 1, &one_or_two,
       Field::IntegerSlot{[](Sample& s, std::size_t) -> int& { return s.count; }}},
      {"body", "position", 3, &finite,
       Field::RealSlot{[](Sample& s, std::size_t i) -> double& { return s.position[i]; }}},
      {"table", "channels", channel_count, &non_negative,
       Field::IntegerSlot{[](Sample& s, std::size_t i) -> int& { return s.channels[i]; }}},
  };
  return table;
}

// What a loader does with the library.
Sample load_toml(const std::filesystem::path& file) {
  const toml::table root = parse_toml_file(file);
  reject_unknown_keys(file, root, "", {"body", "table"});
  Sample s;
  for (std::string_view name : {"body", "table"}) {
    const auto& table = section(file, root, name);
    reject_unknown_keys(file, table, name, read_toml_fields(file, table, name, fields(), s));
  }
  return s;
}

const std::string good_toml =
    "[body]\n"
    "mass = 2.5\n"
    "count = 1\n"
    "position = [1.0, 2, 3.0]\n"
    "[table]\n"
    "channels = [7, 8]\n";

std::string error_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

class FieldTable : public tests::TempDirTest {
 protected:
  FieldTable() : TempDirTest("flatfloor-test-field-table") {}

  std::string toml_error(const std::string& from, const std::string& to) {
    const auto file = write("sample.toml", tests::replaced(good_toml, from, to));
    return error_of([&] { load_toml(file); });
  }
};

TEST(Field, AFixedOneIsAScalarAndAnythingElseAnArray) {
  const Sample s;
  EXPECT_EQ(fields()[0].component_name(0), "body.mass");
  EXPECT_EQ(fields()[2].component_name(1), "body.position[1]");
  EXPECT_EQ(fields()[3].count.of(s), 4u);
  EXPECT_TRUE(fields()[3].count.is_array());
  EXPECT_TRUE(fields()[3].is_integer());
  EXPECT_FALSE(fields()[2].is_integer());
}

TEST(Field, StoreChecksFirst) {
  Sample s;
  fields()[1].store(s, 0, 1.0, "here");
  EXPECT_EQ(s.count, 1);
  EXPECT_THAT(error_of([&] { fields()[1].store(s, 0, 3.0, "here"); }),
              HasSubstr("here: body.count: expected 1 or 2, got 3"));
  EXPECT_EQ(s.count, 1);
}

TEST(Field, ValidateNamesTheSourceAndTheComponent) {
  EXPECT_NO_THROW(validate_fields(fields(), Sample{}, "defaults"));
  Sample s;
  s.position[2] = INFINITY;
  EXPECT_EQ(error_of([&] { validate_fields(fields(), s, "built in"); }),
            "built in: body.position[2]: expected a finite number, got inf");
  s = Sample{};
  s.channels[3] = -1;
  EXPECT_EQ(error_of([&] { validate_fields(fields(), s, "built in"); }),
            "built in: table.channels[3]: expected a finite number >= 0, got -1");
}

TEST_F(FieldTable, TomlLoadsEveryFieldAndArrayLengthsFollowTheConfig) {
  const auto s = load_toml(write("sample.toml", good_toml));
  EXPECT_EQ(s.mass, 2.5);
  EXPECT_EQ(s.count, 1);
  EXPECT_EQ(s.position, (std::array<double, 3>{1.0, 2.0, 3.0}));
  EXPECT_EQ(s.channels, (std::array<int, 4>{7, 8, 3, 4}));
}

TEST_F(FieldTable, TomlFileThatCannotBeReadOrParsed) {
  EXPECT_EQ(error_of([&] { load_toml(dir_ / "absent.toml"); }),
            (dir_ / "absent.toml").string() + ": cannot open the file for reading");
  const auto file = write("broken.toml", "[body]\nmass = = 1\n");
  EXPECT_THAT(error_of([&] { load_toml(file); }), HasSubstr(file.string() + ":2: "));
}

TEST_F(FieldTable, TomlMissingOrMistypedTable) {
  EXPECT_THAT(toml_error("[table]\nchannels = [7, 8]\n", ""), HasSubstr("missing table [table]"));
  const auto file =
      write("sample.toml", "table = 1\n" + good_toml.substr(0, good_toml.find("[table]")));
  EXPECT_THAT(error_of([&] { load_toml(file); }),
              HasSubstr("sample.toml:1: 'table' must be a table"));
}

// Each error of a field's value, once; every message names file:line.
TEST_F(FieldTable, TomlValueErrorsSayWhatWasExpected) {
  struct Case {
    std::string from, to, message;
  };
  const Case cases[] = {
      {"mass = 2.5\n", "", "sample.toml:1: missing key 'mass' in [body]"},
      {"count = 1\n", "count = 1\nextra = 1\n", "sample.toml:4: unknown key 'body.extra'"},
      {"[body]\n", "extra = 1\n[body]\n", "sample.toml:1: unknown key 'extra'"},
      {"mass = 2.5", "mass = \"heavy\"",
       "sample.toml:2: body.mass: expected a number, got a string"},
      {"count = 1", "count = 1.0",
       "sample.toml:3: body.count: expected an integer, got a floating-point"},
      {"channels = [7, 8]", "channels = [7, 8.5]",
       "sample.toml:6: table.channels[1]: expected an integer, got a floating-point"},
      {"position = [1.0, 2, 3.0]", "position = [1.0, 2]",
       "sample.toml:4: body.position: expected an array of 3 numbers"},
      {"position = [1.0, 2, 3.0]", "position = 1.0",
       "sample.toml:4: body.position: expected an array of 3 numbers"},
      {"channels = [7, 8]", "channels = [7, 8, 9, 10]",
       "sample.toml:6: table.channels: expected an array of 2 integers"},
      {"mass = 2.5", "mass = nan",
       "sample.toml:2: body.mass: expected a finite number > 0, got nan"},
      {"position = [1.0, 2, 3.0]", "position = [1.0,\n-inf, 3.0]",
       "sample.toml:5: body.position[1]: expected a finite number, got -inf"},
      {"count = 1", "count = 3", "sample.toml:3: body.count: expected 1 or 2, got 3"},
  };
  for (const auto& c : cases) EXPECT_THAT(toml_error(c.from, c.to), HasSubstr(c.message)) << c.to;
}

// The .DAT records of body.mass and body.count, in that order.
const std::vector<Field> dat_fields(fields().begin(), fields().begin() + 2);

TEST_F(FieldTable, DatRecordsTakeTheLeadingNumberOnly) {
  DatReader reader(write("BODY.DAT", "  0.25D+01   MASS, KG\n1\tCOUNT\n\n  \n"));
  Sample s;
  EXPECT_TRUE(reader.read(dat_fields[0], s, 0));
  EXPECT_TRUE(reader.read(dat_fields[1], s, 0));
  EXPECT_EQ(s.mass, 2.5);
  EXPECT_EQ(s.count, 1);
  EXPECT_EQ(reader.records_read(), 2);
  EXPECT_EQ(reader.line_of_extra_record(), std::nullopt);
}

TEST_F(FieldTable, DatFileThatCannotBeOpened) {
  EXPECT_EQ(error_of([&] { DatReader reader(dir_ / "ABSENT.DAT"); }),
            (dir_ / "ABSENT.DAT").string() + ": cannot open the file for reading");
}

TEST_F(FieldTable, DatErrorsNameTheLine) {
  const auto read_all = [&](const std::string& text) {
    DatReader reader(write("BODY.DAT", text));
    Sample s;
    for (const auto& f : dat_fields) reader.read(f, s, 0);
  };
  EXPECT_THAT(error_of([&] { read_all("2.5\nheavy 1\n"); }),
              HasSubstr("BODY.DAT:2: body.count: expected a number first on the line, got "
                        "\"heavy 1\""));
  EXPECT_THAT(error_of([&] { read_all("-2.5\n1\n"); }),
              HasSubstr("BODY.DAT:1: body.mass: expected a finite number > 0, got -2.5"));
}

TEST_F(FieldTable, DatTooFewOrTooManyRecordsAreReportedToTheCaller) {
  DatReader short_file(write("SHORT.DAT", "2.5\n"));
  Sample s;
  EXPECT_TRUE(short_file.read(dat_fields[0], s, 0));
  EXPECT_FALSE(short_file.read(dat_fields[1], s, 0));
  EXPECT_EQ(short_file.records_read(), 1);

  DatReader long_file(write("LONG.DAT", "2.5\n1\n\n7\n"));
  for (const auto& f : dat_fields) EXPECT_TRUE(long_file.read(f, s, 0));
  EXPECT_EQ(long_file.line_of_extra_record(), 4);
}

}  // namespace
}  // namespace flatfloor::config
