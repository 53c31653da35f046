#include "prepare/file_list.h"

#include <glob.h>

namespace ivory {

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= list.size()) {
    const size_t comma = list.find(',', start);
    const std::string item = list.substr(start, comma == std::string::npos ? comma : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

bool ExpandFileList(const std::string& flag, const std::string& list, std::vector<std::string>* out,
                    std::string* error) {
  for (const std::string& item : SplitList(list)) {
    if (item.find_first_of("*?[") == std::string::npos) {
      out->push_back(item);
      continue;
    }
    glob_t g;
    const int rc = glob(item.c_str(), 0, nullptr, &g);
    if (rc != 0) {
      globfree(&g);
      *error = "--" + flag + "=" + list + ": pattern " + item + " matches no file";
      return false;
    }
    for (size_t i = 0; i < g.gl_pathc; ++i) out->push_back(g.gl_pathv[i]);
    globfree(&g);
  }
  return true;
}

}  // namespace ivory
