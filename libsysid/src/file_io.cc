#include "sysid/file_io.h"

#include <fcntl.h>
#include <pthread.h>
#include <limits.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <iterator>
#include <stdexcept>
#include <unordered_set>
#include <utility>
#include <vector>

#include "sysid/error.h"
#include "sysid/text.h"

namespace sysid {

namespace {

constexpr std::size_t kDefaultMaxInputBytes = std::size_t{256} << 20;

[[noreturn]] void ThrowCannotRead(const std::string& path, int error) {
  throw InputError(Printable(path, 200), 0, 0,
                   std::string("cannot read file: ") + std::strerror(error) + " (check the path)");
}

[[noreturn]] void ThrowTooLarge(const std::string& path, std::size_t limit) {
  throw InputError(Printable(path, 200), 0, 0,
                   "more than " + std::to_string(limit) +
                       " bytes, the input limit (set FLAPKIT_MAX_INPUT_BYTES to a larger number of "
                       "bytes to raise it; docs/reliability.md)");
}

// Reads everything from fd (a pipe, a device or a file whose size fstat did not tell), up to
// `limit` bytes.
std::string ReadAll(int fd, const std::string& path, std::size_t limit) {
  std::string text;
  char chunk[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      ThrowCannotRead(path, error);
    }
    if (n == 0) break;
    if (text.size() + static_cast<size_t>(n) > limit) {
      ::close(fd);
      ThrowTooLarge(path, limit);
    }
    text.append(chunk, static_cast<size_t>(n));
  }
  return text;
}

}  // namespace

std::size_t EnvLimit(const char* name, std::size_t fallback) {
  const char* env = std::getenv(name);
  if (env == nullptr || *env == '\0') return fallback;
  unsigned long long v = 0;
  const char* end = env + std::strlen(env);
  const auto r = std::from_chars(env, end, v);
  if (r.ec != std::errc() || r.ptr != end || v == 0) return fallback;
  return static_cast<std::size_t>(v);
}

std::size_t MaxInputBytes() { return EnvLimit("FLAPKIT_MAX_INPUT_BYTES", kDefaultMaxInputBytes); }

MappedFile::MappedFile(const std::string& path) {
  const std::size_t limit = MaxInputBytes();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) ThrowCannotRead(path, errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int error = errno;
    ::close(fd);
    ThrowCannotRead(path, error);
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw InputError(Printable(path, 200), 0, 0, "is a folder, not a file (give the file's path)");
  }
  if (S_ISREG(st.st_mode) && static_cast<unsigned long long>(st.st_size) > limit) {
    ::close(fd);
    ThrowTooLarge(path, limit);
  }
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ,
                     MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p != MAP_FAILED) {
      ::close(fd);
      map_ = p;
      map_size_ = static_cast<size_t>(st.st_size);
      view_ = std::string_view(static_cast<const char*>(p), map_size_);
      return;
    }
  }
  buffer_ = ReadAll(fd, path, limit);
  ::close(fd);
  view_ = buffer_;
}

MappedFile::~MappedFile() {
  if (map_) ::munmap(map_, map_size_);
}

std::string ReadFile(const std::string& path) {
  const MappedFile file(path);
  return std::string(file.view());
}

// ---------------------------------------------------------------------------------------------
// Cleanup on signals. A fixed table of paths in static storage: the handler reads it without
// allocating or locking. A slot is filled before it is marked used, and marked unused before it
// is reused.

