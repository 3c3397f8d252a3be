#include "labelling/library_versions.h"

#include <sqlite3.h>

namespace twinlabel {

std::vector<LibraryVersion> LibraryVersions() {
  std::vector<LibraryVersion> out = AssetLibraryVersions();
  out.push_back({"SQLite", sqlite3_libversion()});
  return out;
}

}  // namespace twinlabel
