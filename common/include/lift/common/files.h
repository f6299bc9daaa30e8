// Small file helpers with clear errors.
#pragma once

#include <string>

#include "lift/common/status.h"

namespace lift {

// Writes bytes to <path>.tmp.<pid>, fsyncs, renames over path (atomic on
// POSIX), creating parent directories. Throws std::runtime_error naming path.
void WriteFileAtomic(const std::string& path, const std::string& bytes);
// Whole file; NotFound / Internal with the path on failure.
Result<std::string> ReadFile(const std::string& path);
// mkdir -p; throws std::runtime_error on failure.
void MakeDirs(const std::string& path);

}  // namespace lift
