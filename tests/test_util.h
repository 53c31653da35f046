// Helpers shared by tests.
#ifndef IVORY_TESTS_TEST_UTIL_H_
#define IVORY_TESTS_TEST_UTIL_H_

#include <unistd.h>

#include <filesystem>
#include <string>

namespace ivory {

// A fresh empty directory under the system temp folder, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "ivory") {
    std::string tmpl = (std::filesystem::temp_directory_path() / (tag + "-XXXXXX")).string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace ivory

#endif  // IVORY_TESTS_TEST_UTIL_H_
