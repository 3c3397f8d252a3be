#pragma once
// AssetLibraryVersions() (assets/library_versions.h) and SQLite's run-time version.
#include <vector>

#include "assets/library_versions.h"

namespace twinlabel {

std::vector<LibraryVersion> LibraryVersions();

}  // namespace twinlabel
