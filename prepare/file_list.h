// Comma-separated file lists of ivory_prepare's flags, with shell wildcards expanded.
#ifndef IVORY_PREPARE_FILE_LIST_H_
#define IVORY_PREPARE_FILE_LIST_H_

#include <string>
#include <vector>

namespace ivory {

// The non-empty items of a comma-separated list.
std::vector<std::string> SplitList(const std::string& list);

// Appends to *out each item of `list` as is or, when it holds a wildcard (* ? [), the files it
// matches (sorted); false with *error naming --flag and the pattern when one matches nothing.
bool ExpandFileList(const std::string& flag, const std::string& list, std::vector<std::string>* out,
                    std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_FILE_LIST_H_