namespace {

constexpr int kCleanupSlots = 64;

struct CleanupSlot {
  char path[PATH_MAX];
  std::atomic<int> state;  // 0 free, 1 file, 2 folder tree
};
CleanupSlot g_cleanup[kCleanupSlots];
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler reads these");

int RegisterCleanup(const std::string& path, bool tree) {
  if (path.size() + 1 > PATH_MAX) return -1;
  for (int i = 0; i < kCleanupSlots; ++i) {
    int expected = 0;
    // -1 reserves the slot while its path is copied.
    if (g_cleanup[i].state.compare_exchange_strong(expected, -1)) {
      std::memcpy(g_cleanup[i].path, path.c_str(), path.size() + 1);
      g_cleanup[i].state.store(tree ? 2 : 1);
      return i;
    }
  }
  return -1;  // more than kCleanupSlots at once: not cleaned up on a signal
}

void UnregisterCleanup(int slot) {
  if (slot >= 0) g_cleanup[slot].state.store(0);
}

// Removes `name` (relative to dirfd) and, when it is a folder, everything in it, with system
// calls only (async-signal-safe). `depth` bounds the recursion.
void RemoveTreeAt(int dirfd, const char* name, int depth) {
  if (::unlinkat(dirfd, name, 0) == 0 || errno == ENOENT) return;
  if (depth > 16) return;
  const int fd = ::openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) char buf[4096];
  // Entries removed while reading may shift the rest: read again from the start until a pass
  // finds nothing to remove.
  for (int pass = 0; pass < 64; ++pass) {
    bool removed = false;
    if (::lseek(fd, 0, SEEK_SET) != 0) break;
    while (true) {
      const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
      if (n <= 0) break;
      for (long off = 0; off < n;) {
        // struct linux_dirent64: u64 d_ino, s64 d_off, u16 d_reclen, u8 d_type, char d_name[].
        unsigned short reclen;
        std::memcpy(&reclen, buf + off + 16, sizeof reclen);
        const char* entry = buf + off + 19;
        if (reclen == 0) break;
        off += reclen;
        if (entry[0] == '.' && (entry[1] == '\0' || (entry[1] == '.' && entry[2] == '\0'))) {
          continue;
        }
        RemoveTreeAt(fd, entry, depth + 1);
        removed = true;
      }
    }
    if (!removed) break;
  }
  ::close(fd);
  ::unlinkat(dirfd, name, AT_REMOVEDIR);
}

void FlapkitCleanupAndReraise(int sig) {
  const int saved_errno = errno;
  for (int i = kCleanupSlots; i-- > 0;) {
    const int state = g_cleanup[i].state.load();
    if (state == 1) {
      ::unlink(g_cleanup[i].path);
    } else if (state == 2) {
      RemoveTreeAt(AT_FDCWD, g_cleanup[i].path, 0);
    }
  }
  errno = saved_errno;
  // SA_RESETHAND restored the default action; the signal is blocked until this returns, then
  // delivered again and ends the process as it would have without the handler.
  ::raise(sig);
}

// Tests only (tests/apps/output_rules_cli_test.cc): with FLAPKIT_TEST_PAUSE_BEFORE_RENAME set,
// a file about to be renamed into place announces it on stderr and waits for a signal, so that
// a test can end the process at exactly that point instead of guessing a time.
void PauseBeforeRenameIfAsked() {
  if (std::getenv("FLAPKIT_TEST_PAUSE_BEFORE_RENAME") == nullptr) return;
  static const char kMessage[] = "flapkit: test: paused before rename\n";
  if (::write(STDERR_FILENO, kMessage, sizeof kMessage - 1) < 0) return;
  for (;;) ::pause();
}

}  // namespace

void InstallSignalCleanup() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  struct sigaction sa {};
  sa.sa_handler = &FlapkitCleanupAndReraise;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    // An inherited "ignore" (nohup, a shell's background job) stays as it is.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(sig, &sa, nullptr);
  }
}

SignalCleanup::SignalCleanup(const std::string& path, bool tree)
    : slot_(RegisterCleanup(path, tree)) {}
SignalCleanup::~SignalCleanup() { Release(); }
void SignalCleanup::Release() {
  UnregisterCleanup(slot_);
  slot_ = -1;
}

// ---------------------------------------------------------------------------------------------
// Outputs.

