#pragma once
// Helpers shared by the project_store*.cpp files (internal to labelling/).
#include <string>

#include "core/status.h"
#include "labelling/sqlite_db.h"

namespace twinlabel::store_internal {

// Runs f(), turning an SqliteError into a Status "<what>: <message>". f returns Status or StatusOr<T>.
template <typename F>
auto Guarded(const std::string& what, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const sqlite::SqliteError& e) {
    return Status::Error(what + ": " + e.what());
  }
}

// Throws an SqliteError that reads as a user error (unknown id, invalid argument).
[[noreturn]] inline void Refuse(const std::string& message) { throw sqlite::SqliteError(SQLITE_MISUSE, message); }

}  // namespace twinlabel::store_internal
