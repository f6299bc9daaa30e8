// Small file helpers with clear errors.
#pragma once

#include <string>

#include "lift/common/status.h"

namespace lift {

// Writes bytes to <path>.tmp.<pid>, fsyncs, renames over path (atomic on
// POSIX) and fsyncs the directory, creating parent directories: after a
// crash the file holds the old or the whole new content. Throws
// std::runtime_error naming the path (the temp file is removed).
void WriteFileAtomic(const std::string& path, const std::string& bytes);
// Test seam for fault injection: the n-th WriteFileAtomic from now (n >= 1)
// fails as if the disk were full (ENOSPC); 0 cancels. Process-wide.
void FailNthWriteForTesting(int n);
// Whole file; NotFound / Internal with the path on failure.
Result<std::string> ReadFile(const std::string& path);
// mkdir -p; throws std::runtime_error on failure.
void MakeDirs(const std::string& path);

}  // namespace lift