namespace {

std::string Shown(const std::string& path) { return Printable(path, 200); }

[[noreturn]] void ThrowCannotWrite(const std::string& path, int error) {
  throw OutputError("cannot write " + Shown(path) + ": " + std::strerror(error) +
                    (error == ENOSPC || error == EDQUOT
                         ? " (free some space or write elsewhere)"
                         : " (check the folder's permissions and free space)"));
}

// The descriptor named by /dev/stdout, /dev/stderr, /dev/fd/N or /proc/self/fd/N, or -1.
int OwnDescriptor(const std::string& path) {
  if (path == "/dev/stdout") return STDOUT_FILENO;
  if (path == "/dev/stderr") return STDERR_FILENO;
  for (const char* prefix : {"/dev/fd/", "/proc/self/fd/"}) {
    const std::size_t n = std::strlen(prefix);
    if (path.compare(0, n, prefix) == 0 && path.size() > n) {
      int fd = -1;
      const char* b = path.data() + n;
      const char* e = path.data() + path.size();
      const auto r = std::from_chars(b, e, fd);
      if (r.ec == std::errc() && r.ptr == e && fd >= 0) return fd;
    }
  }
  return -1;
}

void WriteAllTo(int fd, const std::string& contents, const std::string& path) {
  size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowCannotWrite(path, errno);
    }
    written += static_cast<size_t>(n);
  }
}

void WriteThrough(const OutputTarget& t, const std::string& path, const std::string& contents) {
  if (t.fd >= 0) {
    if (t.fd == STDOUT_FILENO) std::cout.flush();
    if (t.fd == STDERR_FILENO) std::cerr.flush();
    WriteAllTo(t.fd, contents, path);
    return;
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) ThrowCannotWrite(path, errno);
  try {
    WriteAllTo(fd, contents, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) ThrowCannotWrite(path, errno);
}

// A temporary file next to `file` holding `contents`, with `file`'s permissions when it exists
// (the usual ones, subject to the umask, otherwise). Registered for cleanup on signals.
std::string PrepareTemporary(const std::string& file, const std::string& path,
                             const std::string& contents, int* slot) {
  std::vector<char> tmpl(file.begin(), file.end());
  const char suffix[] = ".tmp.XXXXXX";
  tmpl.insert(tmpl.end(), suffix, suffix + sizeof(suffix));  // includes the NUL
  // The signals that clean up are held back from the file's creation until it is registered, so
  // that none can come in between.
  sigset_t cleanup_signals, old_mask;
  sigemptyset(&cleanup_signals);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&cleanup_signals, sig);
  ::pthread_sigmask(SIG_BLOCK, &cleanup_signals, &old_mask);
  const int fd = ::mkstemp(tmpl.data());
  const int mkstemp_errno = errno;
  if (fd >= 0) *slot = RegisterCleanup(tmpl.data(), false);
  ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  if (fd < 0) ThrowCannotWrite(path, mkstemp_errno);
  const std::string tmp(tmpl.data());
  try {
    WriteAllTo(fd, contents, path);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    UnregisterCleanup(*slot);
    throw;
  }
  struct stat st {};
  mode_t mode;
  if (::stat(file.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode = 0666 & ~mask;
  }
  ::fchmod(fd, mode);
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    UnregisterCleanup(*slot);
    ThrowCannotWrite(path, error);
  }
  return tmp;
}

void MoveIntoPlace(const std::string& tmp, const std::string& file, const std::string& path,
                   int slot) {
  PauseBeforeRenameIfAsked();
  if (std::rename(tmp.c_str(), file.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    UnregisterCleanup(slot);
    ThrowCannotWrite(path, error);
  }
  UnregisterCleanup(slot);
}

OutputTransaction* g_transaction = nullptr;

}  // namespace

OutputTarget ResolveOutput(const std::string& path) {
  OutputTarget t;
  if (path.empty()) throw OutputError("an output file name is empty (give a file name)");
  t.fd = OwnDescriptor(path);
  std::string p = path;
  // Follow symbolic links one at a time, so that the final target (existing or not) is the file
  // replaced and the link stays.
  for (int hops = 0;; ++hops) {
    if (hops == 40) {
      throw OutputError(Shown(path) + ": too many levels of symbolic links (fix the link)");
    }
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) break;
    char link[PATH_MAX];
    const ssize_t n = ::readlink(p.c_str(), link, sizeof link - 1);
    if (n < 0) break;
    const std::string to(link, static_cast<size_t>(n));
    if (t.fd < 0) t.fd = OwnDescriptor(to);
    if (!to.empty() && to[0] == '/') {
      p = to;
    } else {
      const std::size_t slash = p.rfind('/');
      p = (slash == std::string::npos ? std::string() : p.substr(0, slash + 1)) + to;
    }
  }
  t.file = p;
  if (t.fd >= 0) {
    t.write_through = true;
    return t;
  }
  struct stat st {};
  if (::stat(p.c_str(), &st) == 0) {
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      t.write_through = true;
    } else if (S_ISDIR(st.st_mode)) {
      throw OutputError(Shown(path) + ": is a folder (give a file name)");
    } else if (!S_ISREG(st.st_mode)) {
      throw OutputError(Shown(path) +
                        ": is a special file (a socket or block device), not a regular file, "
                        "FIFO or character device (give another name)");
    }
  }
  return t;
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  const OutputTarget t = ResolveOutput(path);
  if (t.write_through) {
    // At once, also inside a transaction: bytes sent to a device or pipe cannot be taken back,
    // and a full /dev/full is reported here, before the command prints its summary.
    WriteThrough(t, path, contents);
    return;
  }
  int slot = -1;
  const std::string tmp = PrepareTemporary(t.file, path, contents, &slot);
  if (g_transaction != nullptr) {
    g_transaction->pending_.push_back({t, path, tmp, slot});
    return;
  }
  MoveIntoPlace(tmp, t.file, path, slot);
}

