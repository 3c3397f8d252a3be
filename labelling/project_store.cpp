#include "labelling/project_store.h"

#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "labelling/project_schema.h"
#include "labelling/sqlite_db.h"
#include "labelling/store_internal.h"

namespace twinlabel {
namespace fs = std::filesystem;
using store_internal::Guarded;

namespace {

constexpr int kBusyTimeoutMs = 5000;
// Page cache per connection (KiB, as a negative cache_size): bulk writes of 300,000 poses stay in memory.
constexpr int kCacheKiB = 32768;

struct HeaderInfo {
  bool is_sqlite = false;
  int32_t user_version = 0;
  int32_t application_id = 0;
};

int32_t BigEndian32(const unsigned char* p) {
  return static_cast<int32_t>((uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3]);
}

// Reads the 100-byte SQLite header without opening the file through SQLite, so foreign files stay untouched.
HeaderInfo ReadHeader(const std::string& path) {
  HeaderInfo info;
  std::ifstream in(path, std::ios::binary);
  unsigned char header[100] = {};
  if (!in.read(reinterpret_cast<char*>(header), sizeof(header))) return info;
  static const char kMagic[] = "SQLite format 3";  // 16 bytes with the terminating zero
  info.is_sqlite = std::equal(kMagic, kMagic + 16, reinterpret_cast<const char*>(header));
  info.user_version = BigEndian32(header + 60);
  info.application_id = BigEndian32(header + 68);
  return info;
}

// True when the current user may write the file AND it has a write permission bit (root ignores permissions,
// but a file someone made read-only should be treated as read-only by everyone).
bool FileWritable(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;
  if ((st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0) return false;
  return ::access(path.c_str(), W_OK) == 0;
}

std::string UriEscape(const std::string& path) {
  std::string out;
  for (unsigned char c : path) {
    if (c == '%' || c == '?' || c == '#' || c < 0x20) {
      char buf[4];
      std::snprintf(buf, sizeof(buf), "%%%02X", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

int32_t PragmaInt(sqlite3* db, const char* pragma) {
  sqlite::Statement s(db, std::string("PRAGMA ") + pragma);
  return s.Step() ? static_cast<int32_t>(s.Int(0)) : 0;
}

std::string DefaultAuthor() {
  if (const char* user = std::getenv("USER"); user && *user) return user;
  if (const char* user = std::getenv("USERNAME"); user && *user) return user;
  return "unknown";
}

void CloseQuietly(sqlite3* db) {
  if (db) sqlite3_close_v2(db);
}

}  // namespace

std::string NowIso8601() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

int ProjectStore::SchemaVersion() { return schema::kCurrentVersion; }

ProjectStore::~ProjectStore() { CloseQuietly(db_); }

StatusOr<std::unique_ptr<ProjectStore>> ProjectStore::Create(const std::string& path) {
  std::error_code ec;
  if (fs::exists(path, ec))
    return Status::Error("cannot create project " + path + ": the file exists (add a sequence with `twinlabel new` "
                         "on it, or choose another name)");
  const fs::path parent = fs::absolute(path).parent_path();
  if (!fs::is_directory(parent, ec)) return Status::Error("cannot create project " + path + ": no folder " + parent.string());
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                           nullptr);
  auto cleanup = [&] {
    CloseQuietly(db);
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path + suffix, ec);
  };
  try {
    sqlite::Check(db, rc, "create " + path);
    sqlite3_busy_timeout(db, kBusyTimeoutMs);
    sqlite::Exec(db, "PRAGMA application_id = " + std::to_string(schema::kApplicationId));
    sqlite::Exec(db, "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; PRAGMA foreign_keys = ON");
    int depth = 0;
    sqlite::Transaction transaction(db, &depth);
    schema::CreateCurrent(db);
    const std::string now = NowIso8601();
    sqlite::Statement m(db, "INSERT INTO schema_migrations (version, applied_at, description) VALUES (?, ?, ?)");
    m.BindInt(1, schema::kCurrentVersion).BindText(2, now).BindText(3, "created");
    m.Run();
    sqlite::Statement s(db, "INSERT INTO settings (key, value) VALUES ('created_at', ?)");
    s.BindText(1, now);
    s.Run();
    sqlite::Exec(db, "PRAGMA user_version = " + std::to_string(schema::kCurrentVersion));
    transaction.Commit();
  } catch (const sqlite::SqliteError& e) {
    cleanup();
    return Status::Error("cannot create project " + path + ": " + e.what());
  }
  CloseQuietly(db);
  return Open(path, OpenMode::kReadWrite);
}

StatusOr<std::unique_ptr<ProjectStore>> ProjectStore::Open(const std::string& path, OpenMode mode) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Status::Error("no such project file: " + path);
  if (!fs::is_regular_file(path, ec)) return Status::Error("not a project file (not a regular file): " + path);
  const HeaderInfo header = ReadHeader(path);
  if (!header.is_sqlite)
    return Status::Error(path + " is not a twinlabel project (not an SQLite database); the file was not changed");
  if (header.application_id != schema::kApplicationId)
    return Status::Error(path + " is an SQLite database of another program, not a twinlabel project; the file was "
                                "not changed");
  if (header.user_version > schema::kCurrentVersion)
    return Status::Error(path + " was written by a newer twinlabel (project schema v" +
                         std::to_string(header.user_version) + ", this build reads up to v" +
                         std::to_string(schema::kCurrentVersion) + "); update twinlabel. The file was not changed");
  bool read_only = mode == OpenMode::kReadOnly;
  std::string reason = read_only ? "opened read-only" : "";
  if (!read_only && !FileWritable(path)) {
    read_only = true;
    reason = "the file is not writable (check its permissions)";
  }
  if (!read_only && !FileWritable(fs::absolute(path).parent_path().string())) {
    read_only = true;
    reason = "its folder is not writable (SQLite needs to write beside the file)";
  }
  return Connect(path, read_only, reason);
}

StatusOr<std::unique_ptr<ProjectStore>> ProjectStore::Connect(const std::string& path, bool read_only,
                                                              const std::string& reason) {
  std::unique_ptr<ProjectStore> store(new ProjectStore());
  store->path_ = path;
  store->folder_ = fs::absolute(path).parent_path().lexically_normal().string();
  store->read_only_ = read_only;
  store->read_only_reason_ = reason;
  try {
    const int flags = (read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE) | SQLITE_OPEN_FULLMUTEX |
                      SQLITE_OPEN_URI;
    int rc = sqlite3_open_v2(("file:" + UriEscape(path)).c_str(), &store->db_, flags, nullptr);
    sqlite::Check(store->db_, rc, "open " + path);
    sqlite3_busy_timeout(store->db_, kBusyTimeoutMs);
    sqlite::Exec(store->db_, "PRAGMA cache_size = -" + std::to_string(kCacheKiB));
    int32_t version = 0;
    int32_t app_id = 0;
    try {
      version = PragmaInt(store->db_, "user_version");
      app_id = PragmaInt(store->db_, "application_id");
    } catch (const sqlite::SqliteError& e) {
      if (!read_only || (e.code() & 0xff) != SQLITE_CANTOPEN) throw;
      // A WAL project in a folder we cannot write: read it as an immutable file.
      CloseQuietly(store->db_);
      store->db_ = nullptr;
      rc = sqlite3_open_v2(("file:" + UriEscape(path) + "?immutable=1").c_str(), &store->db_, flags, nullptr);
      sqlite::Check(store->db_, rc, "open " + path);
      version = PragmaInt(store->db_, "user_version");
      app_id = PragmaInt(store->db_, "application_id");
    }
    if (app_id != schema::kApplicationId)
      return Status::Error(path + " is not a twinlabel project; the file was not changed");
    if (version > schema::kCurrentVersion)
      return Status::Error(path + " was written by a newer twinlabel (project schema v" + std::to_string(version) +
                           ", this build reads up to v" + std::to_string(schema::kCurrentVersion) +
                           "); update twinlabel. The file was not changed");
    if (read_only) {
      if (version < schema::kCurrentVersion)
        return Status::Error(path + " uses the older project schema v" + std::to_string(version) +
                             " and is read-only (" + reason + "); open it writable once to upgrade it");
      sqlite::Exec(store->db_, "PRAGMA query_only = ON");
    } else {
      if (version < schema::kCurrentVersion) {
        const std::string backup = path + ".v" + std::to_string(version) + ".bak";
        std::error_code ec;
        if (!fs::exists(backup, ec)) {
          sqlite::Statement vacuum(store->db_, "VACUUM INTO ?");
          vacuum.BindText(1, backup);
          vacuum.Run();
        }
        schema::MigrateToCurrent(store->db_, version, NowIso8601());
      }
      sqlite::Exec(store->db_, "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; PRAGMA foreign_keys = ON");
    }
    sqlite::Statement author(store->db_, "SELECT value FROM settings WHERE key = 'author'");
    store->author_ = author.Step() && !author.Text(0).empty() ? author.Text(0) : DefaultAuthor();
    store->seen_data_version_ = PragmaInt(store->db_, "data_version");
  } catch (const sqlite::SqliteError& e) {
    return Status::Error("cannot open project " + path + ": " + e.what());
  }
  return store;
}

StatusOr<bool> ProjectStore::ChangedElsewhere() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  try {
    // data_version moves when another connection commits, never for this connection's own commits.
    const int64_t version = PragmaInt(db_, "data_version");
    const bool changed = version != seen_data_version_;
    seen_data_version_ = version;
    return changed;
  } catch (const sqlite::SqliteError& e) {
    return Status::Error(std::string("cannot read project ") + path_ + ": " + e.what());
  }
}

Status ProjectStore::CheckWritable(const std::string& what) const {
  if (!read_only_) return Status::Ok();
  return Status::Error("cannot " + what + ": project " + path_ + " is read-only (" + read_only_reason_ + ")");
}

std::string ProjectStore::RelativePath(const std::string& path) const {
  if (path.empty()) return path;
  const fs::path absolute = fs::absolute(path).lexically_normal();
  const fs::path relative = absolute.lexically_relative(folder_);
  return relative.empty() ? absolute.string() : relative.generic_string();
}

std::string ProjectStore::ResolvePath(const std::string& stored) const {
  if (stored.empty()) return stored;
  const fs::path p(stored);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(folder_) / p).lexically_normal().string();
}

Status ProjectStore::RunInTransaction(const std::function<Status()>& body) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("save changes"); !s.ok()) return s;
  return Guarded("save changes", [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    Status result = body();
    if (!result.ok()) return result;  // the transaction's destructor rolls back
    transaction.Commit();
    return Status::Ok();
  });
}

