#pragma once
// Every output file the project writes (CSV, JSON, TOML, plots' inputs) goes through here, so that
// each kind of path is treated one way (docs/log.md, "Output files"):
//   - a regular file, or a path that does not exist yet: written to a temporary file beside it,
//     fsynced and renamed over it, so that a failed or interrupted write leaves the old file whole
//     and never half a new one;
//   - a device (/dev/null, a tty), a FIFO or "-" (stdout): written in place, never replaced;
//   - a symlink: followed, its target written as above; the link itself stays.
// Every write is checked: a failure throws std::runtime_error naming the path and the reason.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace flatfloor::log {

class OutputFile {
 public:
  // Opens `path` ("-": stdout) for writing; throws naming it if it cannot be.
  explicit OutputFile(const std::filesystem::path& path);
  // Without commit(): a temporary file is removed, the old file left as it was.
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(std::string_view bytes);
  // A buffered stream onto the file; a failed write throws (the stream's badbit exception).
  std::ostream& stream();
  // Flushes; a regular file is then fsynced and renamed into place. Throws naming the path.
  void commit();

  // The path as given ("-" for stdout), for messages.
  const std::string& name() const { return name_; }

 private:
  class Buffer;
  std::string name_;
  std::filesystem::path target_;     // the file the data is for, symlinks followed
  std::filesystem::path temporary_;  // empty: written in place
  int fd_ = -1;
  bool owns_fd_ = true;
  bool committed_ = false;
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> stream_;
};

// The whole of `path` from `body`, through an OutputFile.
void write_output(const std::filesystem::path& path,
                  const std::function<void(std::ostream&)>& body);

// A program's last step: flushes std::cout and C's stdout. If a write to stdout failed then or
// earlier, says so on stderr ("program: stdout: ...") and returns 1 for a `status` of 0;
// otherwise returns `status`.
int finish_stdout(int status, std::string_view program);

}  // namespace flatfloor::log
