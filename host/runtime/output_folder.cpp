#include "host/runtime/output_folder.h"

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <iterator>
#include <stdexcept>
#include <system_error>

#include "host/runtime/folder_lock.h"

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;

// The publish step's signals, deferred: each is counted while the step runs
// and raised again, at most twice (a second Ctrl-C means "now"), once it is
// done and the dispositions from before are back. A handler, not a signal
// mask: a mask is per thread, and a process-directed signal goes to any
// thread that does not block it (lavapipe's workers, decode threads).
constexpr int kDeferredSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};
constexpr size_t kDeferredCount = std::size(kDeferredSignals);
std::atomic<int> deferred_signals[kDeferredCount];
static_assert(std::atomic<int>::is_always_lock_free, "counted in a signal handler");

extern "C" void count_deferred_signal(int signal) {
  for (size_t i = 0; i < kDeferredCount; ++i) {
    if (kDeferredSignals[i] == signal) deferred_signals[i].fetch_add(1);
  }
}

class DeferredSignals {
 public:
  DeferredSignals() {
    struct sigaction count {};
    count.sa_handler = count_deferred_signal;
    sigemptyset(&count.sa_mask);
    count.sa_flags = SA_RESTART;
    for (size_t i = 0; i < kDeferredCount; ++i) {
      deferred_signals[i].store(0);
      struct sigaction before {};
      if (sigaction(kDeferredSignals[i], nullptr, &before) != 0) continue;
      if (!(before.sa_flags & SA_SIGINFO) && before.sa_handler == SIG_IGN) continue;  // ignored stays ignored
      replaced_[i] = sigaction(kDeferredSignals[i], &count, &before_[i]) == 0;
    }
  }
  ~DeferredSignals() {
    for (size_t i = 0; i < kDeferredCount; ++i) {
      if (replaced_[i]) sigaction(kDeferredSignals[i], &before_[i], nullptr);
    }
    for (size_t i = 0; i < kDeferredCount; ++i) {
      const int count = std::min(deferred_signals[i].exchange(0), 2);
      for (int k = 0; k < count; ++k) raise(kDeferredSignals[i]);
    }
  }
  DeferredSignals(const DeferredSignals&) = delete;
  DeferredSignals& operator=(const DeferredSignals&) = delete;

 private:
  struct sigaction before_[kDeferredCount] {};
  bool replaced_[kDeferredCount] = {};
};

enum class Kind { missing, file, folder, other };

// What is at `path`, as an entry of the set sees it: a symbolic link is
// replaced as a file is, so it counts as a file.
Kind kind_at(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path, ec);
  if (!fs::exists(status)) return Kind::missing;
  if (fs::is_regular_file(status) || fs::is_symlink(status)) return Kind::file;
  if (fs::is_directory(status)) return Kind::folder;
  return Kind::other;
}

// The refusal of an entry of the wrong kind, naming it and the writer.
std::string wrong_kind(const fs::path& path, const OutputEntry& entry, const std::string& writer) {
  const Kind kind = kind_at(path);
  const char* found = kind == Kind::folder ? "a folder" : kind == Kind::file ? "a file" : "neither file nor folder";
  return path.string() + ": " + found + ", where " + writer + " writes " + (entry.folder ? "a folder" : "a file") +
         " of that name; move it away or choose another output folder";
}

bool kind_fits(const fs::path& path, const OutputEntry& entry) {
  const Kind kind = kind_at(path);
  return kind == Kind::missing || kind == (entry.folder ? Kind::folder : Kind::file);
}

}  // namespace

OutputFolder::OutputFolder(fs::path out, OutputSet set) : out_(std::move(out)), set_(std::move(set)) {
  if (set_.entries.empty()) throw std::logic_error(set_.writer + ": an output set without entries");
  const std::string name = out_.string();
  std::error_code ec;
  const fs::file_status status = fs::status(out_, ec);
  if (fs::exists(status) && !fs::is_directory(status)) throw std::runtime_error(name + ": not a folder");
  if (!fs::exists(status)) {
    fs::create_directories(out_, ec);
    if (ec) throw std::runtime_error(name + ": cannot create the folder: " + ec.message());
    created_ = true;
  }
  try {
    lock_ = std::make_unique<FolderLock>(out_, FolderLock::Mode::exclusive);
    staging_ = out_ / kStagingFolderName;
    // Only a run that was killed leaves one, and it holds the lock no more.
    if (fs::exists(fs::symlink_status(staging_, ec))) {
      fs::remove_all(staging_, ec);
      if (ec) {
        throw std::runtime_error(staging_.string() + ": cannot remove what a stopped run left: " + ec.message());
      }
    }
    for (const OutputEntry& entry : set_.entries) {
      const fs::path path = out_ / entry.name;
      if (!kind_fits(path, entry)) throw std::runtime_error(wrong_kind(path, entry, set_.writer));
    }
    // The first write, so an unwritable folder (read-only, no permission,
    // full) is found before any work.
    fs::create_directory(staging_, ec);
    if (ec) throw std::runtime_error(name + ": cannot write in the folder: " + ec.message());
  } catch (...) {
    // Not without the lock: the folder may be another run's by now.
    if (lock_) remove_created();
    lock_.reset();
    throw;
  }
}