void ProjectStore::Audit(const std::string& action, const std::string& target, const std::string& before_json,
                         const std::string& after_json) {
  sqlite::Statement s(db_, "INSERT INTO audit_log (time, author, action, target, before_json, after_json) "
                           "VALUES (?, ?, ?, ?, ?, ?)");
  s.BindText(1, NowIso8601()).BindText(2, author_).BindText(3, action).BindText(4, target);
  s.BindText(5, before_json.empty() ? "null" : before_json).BindText(6, after_json.empty() ? "null" : after_json);
  s.Run();
}

Status ProjectStore::SetSetting(const std::string& key, const std::string& value) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("change setting " + key); !s.ok()) return s;
  if (key.empty()) return Status::Error("a setting needs a name");
  return Guarded("change setting " + key, [&]() -> Status {
    sqlite::Transaction transaction(db_, &depth_);
    sqlite::Statement get(db_, "SELECT value FROM settings WHERE key = ?");
    get.BindText(1, key);
    const nlohmann::json before = get.Step() ? nlohmann::json(get.Text(0)) : nlohmann::json();
    sqlite::Statement put(db_, "INSERT OR REPLACE INTO settings (key, value) VALUES (?, ?)");
    put.BindText(1, key).BindText(2, value);
    put.Run();
    Audit("set_setting", key, before.dump(), nlohmann::json(value).dump());
    transaction.Commit();
    if (key == "author" && !value.empty()) author_ = value;
    return Status::Ok();
  });
}

