#include "granular_hopper/core/checkpoint_file.h"

#include <cstdio>
#include <cstring>

#include "granular_hopper/core/binary_io.h"
#include "granular_hopper/core/errors.h"

namespace granular_hopper::core {

void WriteCheckpointFile(const std::string& path, const char (&magic)[8], const std::string& key,
                         const std::function<void(std::ostream&)>& body) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write checkpoint '" + tmp + "'");
    out.write(magic, sizeof(magic));
    PutStringRecord(out, key);
    body(out);
    out.flush();
    if (!out) throw std::runtime_error("cannot write checkpoint '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot move checkpoint to '" + path + "'");
}

std::optional<std::ifstream> OpenCheckpointFile(const std::string& path, const char (&magic)[8], const std::string& key,
                                                const std::string& kind) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  const std::runtime_error not_one("'" + path + "' is not a granular_hopper " + kind +
                                   " checkpoint of this version (an older one cannot be resumed: start afresh)");
  char written_magic[sizeof(magic)];
  in.read(written_magic, sizeof(written_magic));
  if (!in || std::memcmp(written_magic, magic, sizeof(magic)) != 0) throw not_one;
  std::string written;
  try {
    written = GetStringRecord(in, "key");
  } catch (const std::runtime_error&) {
    throw not_one;
  }
  if (written != key) {
    throw InvalidArgument("checkpoint '" + path + "' is of another " + kind + " (" + written + "), not of this one (" +
                          key + "): delete it, or resume with the config and options that wrote it");
  }
  return in;
}

}  // namespace granular_hopper::core
