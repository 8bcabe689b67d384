// Internal to gyrosyn::service_http: the files of the results page (synthesis/service/http/web/),
// compiled into the executable by web/embed.cmake, so the page works without files or network.
#pragma once

#include <string_view>
#include <vector>

namespace gyrosyn::synthesis::http_internal {

struct WebFile {
  std::string_view name;  ///< file name, e.g. "app.js"
  std::string_view body;  ///< its bytes
};

/// Every file of web/ (index.html, shell.js, app.js, app.css).
const std::vector<WebFile>& WebFiles();

}  // namespace gyrosyn::synthesis::http_internal