Status ProjectStore::SetUiState(const std::string& key, const std::string& value) {
  std::lock_guard lock(mutex_);
  if (Status s = CheckWritable("save the view state"); !s.ok()) return s;
  return Guarded("save the view state", [&]() -> Status {
    sqlite::Statement put(db_, "INSERT OR REPLACE INTO settings (key, value) VALUES (?, ?)");
    put.BindText(1, "ui." + key).BindText(2, value);
    put.Run();
    return Status::Ok();
  });
}

StatusOr<std::optional<std::string>> ProjectStore::GetSetting(const std::string& key) const {
  std::lock_guard lock(mutex_);
  return Guarded("read setting " + key, [&]() -> StatusOr<std::optional<std::string>> {
    sqlite::Statement get(db_, "SELECT value FROM settings WHERE key = ?");
    get.BindText(1, key);
    if (!get.Step()) return std::optional<std::string>();
    return std::optional<std::string>(get.Text(0));
  });
}

StatusOr<std::map<std::string, std::string>> ProjectStore::Settings() const {
  std::lock_guard lock(mutex_);
  return Guarded("read settings", [&]() -> StatusOr<std::map<std::string, std::string>> {
    std::map<std::string, std::string> out;
    sqlite::Statement get(db_, "SELECT key, value FROM settings ORDER BY key");
    while (get.Step()) out[get.Text(0)] = get.Text(1);
    return out;
  });
}

