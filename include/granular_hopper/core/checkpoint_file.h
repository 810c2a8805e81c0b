// The file around a long run's checkpoint: what kind it is, the key of what wrote it, the caller's records; and
// when the next one is due. Shared by the bed's preparation and the sweep.
#pragma once

#include <chrono>
#include <fstream>
#include <functional>
#include <optional>
#include <string>

namespace granular_hopper::core {

/// Writes magic, key and then body's records to path through path + ".tmp" and a rename, so a run killed while
/// writing keeps the previous checkpoint whole. Throws std::runtime_error naming the file if it cannot be written.
void WriteCheckpointFile(const std::string& path, const char (&magic)[8], const std::string& key,
                         const std::function<void(std::ostream&)>& body);

/// The checkpoint at path, read past its key: nullopt if there is none. Throws std::runtime_error if the file is
/// not a granular_hopper checkpoint of this kind ("bed", "sweep"), InvalidArgument naming both keys if it is of
/// another one.
std::optional<std::ifstream> OpenCheckpointFile(const std::string& path, const char (&magic)[8], const std::string& key,
                                                const std::string& kind);

/// Whether a checkpoint is due: at most every every_s of wall time since the last one (or the start).
class CheckpointClock {
 public:
  explicit CheckpointClock(double every_s) : every_s_(every_s), last_(std::chrono::steady_clock::now()) {}
  bool Due() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() >= every_s_;
  }
  void Written() { last_ = std::chrono::steady_clock::now(); }

 private:
  double every_s_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace granular_hopper::core
