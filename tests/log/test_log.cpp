// The run log: the byte layout of docs/log.md, round trips, and what the reader does with a torn
// or damaged file (stops at the first bad record, says where, keeps everything before it).

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <bit>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>

#include "flatfloor/log/log.hpp"
#include "log_files.hpp"
#include "temp_dir.hpp"

namespace flatfloor::log {
namespace {

using testing::Bytes;
using testing::put16;
using testing::put64;
using testing::put_text;
using testing::read_bytes;
using testing::record;
using testing::write_bytes;

class RunLog : public tests::TempDirTest {
 protected:
  RunLog() : TempDirTest("flatfloor-test-log") {}
  std::string path(const std::string& name = "run.fflog") const { return (dir_ / name).string(); }
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](double x, double y) {
           return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y);
         });
}

void expect_same(const Sample& got, const Sample& want, std::size_t index) {
  EXPECT_EQ(got.stream, want.stream) << "sample " << index;
  EXPECT_EQ(got.t_ns, want.t_ns) << "sample " << index;
  EXPECT_TRUE(same_bits(got.values, want.values)) << "sample " << index;
  EXPECT_EQ(got.bytes, want.bytes) << "sample " << index;
}

struct ReadBack {
  std::unique_ptr<Reader> reader;
  std::vector<Sample> samples;
};

ReadBack read_all(const std::string& file) {
  ReadBack out{std::make_unique<Reader>(file), {}};
  while (auto sample = out.reader->next()) out.samples.push_back(std::move(*sample));
  return out;
}

std::string where(std::uint64_t record, std::uintmax_t offset) {
  return "record " + std::to_string(record) + " at byte offset " + std::to_string(offset) + ": ";
}

const StreamSpec state{"plant.state", {{"x", "m"}, {"y", "m"}, {"yaw", "rad"}}, false};
const StreamSpec frames{"link.frames", {{"seq", ""}}, true};

