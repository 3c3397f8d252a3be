#pragma once
// Schema of the .twinlabel SQLite file and its forward migrations (internal to labelling/). The version lives in
// PRAGMA user_version, the file type in PRAGMA application_id.
#include <sqlite3.h>

#include <cstdint>
#include <string>

namespace twinlabel::schema {

// "TWNL": marks an SQLite file as a twinlabel project.
inline constexpr int32_t kApplicationId = 0x54574E4C;
// The version this build writes. Files with a lower version are migrated on open; higher ones are refused.
inline constexpr int kCurrentVersion = 6;

// Creates every table of the current version in an empty database (inside the caller's transaction).
void CreateCurrent(sqlite3* db);

// One forward step: applied to a file at version `from`, leaves it at `from + 1` (inside one transaction).
struct Migration {
  int from;
  const char* description;
  void (*apply)(sqlite3* db);
};
// The migration table, ordered by `from`.
const Migration* Migrations(int* count);

// Runs every migration from `version` to kCurrentVersion in one transaction, recording each in
// schema_migrations. Throws sqlite::SqliteError on failure (the file is then unchanged).
void MigrateToCurrent(sqlite3* db, int version, const std::string& now);

}  // namespace twinlabel::schema
