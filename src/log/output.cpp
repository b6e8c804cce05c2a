#include "flatfloor/log/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <streambuf>

#include <fmt/format.h>

namespace flatfloor::log {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& name, std::string_view what, int error) {
  throw std::runtime_error(fmt::format("{}: {}: {}", name, what, std::strerror(error)));
}

// The file a path names: symlinks followed (a relative target from the link's folder), so that
// the link is never replaced. ELOOP's limit, as the kernel's.
fs::path follow_symlinks(const std::string& name, fs::path path) {
  for (int hops = 0; hops < 40; ++hops) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(path, ec))) return path;
    const fs::path target = fs::read_symlink(path, ec);
    if (ec) fail(name, "cannot read the symlink", ec.value());
    path = target.is_absolute() ? target : path.parent_path() / target;
  }
  fail(name, "cannot follow the symlink", ELOOP);
}

std::atomic<unsigned> temporaries{0};

}  // namespace

// The stream's buffer: 64 kB at a time through OutputFile::write, which checks each.
class OutputFile::Buffer final : public std::streambuf {
 public:
  explicit Buffer(OutputFile& file) : file_(file) { setp(data_.data(), data_.data() + data_.size()); }

 protected:
  int_type overflow(int_type c) override {
    drain();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override {
    drain();
    return 0;
  }

 private:
  void drain() {
    const auto n = pptr() - pbase();
    setp(data_.data(), data_.data() + data_.size());
    file_.write({data_.data(), static_cast<std::size_t>(n)});
  }

  OutputFile& file_;
  std::array<char, 64 * 1024> data_{};
};

OutputFile::OutputFile(const fs::path& path) : name_(path.string()) {
  if (name_ == "-") {
    fd_ = STDOUT_FILENO;
    owns_fd_ = false;
    name_ = "stdout";
    return;
  }
  if (name_.empty()) throw std::runtime_error("an output file: expected a path, got \"\"");
  target_ = follow_symlinks(name_, path);
  struct stat st {};
  const bool exists = ::stat(target_.c_str(), &st) == 0;
  if (!exists && errno != ENOENT) fail(name_, "cannot write", errno);
  if (exists && S_ISDIR(st.st_mode)) fail(name_, "cannot write", EISDIR);
  if (exists && !S_ISREG(st.st_mode)) {
    // A device or a FIFO is the destination itself: a rename would replace it with a file.
    fd_ = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) fail(name_, "cannot open for writing", errno);
    return;
  }
  // Beside the target, so that the rename stays within one filesystem.
  for (;;) {
    temporary_ = target_;
    temporary_ += fmt::format(".partial-{}-{}", ::getpid(), temporaries++);
    fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ >= 0) break;
    if (errno != EEXIST) fail(name_, "cannot create", errno);
  }
  // A file that is replaced keeps its permissions.
  if (exists && ::fchmod(fd_, st.st_mode & 07777) != 0) {
    const int error = errno;
    ::close(fd_);
    ::unlink(temporary_.c_str());
    fail(name_, "cannot keep its permissions", error);
  }
}

OutputFile::~OutputFile() {
  if (owns_fd_ && fd_ >= 0) ::close(fd_);
  if (!committed_ && !temporary_.empty()) ::unlink(temporary_.c_str());
}

void OutputFile::write(std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(name_, "write failed", errno);
    }
    // write(2) of a non-zero count returns 0 only where no progress is possible.
    if (n == 0) fail(name_, "write failed", EIO);
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

std::ostream& OutputFile::stream() {
  if (!stream_) {
    buffer_ = std::make_unique<Buffer>(*this);
    stream_ = std::make_unique<std::ostream>(buffer_.get());
    stream_->exceptions(std::ios::badbit);
  }
  return *stream_;
}

void OutputFile::commit() {
  if (stream_) stream_->flush();
  if (temporary_.empty()) {
    committed_ = true;
    return;
  }
  if (::fsync(fd_) != 0) fail(name_, "fsync failed", errno);
  const int closed = ::close(fd_);
  fd_ = -1;
  if (closed != 0) fail(name_, "write failed", errno);
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) fail(name_, "cannot replace", errno);
  committed_ = true;
}

void write_output(const fs::path& path, const std::function<void(std::ostream&)>& body) {
  OutputFile file(path);
  body(file.stream());
  file.commit();
}

int finish_stdout(int status, std::string_view program) {
  errno = 0;  // a reason only if this flush gives one: an earlier failure's errno is long gone
  std::cout.flush();
  const bool failed = !std::cout || std::fflush(stdout) != 0 || std::ferror(stdout) != 0;
  if (!failed) return status;
  const int error = errno;
  std::cerr << program << ": stdout: write failed"
            << (error != 0 ? std::string(": ") + std::strerror(error) : std::string()) << '\n';
  return status == 0 ? 1 : status;
}

}  // namespace flatfloor::log