// The example of docs/log.md, byte for byte, CRCs included.
TEST_F(RunLog, FileIsTheDocumentedBytes) {
  {
    Writer writer(path(), "doc");
    const StreamId id = writer.declare({"s", {{"x", "m"}}, true});
    const double value = 1.5;
    const std::uint8_t frame[] = {0xAB, 0xCD};
    writer.write(id, 1'000'000'000, {&value, 1}, frame);
  }
  const Bytes expected = {
      // file header: magic, version 1, producer "doc", CRC-32C
      0x89, 0x46, 0x46, 0x4C, 0x4F, 0x47, 0x0D, 0x0A, 0x01, 0x00, 0x03, 0x00, 0x64, 0x6F, 0x63,
      0xFE, 0x7D, 0x3A, 0xA1,
      // declaration: body 9 bytes, type 1, stream 0 | flags bytes, "s", 1 column, "x", "m" | CRC
      0x09, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x01, 0x73, 0x01, 0x00, 0x01, 0x78,
      0x01, 0x6D, 0x7A, 0x56, 0x7E, 0x0E,
      // sample: body 20 bytes, type 2, stream 0 | t 1e9 ns, 1 value, 1.5, bytes AB CD | CRC
      0x14, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00, 0xCA, 0x9A, 0x3B, 0x00, 0x00, 0x00,
      0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF8, 0x3F, 0xAB, 0xCD, 0x66, 0x63,
      0xF5, 0x7E};
  EXPECT_EQ(read_bytes(path()), expected);
  // The same file from the document's rules, through the test's own encoder.
  Bytes rebuilt = testing::file_header("doc");
  Bytes declaration = {0x01};
  put_text(declaration, "s");
  put16(declaration, 1);
  put_text(declaration, "x");
  put_text(declaration, "m");
  const Bytes d = record(1, 0, declaration);
  rebuilt.insert(rebuilt.end(), d.begin(), d.end());
  Bytes sample;
  put64(sample, 1'000'000'000);
  put16(sample, 1);
  put64(sample, std::bit_cast<std::uint64_t>(1.5));
  sample.push_back(0xAB);
  sample.push_back(0xCD);
  const Bytes s = record(2, 0, sample);
  rebuilt.insert(rebuilt.end(), s.begin(), s.end());
  EXPECT_EQ(rebuilt, expected);
}

TEST_F(RunLog, RoundTripOfManyStreams) {
  std::mt19937_64 rng(20260601);
  std::vector<StreamSpec> specs;
  for (int i = 0; i < 12; ++i) {
    StreamSpec spec{"stream-" + std::to_string(i) + ".v", {}, i % 3 == 0};
    for (int c = 0; c < 1 + i * 4; ++c)
      spec.columns.push_back({"c" + std::to_string(c), c % 2 == 0 ? "m" : ""});
    specs.push_back(spec);
  }
  specs.push_back({"plant.counters", {}, false});
  for (int c = 1; c <= 40; ++c) specs.back().columns.push_back({"ch" + std::to_string(c), "count"});

  // Values a log must keep bit for bit: NaNs with payloads and sign, infinities, -0, subnormals.
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(),
                             -std::numeric_limits<double>::quiet_NaN(),
                             std::bit_cast<double>(0x7FF4000000000123ULL),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             -0.0,
                             std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::lowest()};
  const std::int64_t times[] = {std::numeric_limits<std::int64_t>::min(), -1, 0,
                                std::numeric_limits<std::int64_t>::max()};
  std::vector<Sample> written;
  {
    Writer writer(path(), "flatfloor-test");
    std::vector<StreamId> ids;
    for (const StreamSpec& spec : specs) ids.push_back(writer.declare(spec));
    for (int k = 0; k < 5000; ++k) {
      Sample sample;
      sample.stream = ids[rng() % ids.size()];
      sample.t_ns = k < 4 ? times[k] : static_cast<std::int64_t>(rng());
      for (std::size_t c = 0; c < specs[sample.stream].columns.size(); ++c) {
        sample.values.push_back(rng() % 7 == 0 ? specials[rng() % std::size(specials)]
                                               : std::bit_cast<double>(rng() & 0x7FEFFFFFFFFFFFFFULL) *
                                                     (rng() % 2 == 0 ? 1 : -1));
      }
      if (specs[sample.stream].bytes) {
        sample.bytes.resize(rng() % 80);
        for (auto& byte : sample.bytes) byte = static_cast<std::uint8_t>(rng());
      }
      writer.write(sample.stream, sample.t_ns, sample.values, sample.bytes);
      written.push_back(sample);
      if (rng() % 50 == 0) writer.flush();
    }
  }
  Reader reader(path());
  EXPECT_EQ(reader.producer(), "flatfloor-test");
  std::size_t k = 0;
  while (auto sample = reader.next()) {
    ASSERT_LT(k, written.size());
    expect_same(*sample, written[k], k);
    ++k;
  }
  EXPECT_EQ(k, written.size());
  EXPECT_EQ(reader.stop_reason(), "");
  ASSERT_EQ(reader.streams().size(), specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    EXPECT_EQ(reader.streams()[i].name, specs[i].name);
    EXPECT_EQ(reader.streams()[i].bytes, specs[i].bytes);
    ASSERT_EQ(reader.streams()[i].columns.size(), specs[i].columns.size());
    for (std::size_t c = 0; c < specs[i].columns.size(); ++c) {
      EXPECT_EQ(reader.streams()[i].columns[c].name, specs[i].columns[c].name);
      EXPECT_EQ(reader.streams()[i].columns[c].unit, specs[i].columns[c].unit);
    }
  }

  std::string warning = "untouched";
  const auto counters = read_stream(path(), "plant.counters", &warning);
  EXPECT_EQ(warning, "");
  std::vector<Sample> want;
  std::copy_if(written.begin(), written.end(), std::back_inserter(want),
               [](const Sample& s) { return s.stream == 12; });
  ASSERT_EQ(counters.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) expect_same(counters[i], want[i], i);
}

TEST_F(RunLog, BytesStreamsKeepEveryFrame) {
  std::vector<Bytes> sent;
  {
    Writer writer(path(), "flatfloor-test");
    const StreamId id = writer.declare(frames);
    const StreamId plain = writer.declare(state);
    std::mt19937 rng(7);
    for (std::size_t n = 0; n <= 300; ++n) {
      Bytes frame(n);
      for (auto& byte : frame) byte = static_cast<std::uint8_t>(rng());
      const double seq = static_cast<double>(n);
      writer.write(id, static_cast<std::int64_t>(n) * 100'000'000, {&seq, 1}, frame);
      sent.push_back(frame);
      const double xyz[] = {1, 2, 3};
      writer.write(plain, static_cast<std::int64_t>(n), xyz);
    }
    // The largest frame the format takes, and one byte more refused.
    const double seq = -1;
    Bytes big(max_sample_bytes, 0x5A);
    writer.write(id, 0, {&seq, 1}, big);
    sent.push_back(big);
    big.push_back(0);
    EXPECT_THROW(writer.write(id, 0, {&seq, 1}, big), std::invalid_argument);
  }
  std::string warning;
  const auto got = read_stream(path(), "link.frames", &warning);
  EXPECT_EQ(warning, "");
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(got[i].bytes, sent[i]) << i;
  for (const Sample& sample : read_stream(path(), "plant.state")) EXPECT_TRUE(sample.bytes.empty());
}

// A crash in the middle of the last record: at every byte of it the reader gives back all that
// came before, and says the record is torn and where it starts.
TEST_F(RunLog, TornLastRecordAtEveryByte) {
  std::vector<Sample> before;
  std::uintmax_t good = 0;
  {
    Writer writer(path(), "flatfloor-test");
    const StreamId s = writer.declare(state);
    const StreamId f = writer.declare(frames);
    for (int k = 0; k < 20; ++k) {
      const double xyz[] = {0.1 * k, -0.2 * k, 0.01 * k};
      writer.write(s, k * 100'000'000LL, xyz);
      before.push_back({s, k * 100'000'000LL, {xyz, xyz + 3}, {}});
    }
    writer.flush();
    good = std::filesystem::file_size(path());
    const double seq = 21;
    const std::uint8_t frame[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    writer.write(f, 2'000'000'000, {&seq, 1}, frame);
  }
  const Bytes whole = read_bytes(path());
  ASSERT_GT(whole.size(), good);
  const std::uint64_t last_record = 2 + 20 + 1;  // two declarations, 20 samples, then the frame
  for (std::size_t cut = good; cut < whole.size(); ++cut) {
    const std::string torn = path("torn-" + std::to_string(cut));
    write_bytes(torn, Bytes(whole.begin(), whole.begin() + static_cast<long>(cut)));
    const auto [reader, got] = read_all(torn);
    ASSERT_EQ(got.size(), before.size()) << "cut at " << cut;
    for (std::size_t i = 0; i < got.size(); ++i) expect_same(got[i], before[i], i);
    EXPECT_EQ(reader->streams().size(), 2U);
    if (cut == good) {
      EXPECT_EQ(reader->stop_reason(), "") << "a cut between records is a clean end";
      continue;
    }
    EXPECT_EQ(reader->stop_offset(), good) << "cut at " << cut;
    EXPECT_EQ(reader->stop_record(), last_record) << "cut at " << cut;
    const std::string& why = reader->stop_reason();
    EXPECT_NE(why.find(torn), std::string::npos) << why;
    EXPECT_NE(why.find(where(last_record, good)), std::string::npos) << why;
    EXPECT_NE(why.find("torn last record"), std::string::npos) << why;
    EXPECT_FALSE(reader->next()) << "a stopped reader stays stopped";
  }
}

// Damage inside the file, as a bad disk or a stray write would leave it: whatever byte of a middle
// record is hit, in either bit, the read stops at that record and keeps every one before it.
TEST_F(RunLog, DamageInTheMiddleStopsThere) {
  std::vector<std::uintmax_t> ends;  // file size after each record
  std::vector<Sample> samples;
  {
    Writer writer(path(), "flatfloor-test");
    const StreamId s = writer.declare(state);
    writer.flush();
    ends.push_back(std::filesystem::file_size(path()));
    for (int k = 0; k < 40; ++k) {
      const double xyz[] = {1.0 * k, 2.0 * k, 3.0 * k};
      writer.write(s, k, xyz);
      samples.push_back({s, k, {xyz, xyz + 3}, {}});
      writer.flush();
      ends.push_back(std::filesystem::file_size(path()));
    }
  }
  const Bytes whole = read_bytes(path());
  // Sample `hit` is record hit + 2 (the declaration is record 1) and starts where record hit + 1
  // ends.
  const std::size_t hit = 20;
  const std::uint64_t number = hit + 2;
  const std::uintmax_t start = ends[hit];
  for (std::size_t at = start; at < ends[hit + 1]; ++at) {
    for (const std::uint8_t bit : {0x01, 0x80}) {
      Bytes damaged = whole;
      damaged[at] ^= bit;
      const std::string file = path("damaged");
      write_bytes(file, damaged);
      const auto [reader, got] = read_all(file);
      ASSERT_EQ(got.size(), hit) << "byte " << at << " bit " << int{bit};
      for (std::size_t i = 0; i < got.size(); ++i) expect_same(got[i], samples[i], i);
      EXPECT_EQ(reader->stop_offset(), start);
      EXPECT_EQ(reader->stop_record(), number);
      EXPECT_NE(reader->stop_reason().find(where(number, start)), std::string::npos) << reader->stop_reason();
    }
  }
  // A flip in the body (here the first value) is caught by the CRC, and the message says so.
  Bytes damaged = whole;
  damaged[start + 8 + 10] ^= 0x10;
  write_bytes(path("damaged"), damaged);
  const auto [reader, got] = read_all(path("damaged"));
  EXPECT_NE(reader->stop_reason().find("CRC-32C mismatch"), std::string::npos) << reader->stop_reason();
}

TEST_F(RunLog, EmptyLogHasOnlyItsHeader) {
  { Writer writer(path(), "flatfloor-plant"); }
  EXPECT_EQ(std::filesystem::file_size(path()), 16U + 15U);
  Reader reader(path());
  EXPECT_EQ(reader.producer(), "flatfloor-plant");
  EXPECT_FALSE(reader.next());
  EXPECT_TRUE(reader.streams().empty());
  EXPECT_EQ(reader.stop_reason(), "");
}

void expect_reader_refuses(const std::string& file, const std::string& what) {
  try {
    Reader reader(file);
    ADD_FAILURE() << file << " was accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
  }
}

TEST_F(RunLog, BadFileHeaderIsRefusedByName) {
  expect_reader_refuses(path("missing"), "cannot open");
  expect_reader_refuses(write("empty", "").string(), "empty file");
  expect_reader_refuses(write("text.csv", "t [s],x [m]\n0,1\n").string(), "not a flatfloor run log");
  const Bytes header = testing::file_header("flatfloor-test");
  write_bytes(path("short"), Bytes(header.begin(), header.begin() + 5));
  expect_reader_refuses(path("short"), "file header truncated");
  write_bytes(path("short2"), Bytes(header.begin(), header.end() - 1));
  expect_reader_refuses(path("short2"), "file header truncated");
  write_bytes(path("v2"), testing::file_header("flatfloor-test", 2));
  expect_reader_refuses(path("v2"), "format version 2 is not supported: this build reads version 1");
  Bytes damaged = header;
  damaged[14] ^= 0x20;
  write_bytes(path("damaged"), damaged);
  expect_reader_refuses(path("damaged"), "file header CRC-32C mismatch");
  write_bytes(path("producer"), testing::file_header("bad\nname"));
  expect_reader_refuses(path("producer"), "producer");
}

TEST_F(RunLog, NeverOverwritesAFile) {
  write("run.fflog", "an earlier run");
  try {
    Writer writer(path(), "flatfloor-test");
    ADD_FAILURE() << "opened an existing file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path() + ": already exists"), std::string::npos) << e.what();
  }
  EXPECT_EQ(tests::read_text(path()), "an earlier run");
  { Writer writer(path("second"), "flatfloor-test"); }
  EXPECT_THROW(Writer(path("second"), "flatfloor-test"), std::runtime_error);
  EXPECT_THROW(Writer((dir_ / "no-such-dir" / "x").string(), "flatfloor-test"), std::runtime_error);
}

TEST_F(RunLog, WriterRefusesWhatTheFormatCannotSay) {
  EXPECT_THROW(Writer(path("p1"), ""), std::invalid_argument);
  EXPECT_THROW(Writer(path("p2"), "two\nlines"), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path("p1"))) << "a refused writer leaves no file";
  Writer writer(path(), "flatfloor-test");
  const StreamId s = writer.declare(state);
  const auto refused = [&](const StreamSpec& spec, const std::string& what) {
    try {
      writer.declare(spec);
      ADD_FAILURE() << spec.name << " was declared";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused(state, "declared twice");
  refused({"none", {}, false}, "no columns");
  refused({"a/b", {{"x", "m"}}, false}, "stream name \"a/b\" has byte 0x2f at 1");
  refused({".hidden", {{"x", "m"}}, false}, "starts with '.'");
  refused({"", {{"x", "m"}}, false}, "stream name is empty");
  refused({std::string(256, 'a'), {{"x", "m"}}, false}, "too long");
  refused({"c", {{"t", "s"}}, false}, "reserved");
  refused({"c", {{"x,y", "m"}}, false}, "column name");
  refused({"c", {{"x", "m[1]"}}, false}, "unit");
  refused({"c", {{"x", "m"}, {"x", "rad"}}, false}, "column \"x\" twice");
  refused({"c", std::vector<Column>(max_columns + 1, {"x", ""}), false}, "columns");

  const double two[] = {1, 2};
  const double three[] = {1, 2, 3};
  const std::uint8_t frame[] = {1};
  EXPECT_THROW(writer.write(s, 0, two), std::invalid_argument);
  EXPECT_THROW(writer.write(s, 0, three, frame), std::invalid_argument);
  EXPECT_THROW(writer.write(7, 0, three), std::invalid_argument);
  writer.write(s, 5, three);
  writer.flush();
  // The refused writes left nothing behind: the file holds the declaration and one sample.
  const auto [reader, got] = read_all(path());
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].t_ns, 5);
  EXPECT_EQ(reader->stop_reason(), "");
}

TEST_F(RunLog, DestructorAndFullBufferFlush) {
  {
    Writer writer(path(), "flatfloor-test");
    const StreamId s = writer.declare(state);
    const double xyz[] = {1, 2, 3};
    const auto header = std::filesystem::file_size(path());
    // Each sample is 46 bytes: past Writer::auto_flush_bytes the writer flushes by itself.
    const int samples = static_cast<int>(Writer::auto_flush_bytes / 46) + 2;
    for (int k = 0; k < samples; ++k) writer.write(s, k, xyz);
    EXPECT_GT(std::filesystem::file_size(path()), header);
    for (int k = 0; k < 10; ++k) writer.write(s, samples + k, xyz);
  }
  const auto [reader, got] = read_all(path());
  EXPECT_EQ(got.size(), Writer::auto_flush_bytes / 46 + 2 + 10);
  EXPECT_EQ(reader->stop_reason(), "");
}

// The file-size limit makes the kernel take part of a write and then refuse (EFBIG): the writer
// reports it, keeps what is left, and a later flush completes the file exactly.
TEST_F(RunLog, InterruptedFlushResumesExactly) {
  struct rlimit saved {};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = signal(SIGXFSZ, SIG_IGN);
  std::vector<Sample> samples;
  {
    Writer writer(path(), "flatfloor-test");
    const StreamId s = writer.declare(state);
    for (int k = 0; k < 300; ++k) {
      const double xyz[] = {0.5 * k, 1.0, 2.0};
      writer.write(s, k, xyz);
      samples.push_back({s, k, {xyz, xyz + 3}, {}});
    }
    struct rlimit small = saved;
    small.rlim_cur = 5000;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    try {
      writer.flush();
      ADD_FAILURE() << "a flush past the file-size limit succeeded";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path() + ": write failed"), std::string::npos) << e.what();
    }
    EXPECT_EQ(std::filesystem::file_size(path()), 5000U);
    {
      // What is on disk so far reads as a torn log.
      const auto [reader, got] = read_all(path());
      EXPECT_FALSE(got.empty());
      EXPECT_NE(reader->stop_reason().find("torn last record"), std::string::npos) << reader->stop_reason();
    }
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &saved), 0);
    writer.flush();
  }
  signal(SIGXFSZ, old_handler);
  const auto [reader, got] = read_all(path());
  ASSERT_EQ(got.size(), samples.size());
  for (std::size_t i = 0; i < got.size(); ++i) expect_same(got[i], samples[i], i);
  EXPECT_EQ(reader->stop_reason(), "");
}