OutputTransaction::OutputTransaction() : previous_(g_transaction) { g_transaction = this; }

OutputTransaction::~OutputTransaction() {
  for (const Pending& p : pending_) {
    ::unlink(p.tmp.c_str());
    UnregisterCleanup(p.slot);
  }
  g_transaction = previous_;
}

void OutputTransaction::Commit() {
  // Each entry leaves the list as it is done, so that the destructor removes only the rest.
  while (!pending_.empty()) {
    Pending p = std::move(pending_.front());
    pending_.erase(pending_.begin());
    MoveIntoPlace(p.tmp, p.target.file, p.path, p.slot);
  }
}

namespace {

// A char iterator over the text that remembers how far the parser has read, so that an error
// raised from a SAX event (which carries no position) can still be located.
class TrackingIterator {
 public:
  using iterator_category = std::forward_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  TrackingIterator(const char* p, const char** furthest) : p_(p), furthest_(furthest) {}
  reference operator*() const { return *p_; }
  TrackingIterator& operator++() {
    ++p_;
    if (p_ > *furthest_) *furthest_ = p_;
    return *this;
  }
  TrackingIterator operator++(int) {
    TrackingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const TrackingIterator& o) const { return p_ == o.p_; }
  bool operator!=(const TrackingIterator& o) const { return p_ != o.p_; }

 private:
  const char* p_;
  const char** furthest_;
};

// nlohmann's DOM builder with two checks on the way: nesting deeper than kMaxJsonDepth (the
// library's copy, dump and comparison recurse once per level: ~150,000 levels overflow the
// stack) and a key given twice in one object (nlohmann keeps the last one silently).
class CheckedDomBuilder {
 public:
  using json = nlohmann::json;
  using number_integer_t = json::number_integer_t;
  using number_unsigned_t = json::number_unsigned_t;
  using number_float_t = json::number_float_t;
  using string_t = json::string_t;
  using binary_t = json::binary_t;

  explicit CheckedDomBuilder(json* root) : dom_(*root, true) {}

  bool null() { return dom_.null(); }
  bool boolean(bool v) { return dom_.boolean(v); }
  bool number_integer(number_integer_t v) { return dom_.number_integer(v); }
  bool number_unsigned(number_unsigned_t v) { return dom_.number_unsigned(v); }
  bool number_float(number_float_t v, const string_t& s) { return dom_.number_float(v, s); }
  bool string(string_t& v) { return dom_.string(v); }
  bool binary(binary_t& v) { return dom_.binary(v); }
  bool start_object(std::size_t n) {
    if (!Enter()) return false;
    keys_.emplace_back();
    return dom_.start_object(n);
  }
  bool key(string_t& k) {
    if (!keys_.back().insert(k).second) {
      problem_ = "key \"" + Printable(k, 60) +
                 "\" appears twice in one object (only one may be given: remove the other)";
      return false;
    }
    return dom_.key(k);
  }
  bool end_object() {
    keys_.pop_back();
    --depth_;
    return dom_.end_object();
  }
  bool start_array(std::size_t n) { return Enter() && dom_.start_array(n); }
  bool end_array() {
    --depth_;
    return dom_.end_array();
  }
  template <class Exception>
  bool parse_error(std::size_t at, const std::string& token, const Exception& e) {
    return dom_.parse_error(at, token, e);
  }

