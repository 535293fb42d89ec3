#pragma once
// An output folder published whole or not at all: how every semfuse command
// that writes a folder (reconstruct, crf, eval, render-labels, synth) puts
// its files there. A command names the entries it owns in OUT (an
// OutputSet: files and folders directly in OUT, the last of them its "last
// word", report.json for reconstruct), opens an OutputFolder on OUT before
// any work, writes every entry into OUT's staging folder, and publishes.
//
// Opening (the constructor), before any work: OUT is created if missing
// (with its missing parents), must be a folder, is locked (FolderLock,
// exclusive, held until the OutputFolder goes: a second run into OUT fails
// at once), must not hold an owned entry of the wrong kind (a folder named
// preview.png), and must be writable: the staging folder OUT/.semfuse-staging
// is created there (one a killed run left is removed first).
//
// Publishing (publish()), with SIGINT, SIGTERM, SIGHUP and SIGQUIT deferred
// until it is done (a Ctrl-C during it takes effect after it), in order:
//   1. the last word is removed from OUT;
//   2. every owned entry the run did not write is removed from OUT (a stale
//      mesh.probs.npy of an earlier --export-probs run);
//   3. every written entry but the last word is renamed into OUT, over the
//      old file of its name (a folder entry's old folder is moved aside
//      into the staging folder first: POSIX cannot rename a folder over a
//      non-empty one);
//   4. the last word is renamed into OUT;
//   5. the staging folder, with the old folders moved aside, is removed.
// Each step is a rename(2) or unlink(2) within OUT's file system, so
// wherever the last word is present, every owned entry in OUT belongs to
// the run that wrote it, at every moment and however the process stops:
//   - stopped before step 1 by an error or a first Ctrl-C: OUT's entries as
//     they were; OUT removed again if this run created it;
//   - killed outright before step 1 (SIGKILL, a crash, a second Ctrl-C):
//     OUT's entries as they were, OUT/.semfuse-staging left (hidden), which
//     the next run into OUT removes;
//   - killed during steps 1-4: OUT without its last word, a folder that
//     says it is incomplete, its entries a mix of both runs;
//   - killed in step 5: the new run's folder, complete.
// No fsync is done: a power cut is the file system's to order.
// Entries OUT holds that the set does not own are never touched.

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace semfuse::host {

class FolderLock;

struct OutputEntry {
  std::string name;     // directly in OUT: "mesh.ply", "eval"
  bool folder = false;  // a folder of files (replaced as a whole), else one file
};

// What a command may leave in its output folder.
struct OutputSet {
  std::string writer;                // who writes it, for messages: "semfuse reconstruct"
  std::vector<OutputEntry> entries;  // every entry the set may hold, the last word last
};

class OutputFolder {
 public:
  // Opens `out` for `set` as described above; throws std::runtime_error
  // naming the folder or the entry at fault, leaving `out` as it was.
  OutputFolder(std::filesystem::path out, OutputSet set);
  // Without publish(): removes the staging folder, then OUT if this run
  // created it (and it is empty again). Releases the lock.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::filesystem::path& path() const { return out_; }
  // Where the run writes the entry `name` (one of the set's; a folder entry
  // is created there by the writer). Throws std::logic_error for other names.
  std::filesystem::path staged(std::string_view name) const;
  const std::filesystem::path& staging() const { return staging_; }

  // Publishes the staged entries as described above. Returns false, and
  // publishes nothing, when `interrupted` says so as the step begins (a
  // Ctrl-C after the work and before publishing: nothing is written).
  // Throws std::logic_error, OUT untouched, when the last word was not
  // staged or the staging folder holds an entry the set does not own;
  // std::runtime_error naming OUT and the entry when a rename or removal
  // fails (OUT is then without its last word). At most once.
  bool publish(const std::function<bool()>& interrupted = {});

 private:
  const OutputEntry* entry(std::string_view name) const;
  void remove_created();

  std::filesystem::path out_, staging_;
  OutputSet set_;
  bool created_ = false;  // OUT was created by this run
  std::unique_ptr<FolderLock> lock_;
  bool published_ = false;
};

// The staging folder's name in OUT.
inline constexpr const char* kStagingFolderName = ".semfuse-staging";

}  // namespace semfuse::host