// Records that pass their CRC but break the format's rules (a writer bug or a foreign file):
// each stops the read there, naming the record and what is wrong.
class RunLogBadRecords : public RunLog {
 protected:
  // A good start (the declaration of `state`, one sample), then `tail`; returns the start's size.
  std::uintmax_t log_with(const Bytes& tail) {
    {
      Writer writer(path(), "flatfloor-test");
      const StreamId s = writer.declare(state);
      const double xyz[] = {1, 2, 3};
      writer.write(s, 1, xyz);
    }
    const std::uintmax_t good = std::filesystem::file_size(path());
    Bytes bytes = read_bytes(path());
    bytes.insert(bytes.end(), tail.begin(), tail.end());
    write_bytes(path(), bytes);
    return good;
  }
  void expect_stop(const Bytes& tail, const std::string& what) {
    std::filesystem::remove(path());
    const std::uintmax_t good = log_with(tail);
    const auto [reader, got] = read_all(path());
    EXPECT_EQ(got.size(), 1U) << what;
    EXPECT_EQ(reader->stop_offset(), good) << what;
    EXPECT_EQ(reader->stop_record(), 3U) << what;
    const std::string& why = reader->stop_reason();
    EXPECT_NE(why.find(path() + ": " + where(3, good)), std::string::npos) << why;
    EXPECT_NE(why.find(what), std::string::npos) << why;
  }
};

