#pragma once
// Files derived from a user's file (a video's frame index, its scrub proxy) are kept in the user's cache folder,
// never beside the original (recordings and shared data folders belong to someone else).
#include <string>

namespace twinlabel {

// The cache root: $TWINLABEL_CACHE_DIR, else $XDG_CACHE_HOME/twinlabel, else ~/.cache/twinlabel, else the system
// temp folder's twinlabel-cache.
std::string UserCacheRoot();

// <root>/<folder>/<file name of source>-<hash of its absolute path><suffix>: one cache file per source file.
std::string UserCacheFile(const std::string& source_path, const std::string& folder, const std::string& suffix);

}  // namespace twinlabel
