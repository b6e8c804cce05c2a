// `flatfloor log csv`: the log's streams as one CSV each, for spreadsheets, the calibration and
// tools/plot_run.py.

#include <cmath>
#include <filesystem>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "flatfloor/log/log.hpp"
#include "flatfloor/log/output.hpp"

namespace flatfloor::log {
namespace {

// One stream's CSV: lines are formatted into `text` and written in large pieces.
class CsvFile {
 public:
  CsvFile(const std::string& path, const StreamSpec& spec) : file_(path), has_bytes_(spec.bytes) {
    auto out = std::back_inserter(text_);
    fmt::format_to(out, "t [s]");
    for (const Column& column : spec.columns) {
      if (column.unit.empty()) {
        fmt::format_to(out, ",{}", column.name);
      } else {
        fmt::format_to(out, ",{} [{}]", column.name, column.unit);
      }
    }
    if (spec.bytes) fmt::format_to(out, ",bytes");
    text_.push_back('\n');
  }

  void add(const Sample& sample) {
    auto out = std::back_inserter(text_);
    // Integer arithmetic, so the seconds are exactly the nanoseconds that were logged.
    const bool negative = sample.t_ns < 0;
    const std::uint64_t magnitude =
        negative ? 0 - static_cast<std::uint64_t>(sample.t_ns) : static_cast<std::uint64_t>(sample.t_ns);
    fmt::format_to(out, "{}{}.{:09}", negative ? "-" : "", magnitude / 1'000'000'000U,
                   magnitude % 1'000'000'000U);
    for (const double value : sample.values) {
      // One spelling for every NaN: fmt would print the sign bit as "-nan".
      if (std::isnan(value)) {
        fmt::format_to(out, ",nan");
      } else {
        fmt::format_to(out, ",{:.17g}", value);
      }
    }
    // A bytes stream always has the cell, empty for a sample without bytes.
    if (has_bytes_) {
      text_.push_back(',');
      for (const std::uint8_t byte : sample.bytes) fmt::format_to(out, "{:02x}", byte);
    }
    text_.push_back('\n');
    if (text_.size() >= 64 * 1024) write_out();
  }

  void close() {
    write_out();
    file_.commit();
  }

  const std::string& path() const { return file_.name(); }

 private:
  void write_out() {
    file_.write({text_.data(), text_.size()});
    text_.clear();
  }

  OutputFile file_;
  bool has_bytes_;
  fmt::memory_buffer text_;
};

}  // namespace

std::vector<std::string> write_csvs(const std::string& log_path, const std::string& dir,
                                    std::string& warning, bool* damaged) {
  Reader reader(log_path);
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    throw std::runtime_error(fmt::format("csv directory {}: cannot create: {}", dir, error.message()));
  if (!std::filesystem::is_directory(dir))
    throw std::runtime_error(fmt::format("csv directory {}: exists and is not a directory", dir));

  std::vector<std::unique_ptr<CsvFile>> files;
  // Stream names are file names by the format's rules (no '/', no leading '.'), so each CSV stays
  // inside `dir` whatever the log says.
  const auto open_declared = [&] {
    for (std::size_t i = files.size(); i < reader.streams().size(); ++i) {
      const StreamSpec& spec = reader.streams()[i];
      const auto file = std::filesystem::path(dir) / (spec.name + ".csv");
      files.push_back(std::make_unique<CsvFile>(file.string(), spec));
    }
  };
  Sample sample;
  while (reader.next(sample)) {
    open_declared();
    files[sample.stream]->add(sample);
  }
  open_declared();  // streams declared after the last sample still get their header
  std::vector<std::string> written;
  for (const auto& file : files) {
    file->close();
    written.push_back(file->path());
  }
  warning = reader.stop_reason();
  if (damaged != nullptr) *damaged = reader.damaged();
  return written;
}

}  // namespace flatfloor::log