StatusOr<std::vector<AuditEntry>> ProjectStore::ReadAudit(int64_t after_id, int64_t limit) const {
  std::lock_guard lock(mutex_);
  return Guarded("read the audit log", [&]() -> StatusOr<std::vector<AuditEntry>> {
    sqlite::Statement get(db_, "SELECT id, time, author, action, target, before_json, after_json FROM audit_log "
                               "WHERE id > ? ORDER BY id LIMIT ?");
    get.BindInt(1, after_id).BindInt(2, limit > 0 ? limit : -1);
    std::vector<AuditEntry> out;
    while (get.Step()) {
      AuditEntry e;
      e.id = get.Int(0);
      e.time = get.Text(1);
      e.author = get.Text(2);
      e.action = get.Text(3);
      e.target = get.Text(4);
      e.before_json = get.Text(5);
      e.after_json = get.Text(6);
      out.push_back(std::move(e));
    }
    return out;
  });
}

StatusOr<int64_t> ProjectStore::LastAuditId() const {
  std::lock_guard lock(mutex_);
  return Guarded("read the audit log", [&]() -> StatusOr<int64_t> {
    sqlite::Statement get(db_, "SELECT COALESCE(MAX(id), 0) FROM audit_log");
    return get.Step() ? get.Int(0) : int64_t{0};
  });
}

StatusOr<std::vector<SequenceSummary>> ProjectStore::Summarise() const {
  std::lock_guard lock(mutex_);
  StatusOr<std::vector<SequenceRecord>> sequences = ListSequences();
  if (!sequences.ok()) return sequences.status();
  return Guarded("summarise the project", [&]() -> StatusOr<std::vector<SequenceSummary>> {
    std::vector<SequenceSummary> out;
    sqlite::Statement keys(db_, "SELECT COUNT(*) FROM keyframes WHERE sequence_id = ?");
    sqlite::Statement poses(db_, "SELECT source, COUNT(*) FROM frame_poses WHERE sequence_id = ? GROUP BY source");
    sqlite::Statement flags(db_, "SELECT COUNT(*), COALESCE(SUM(review = 'open'), 0) FROM anomalies "
                                 "WHERE sequence_id = ?");
    for (const SequenceRecord& seq : *sequences) {
      SequenceSummary s;
      s.sequence = seq;
      s.posed_frames_by_source.assign(kNumPoseSources, 0);
      keys.Reset();
      keys.BindInt(1, seq.id);
      if (keys.Step()) s.num_keyframes = keys.Int(0);
      poses.Reset();
      poses.BindInt(1, seq.id);
      while (poses.Step()) {
        const int64_t source = poses.Int(0);
        if (source >= 0 && source < kNumPoseSources) s.posed_frames_by_source[source] = poses.Int(1);
        s.num_posed_frames += poses.Int(1);
      }
      flags.Reset();
      flags.BindInt(1, seq.id);
      if (flags.Step()) {
        s.num_anomalies = flags.Int(0);
        s.num_open_anomalies = flags.Int(1);
      }
      out.push_back(std::move(s));
    }
    return out;
  });
}

}  // namespace twinlabel