OutputFolder::~OutputFolder() {
  if (!published_) {
    std::error_code ignored;
    if (!staging_.empty()) fs::remove_all(staging_, ignored);
    remove_created();
  }
  lock_.reset();
}

void OutputFolder::remove_created() {
  // Only while the lock is held: another run that opened OUT meanwhile then
  // finds it gone when it takes the lock (FolderLock checks). Parents this
  // run created stay: no lock keeps another run from creating a folder in
  // them meanwhile. remove() is rmdir for a folder: empty ones only.
  std::error_code ignored;
  if (created_) fs::remove(out_, ignored);
}

const OutputEntry* OutputFolder::entry(std::string_view name) const {
  for (const OutputEntry& e : set_.entries) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

fs::path OutputFolder::staged(std::string_view name) const {
  if (!entry(name)) throw std::logic_error(std::string(name) + ": not an entry " + set_.writer + " writes");
  return staging_ / std::string(name);
}

bool OutputFolder::publish(const std::function<bool()>& interrupted) {
  if (published_) throw std::logic_error(out_.string() + ": published twice");
  const DeferredSignals deferred;
  if (interrupted && interrupted()) return false;

  // Everything that can be checked, checked before OUT is touched.
  const OutputEntry& last = set_.entries.back();
  for (const fs::directory_entry& e : fs::directory_iterator(staging_)) {
    const std::string name = e.path().filename().string();
    const OutputEntry* owned = entry(name);
    if (!owned) throw std::logic_error(e.path().string() + ": staged, but not an entry " + set_.writer + " writes");
    if (!kind_fits(e.path(), *owned)) throw std::logic_error(wrong_kind(e.path(), *owned, set_.writer));
  }
  if (kind_at(staged(last.name)) == Kind::missing) {
    throw std::logic_error(staged(last.name).string() + ": was not written, so nothing can be published");
  }
  for (const OutputEntry& e : set_.entries) {
    if (!kind_fits(out_ / e.name, e)) throw std::runtime_error(wrong_kind(out_ / e.name, e, set_.writer));
  }

  auto fail = [&](const fs::path& path, const std::error_code& ec) {
    throw std::runtime_error(out_.string() + ": publishing failed at " + path.filename().string() + ": " +
                             ec.message() + "; the folder is incomplete (no " + last.name + "): run again");
  };
  const fs::path replaced = staging_ / ".replaced";
  // Takes OUT's entry away: a file is removed, a folder moved aside into
  // the staging folder (removed in step 5, after the last word is in place).
  auto take_away = [&](const OutputEntry& e) {
    const fs::path path = out_ / e.name;
    std::error_code ec;
    const Kind kind = kind_at(path);
    if (kind == Kind::missing) return;
    if (kind == Kind::folder) {
      fs::create_directory(replaced, ec);
      if (!ec) fs::rename(path, replaced / e.name, ec);
    } else {
      fs::remove(path, ec);
    }
    if (ec) fail(path, ec);
  };
  auto put_in_place = [&](const OutputEntry& e) {
    std::error_code ec;
    if (e.folder) take_away(e);
    fs::rename(staging_ / e.name, out_ / e.name, ec);
    if (ec) fail(out_ / e.name, ec);
  };

  const std::vector<OutputEntry> others(set_.entries.begin(), set_.entries.end() - 1);
  auto written = [&](const OutputEntry& e) { return kind_at(staging_ / e.name) != Kind::missing; };
  take_away(last);  // 1
  for (const OutputEntry& e : others) {
    if (!written(e)) take_away(e);  // 2
  }
  for (const OutputEntry& e : others) {
    if (written(e)) put_in_place(e);  // 3
  }
  put_in_place(last);  // 4
  published_ = true;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);  // 5; a leftover goes with the next run
  return true;
}

}  // namespace semfuse::host
