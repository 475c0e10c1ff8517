#include "format/core/file_io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>

namespace slf {
namespace {

std::string os_error(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

// The temporaries of live AtomicFiles, in fixed slots a signal handler can read without
// locking or allocating: a slot's path is written before it is marked live and unmarked
// before it is reused. Paths too long for a slot are not registered (nor cleaned up).
struct TemporarySlot {
  std::atomic<int> state{0};  // 0 free, 1 claimed (being written), 2 live
  char path[4096];
};
constexpr int kTemporarySlots = 256;
TemporarySlot g_temporaries[kTemporarySlots];

int register_temporary(const std::string& path) {
  if (path.size() >= sizeof g_temporaries[0].path) return -1;
  for (int i = 0; i < kTemporarySlots; ++i) {
    int expected = 0;
    if (!g_temporaries[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_temporaries[i].path, path.c_str(), path.size() + 1);
    g_temporaries[i].state.store(2);
    return i;
  }
  return -1;
}

void unregister_temporary(int slot) {
  if (slot >= 0) g_temporaries[slot].state.store(0);
}

extern "C" void remove_temporaries_and_die(int signal_number) {
  for (TemporarySlot& slot : g_temporaries)
    if (slot.state.load() == 2) unlink(slot.path);  // async-signal-safe
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

void remove_temporaries_on_signals() {
  // A signal ignored when the program started (nohup's SIGHUP, SIGINT for `cmd &`) stays so.
  for (int s : {SIGINT, SIGTERM, SIGHUP})
    if (std::signal(s, remove_temporaries_and_die) == SIG_IGN) std::signal(s, SIG_IGN);
}

StatusOr<std::unique_ptr<AtomicFile>> AtomicFile::Create(const std::string& path) {
  std::string tmpl = path + ".tmp-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  int fd = mkstemp(buf.data());
  if (fd < 0) return IoError(os_error("cannot create temporary file for", path));
  fchmod(fd, 0644);
  auto file = std::unique_ptr<AtomicFile>(new AtomicFile(path, std::string(buf.data()), fd));
  file->slot_ = register_temporary(file->tmp_);
  return file;
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) close(fd_);
  if (!committed_) unlink(tmp_.c_str());
  unregister_temporary(slot_);
}

Status AtomicFile::write(const void* data, size_t n) {
  if (fd_ < 0) return IoError("write to closed file '" + path_ + "'");
  auto p = static_cast<const uint8_t*>(data);
  while (n > 0) {
    ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return IoError(os_error("cannot write", tmp_));
    }
    p += w;
    n -= size_t(w);
    size_ += uint64_t(w);
  }
  return Status::Ok();
}

Status AtomicFile::pwrite(const void* data, size_t n, uint64_t offset) {
  if (fd_ < 0) return IoError("write to closed file '" + path_ + "'");
  if (offset + n > size_) return Internal("AtomicFile::pwrite past the written end of " + tmp_);
  auto p = static_cast<const uint8_t*>(data);
  while (n > 0) {
    ssize_t w = ::pwrite(fd_, p, n, off_t(offset));
    if (w < 0) {
      if (errno == EINTR) continue;
      return IoError(os_error("cannot write", tmp_));
    }
    p += w;
    n -= size_t(w);
    offset += uint64_t(w);
  }
  return Status::Ok();
}

Status AtomicFile::commit() {
  if (committed_) return Status::Ok();
  if (fsync(fd_) != 0) return IoError(os_error("cannot flush", tmp_));
  if (close(fd_) != 0) { fd_ = -1; return IoError(os_error("cannot close", tmp_)); }
  fd_ = -1;
  if (rename(tmp_.c_str(), path_.c_str()) != 0) return IoError(os_error("cannot rename into", path_));
  committed_ = true;
  unregister_temporary(slot_);
  slot_ = -1;
  return Status::Ok();
}

StatusOr<std::unique_ptr<RandomAccessFile>> RandomAccessFile::Open(const std::string& path, Mode mode) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return IoError(os_error("cannot open", path));
  struct stat st;
  if (fstat(fd, &st) != 0) { close(fd); return IoError(os_error("cannot stat", path)); }
  if (!S_ISREG(st.st_mode)) { close(fd); return IoError("'" + path + "' is not a regular file"); }
  std::unique_ptr<RandomAccessFile> f(new RandomAccessFile());
  f->path_ = path;
  f->mode_ = mode;
  f->fd_ = fd;
  f->size_ = uint64_t(st.st_size);
  if (mode == Mode::kMmap && f->size_ > 0) {
    void* m = mmap(nullptr, f->size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) return IoError(os_error("cannot map", path));
    f->map_ = static_cast<const uint8_t*>(m);
  }
  return f;
}

RandomAccessFile::~RandomAccessFile() {
  if (map_) munmap(const_cast<uint8_t*>(map_), size_);
  if (fd_ >= 0) close(fd_);
}

Status RandomAccessFile::read(uint64_t offset, size_t n, void* out) const {
  if (offset > size_ || n > size_ - offset)
    return Truncated("'" + path_ + "': read of " + std::to_string(n) + " bytes at offset " +
                     std::to_string(offset) + " passes the end of the file (" + std::to_string(size_) + " bytes)");
  if (map_) {
    std::memcpy(out, map_ + offset, n);
    return Status::Ok();
  }
  auto p = static_cast<uint8_t*>(out);
  while (n > 0) {
    ssize_t r = ::pread(fd_, p, n, off_t(offset));
    if (r < 0) {
      if (errno == EINTR) continue;
      return IoError(os_error("cannot read", path_));
    }
    if (r == 0) return Truncated("'" + path_ + "': unexpected end of file at offset " + std::to_string(offset));
    p += r;
    n -= size_t(r);
    offset += uint64_t(r);
  }
  return Status::Ok();
}

StatusOr<std::vector<uint8_t>> read_file(const std::string& path, uint64_t max_bytes) {
  SLF_ASSIGN_OR_RETURN(auto f, RandomAccessFile::Open(path, RandomAccessFile::Mode::kPread));
  if (f->size() > max_bytes)
    return LimitExceeded("'" + path + "' is " + std::to_string(f->size()) + " bytes, over the limit of " +
                         std::to_string(max_bytes));
  std::vector<uint8_t> data(f->size());
  SLF_RETURN_IF_ERROR(f->read(0, data.size(), data.data()));
  return data;
}

Status write_file_atomic(const std::string& path, const void* data, size_t n) {
  SLF_ASSIGN_OR_RETURN(auto f, AtomicFile::Create(path));
  SLF_RETURN_IF_ERROR(f->write(data, n));
  return f->commit();
}

}  // namespace slf
