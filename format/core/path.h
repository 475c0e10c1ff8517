// File-name helpers shared by every reader that picks a format by extension.
#pragma once

#include <string>
#include <string_view>

namespace slf {

// The extension of the path's last component, without the dot, in lower case ("PNG" -> "png");
// empty when that component has no dot. A dot in a folder name is not an extension.
inline std::string lower_extension(std::string_view path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) return {};
  std::string ext(path.substr(dot + 1));
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return ext;
}

}  // namespace slf
