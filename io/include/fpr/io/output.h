// Outputs that are whole or absent. A result file is written under a
// temporary name beside it and renamed over the old one only once every byte
// is on its way to the disk, so that a full disk, a read-only folder, an
// exception or a kill never leaves a file that looks valid and is not (a
// 0-byte metrics.json, a CSV cut mid-row) nor destroys the previous run's.
// Streaming files (CsvWriter) follow the same rule with a ".partial" name
// while they grow.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "fpr/common/files.h"

namespace fpr::io {

// Writes `content` to `path` atomically (temporary file, fsync, rename),
// replacing only a regular file (fpr/common/files.h). Throws ConfigError
// naming `path` and the system's reason.
using fpr::WriteFileAtomically;

// Makes `dir` ready for a run whose outputs are `outputs` (file names in
// it; the first is the one written last, whose presence marks a complete
// run, e.g. metrics.json). A folder that already holds any of them is
// refused unless `force`: then the old outputs are removed, the completion
// marker first, so that a run stopped half-way is never read as complete,
// nor mixed with the old one. Throws ConfigError that
// names `option` (e.g. "--out") and the files found.
void PrepareRunFolder(const std::string& dir, const std::vector<std::string>& outputs, bool force,
                      const std::string& option = "--out");

}  // namespace fpr::io
