// Small filesystem helpers shared by every writer: atomic replace and path joining.
#ifndef IVORY_DATA_FILE_UTIL_H_
#define IVORY_DATA_FILE_UTIL_H_

#include <string>

namespace ivory {

// Writes `contents` to `path` through a temporary file in the same folder and a rename, so a
// reader (or a crash) never sees half a file.
bool WriteFileAtomic(const std::string& path, const std::string& contents, std::string* error);

// A temporary path beside `path` (same folder, so rename(2) is atomic).
std::string TemporaryPathFor(const std::string& path);

// Renames `from` to `to`, replacing `to`.
bool RenameFile(const std::string& from, const std::string& to, std::string* error);

bool ReadFile(const std::string& path, std::string* contents, std::string* error);

// `relative` resolved against `base_dir` unless it is absolute.
std::string ResolvePath(const std::string& base_dir, const std::string& relative);

bool MakeDirectories(const std::string& dir, std::string* error);

}  // namespace ivory

#endif  // IVORY_DATA_FILE_UTIL_H_