Bytes sample_body(std::int64_t t, std::vector<double> values, const Bytes& bytes = {}) {
  Bytes body;
  put64(body, static_cast<std::uint64_t>(t));
  put16(body, static_cast<std::uint16_t>(values.size()));
  for (const double v : values) put64(body, std::bit_cast<std::uint64_t>(v));
  body.insert(body.end(), bytes.begin(), bytes.end());
  return body;
}

Bytes declaration_body(std::uint8_t flags, const std::string& name, const std::vector<Column>& columns) {
  Bytes body = {flags};
  put_text(body, name);
  put16(body, static_cast<std::uint16_t>(columns.size()));
  for (const Column& c : columns) {
    put_text(body, c.name);
    put_text(body, c.unit);
  }
  return body;
}

TEST_F(RunLogBadRecords, EachStopsTheReadWithItsReason) {
  expect_stop(record(2, 1, sample_body(2, {1})), "sample for undeclared stream id 1 (1 streams declared)");
  expect_stop(record(2, 0, sample_body(2, {1, 2})),
              "sample of stream \"plant.state\" carries 2 values, its declaration has 3 columns");
  expect_stop(record(2, 0, sample_body(2, {1, 2, 3}, {0xFF})), "has 1 bytes after its values");
  Bytes short_body = sample_body(2, {1, 2, 3});
  short_body.resize(short_body.size() - 8);
  expect_stop(record(2, 0, short_body), "too short for its 3 values");
  expect_stop(record(2, 0, {1, 2, 3}), "shorter than its 10-byte head");
  expect_stop(record(9, 0, sample_body(2, {1, 2, 3})), "unknown record type 9");
  expect_stop(record(1, 5, declaration_body(0, "other", {{"x", "m"}})),
              "declaration of stream id 5 out of order");
  expect_stop(record(1, 1, declaration_body(0, "plant.state", {{"x", "m"}})), "declared a second time");
  expect_stop(record(1, 1, declaration_body(0x02, "other", {{"x", "m"}})), "unknown bits");
  expect_stop(record(1, 1, declaration_body(0, "../etc", {{"x", "m"}})), "bad declaration: stream name");
  expect_stop(record(1, 1, declaration_body(0, "other", {})), "declares 0 columns");
  Bytes cut = declaration_body(0, "other", {{"x", "m"}});
  cut.pop_back();
  expect_stop(record(1, 1, cut), "ends inside its column 1 unit");
  Bytes extra = declaration_body(0, "other", {{"x", "m"}});
  extra.push_back(0);
  expect_stop(record(1, 1, extra), "1 bytes after its last column");
  // A length over the format's limit is not believed (nor allocated for), whatever follows.
  Bytes huge;
  testing::put32(huge, 0x7FFFFFFF);
  put16(huge, 2);
  put16(huge, 0);
  expect_stop(huge, "body length 2147483647 is over the format's limit");
  // A length within the limit but past the end of the file: a torn record.
  Bytes long_record = record(2, 0, sample_body(2, {1, 2, 3}));
  long_record[0] = 0xFF;
  expect_stop(long_record, "torn last record");
}

TEST_F(RunLog, ReadStreamNamesWhatIsThere) {
  {
    Writer writer(path(), "flatfloor-test");
    writer.declare(state);
    writer.declare(frames);
  }
  try {
    read_stream(path(), "plant.dacs");
    ADD_FAILURE() << "found a stream that is not there";
  } catch (const std::runtime_error& e) {
    const std::string expected =
        path() + ": no stream \"plant.dacs\" in it (streams: plant.state, link.frames)";
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  EXPECT_TRUE(read_stream(path(), "link.frames").empty());
  // A torn tail comes back through the warning.
  Bytes bytes = read_bytes(path());
  bytes.push_back(0x01);
  write_bytes(path(), bytes);
  std::string warning;
  EXPECT_TRUE(read_stream(path(), "plant.state", &warning).empty());
  EXPECT_NE(warning.find("torn last record"), std::string::npos) << warning;
}

}  // namespace
}  // namespace flatfloor::log