  // What stopped the parse, empty when nothing did (or a syntax error was thrown).
  const std::string& problem() const { return problem_; }

 private:
  bool Enter() {
    if (++depth_ <= kMaxJsonDepth) return true;
    problem_ = "values nested deeper than " + std::to_string(kMaxJsonDepth) +
               " levels (flapkit's own files nest 5 deep at most; flatten the nesting)";
    return false;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  std::vector<std::unordered_set<std::string>> keys_;  // of each open object
  int depth_ = 0;
  std::string problem_;
};

// 1-based line and column of byte `offset` of `text`.
std::pair<long, long> LineColumn(const std::string& text, std::size_t offset) {
  long line = 1, column = 1;
  const size_t end = std::min(text.size(), offset);
  for (size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

}  // namespace

nlohmann::json ParseJson(const std::string& text, const std::string& source) {
  nlohmann::json root;
  CheckedDomBuilder builder(&root);
  const char* furthest = text.data();
  try {
    const bool ok = nlohmann::json::sax_parse(TrackingIterator(text.data(), &furthest),
                                              TrackingIterator(text.data() + text.size(), &furthest),
                                              &builder);
    if (!ok) {
      // The parser stopped right after the token the builder refused: '[', '{' or a key's
      // closing quote, whose opening quote is the last one before it that no backslash escapes.
      size_t at = static_cast<size_t>(furthest - text.data());
      at = at > 0 ? at - 1 : 0;
      if (at < text.size() && text[at] == '"') {
        for (size_t q = at; q-- > 0;) {
          size_t backslashes = 0;
          while (backslashes < q && text[q - 1 - backslashes] == '\\') ++backslashes;
          if (text[q] == '"' && backslashes % 2 == 0) {
            at = q;
            break;
          }
        }
      }
      const auto [line, column] = LineColumn(text, at);
      throw InputError(source, line, column, "invalid JSON: " + builder.problem());
    }
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based, pointing just past the offending character.
    const auto [line, column] = LineColumn(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    if (pos != std::string::npos) what = what.substr(pos);
    throw InputError(source, line, column, "invalid JSON: " + what + " (fix the file's syntax)");
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406: a number too large for a double (1e999).
    std::string what = e.what();
    const auto pos = what.find("] ");
    if (pos != std::string::npos) what = what.substr(pos + 2);
    throw InputError(source, 0, 0, "invalid JSON: " + what + " (write finite numbers)");
  }
  return root;
}

namespace {

bool IsValidUtf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const auto* end = p + s.size();
  while (p < end) {
    const std::size_t n = Utf8Length(p, end);
    if (n == 0) return false;
    p += n;
  }
  return true;
}

// Depth is bounded: parsed documents by kMaxJsonDepth, built ones by the code that builds them.
bool HasInvalidUtf8(const nlohmann::json& j) {
  if (j.is_string()) return !IsValidUtf8(j.get_ref<const std::string&>());
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!IsValidUtf8(it.key()) || HasInvalidUtf8(it.value())) return true;
    }
  } else if (j.is_array()) {
    for (const nlohmann::json& v : j)
      if (HasInvalidUtf8(v)) return true;
  }
  return false;
}

nlohmann::json WithValidUtf8(const nlohmann::json& j) {
  if (j.is_string()) return ValidUtf8(j.get_ref<const std::string&>());
  if (j.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = j.begin(); it != j.end(); ++it) out[ValidUtf8(it.key())] = WithValidUtf8(it.value());
    return out;
  }
  if (j.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const nlohmann::json& v : j) out.push_back(WithValidUtf8(v));
    return out;
  }
  return j;
}

}  // namespace

std::string DumpJson(const nlohmann::json& j) {
  // nlohmann refuses to dump bytes that are not UTF-8 (type_error.316); such bytes come from file
  // names and flag values, and are written as the text \xNN instead (sysid/text.h).
  if (HasInvalidUtf8(j)) return WithValidUtf8(j).dump(2) + "\n";
  return j.dump(2) + "\n";
}

}  // namespace sysid
