// Every output file's writer (flatfloor/log/output.hpp): a regular file is replaced whole or not
// at all; a FIFO, a device or a symlink is written, never replaced; every failed write names the
// path. /dev/full is only ever reached through a symlink in the test's folder, so that a writer
// that replaced what it was given would replace the link, never the device.
#include "flatfloor/log/output.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <iterator>
#include <stdexcept>
#include <string>

#include "fifo_reader.hpp"
#include "temp_dir.hpp"

namespace flatfloor::log {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class OutputFiles : public tests::TempDirTest {
 protected:
  OutputFiles() : TempDirTest("flatfloor-output") {}

  // Only the files the test made: no temporary file left behind.
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
};

bool full_device_present() {
  struct stat st {};
  return ::stat("/dev/full", &st) == 0 && S_ISCHR(st.st_mode);
}

TEST_F(OutputFiles, ARegularFileIsReplacedWholeOnlyWhenComplete) {
  const auto file = write("out.csv", "old\n");
  fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  {
    OutputFile out(file);
    out.write("half of the new");
  }  // never committed: as if the writer had failed
  EXPECT_EQ(tests::read_text(file), "old\n");
  EXPECT_EQ(entries(), 1U);
  write_output(file, [](std::ostream& out) { out << "new\n"; });
  EXPECT_EQ(tests::read_text(file), "new\n");
  EXPECT_EQ(fs::status(file).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  write_output(dir_ / "fresh.csv", [](std::ostream& out) { out << "x"; });
  EXPECT_EQ(tests::read_text(dir_ / "fresh.csv"), "x");
  EXPECT_EQ(entries(), 2U);
}

TEST_F(OutputFiles, ASymlinkStaysAndItsTargetGetsTheData) {
  fs::create_directories(dir_ / "data");
  write("data/target.csv", "old\n");
  fs::create_symlink("data/target.csv", dir_ / "link.csv");
  write_output(dir_ / "link.csv", [](std::ostream& out) { out << "new\n"; });
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.csv"));
  EXPECT_EQ(tests::read_text(dir_ / "data" / "target.csv"), "new\n");
  // A dangling link: its target is created.
  fs::create_symlink("data/later.csv", dir_ / "dangling.csv");
  write_output(dir_ / "dangling.csv", [](std::ostream& out) { out << "made\n"; });
  EXPECT_TRUE(fs::is_symlink(dir_ / "dangling.csv"));
  EXPECT_EQ(tests::read_text(dir_ / "data" / "later.csv"), "made\n");
}

TEST_F(OutputFiles, AFifoStaysAFifoAndReceivesTheData) {
  const auto fifo = dir_ / "pipe";
  tests::FifoReader reader(fifo);
  // More than a pipe holds, so the writer must wait for the reader on the way.
  const std::string text(200 * 1024, 'x');
  write_output(fifo, [&](std::ostream& out) { out << text; });
  EXPECT_EQ(reader.finish(), text);
  EXPECT_TRUE(fs::is_fifo(fifo));
}

TEST_F(OutputFiles, AFullDeviceIsAnErrorNamingThePath) {
  if (!full_device_present()) GTEST_SKIP() << "no /dev/full character device here";
  const auto link = dir_ / "full";
  fs::create_symlink("/dev/full", link);
  try {
    write_output(link, [](std::ostream& out) { out << "rows\n"; });
    ADD_FAILURE() << "writing to /dev/full succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(link.string() + ": write failed: No space left on device"));
  }
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(fs::read_symlink(link), "/dev/full");
}

TEST_F(OutputFiles, WhatCannotBeWrittenIsNamed) {
  const auto nowhere = dir_ / "no-such-dir" / "out.csv";
  try {
    write_output(nowhere, [](std::ostream& out) { out << "x"; });
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(nowhere.string() + ": cannot create"));
  }
  try {
    write_output(dir_, [](std::ostream& out) { out << "x"; });
    ADD_FAILURE() << "wrote over a folder";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir_.string() + ": cannot write: Is a directory"));
  }
  EXPECT_THROW(OutputFile(""), std::runtime_error);
}

}  // namespace
}  // namespace flatfloor::log
