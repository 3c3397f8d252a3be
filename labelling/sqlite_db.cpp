#include "labelling/sqlite_db.h"

#include <cmath>
#include <cstring>

namespace twinlabel::sqlite {
namespace {

// The extended code of the call that just failed on `db` (it says which I/O failed), else `rc`.
int ExtendedCode(sqlite3* db, int rc) {
  if (db == nullptr) return rc;
  const int extended = sqlite3_extended_errcode(db);
  return (extended & 0xff) == (rc & 0xff) ? extended : rc;
}

}  // namespace

std::string Explain(int code, const std::string& detail) {
  switch (code & 0xff) {
    case SQLITE_READONLY:
      return "the project file is read-only (" + detail + ")";
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return "the project is locked by another program writing to it; try again when it has finished (" + detail + ")";
    case SQLITE_FULL:
      return "the disk is full (" + detail + ")";
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return "the project file is damaged or not a project (" + detail + ")";
    case SQLITE_CANTOPEN:
      return "cannot open the project file (" + detail + ")";
    case SQLITE_IOERR:
      // Writes failing with EFBIG/EIO (a file size limit, a failing disk) come here, ENOSPC as SQLITE_FULL.
      if (code == SQLITE_IOERR_WRITE || code == SQLITE_IOERR_FSYNC || code == SQLITE_IOERR_TRUNCATE ||
          code == SQLITE_IOERR_SHMSIZE)
        return "cannot write the project file: the disk may be full or failing (" + detail + ")";
      return "disk I/O error (" + detail + ")";
    default:
      return detail;
  }
}

void Check(sqlite3* db, int rc, std::string_view what) {
  if (rc == SQLITE_OK || rc == SQLITE_ROW || rc == SQLITE_DONE) return;
  std::string detail = std::string(what) + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  if (db && ((rc & 0xff) == SQLITE_IOERR || (rc & 0xff) == SQLITE_FULL) && sqlite3_system_errno(db) != 0)
    detail += std::string(": ") + std::strerror(sqlite3_system_errno(db));
  throw SqliteError(rc, Explain(ExtendedCode(db, rc), detail));
}

void Exec(sqlite3* db, std::string_view sql) {
  char* error = nullptr;
  const int rc = sqlite3_exec(db, std::string(sql).c_str(), nullptr, nullptr, &error);
  if (rc != SQLITE_OK) {
    std::string detail = std::string(error ? error : sqlite3_errstr(rc));
    sqlite3_free(error);
    if (((rc & 0xff) == SQLITE_IOERR || (rc & 0xff) == SQLITE_FULL) && sqlite3_system_errno(db) != 0)
      detail += std::string(": ") + std::strerror(sqlite3_system_errno(db));
    throw SqliteError(rc, Explain(ExtendedCode(db, rc), detail));
  }
}

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
  const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
  Check(db, rc, "prepare");
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::BindInt(int index, int64_t value) {
  Check(db_, sqlite3_bind_int64(stmt_, index, value), "bind");
  return *this;
}

Statement& Statement::BindReal(int index, double value) {
  if (!std::isfinite(value)) return BindNull(index);
  Check(db_, sqlite3_bind_double(stmt_, index, value), "bind");
  return *this;
}

Statement& Statement::BindText(int index, std::string_view value) {
  Check(db_, sqlite3_bind_text(stmt_, index, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT), "bind");
  return *this;
}

Statement& Statement::BindNull(int index) {
  Check(db_, sqlite3_bind_null(stmt_, index), "bind");
  return *this;
}

bool Statement::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  Check(db_, rc, "step");
  return false;
}

void Statement::Run() {
  while (Step()) {
  }
}

void Statement::Reset() {
  sqlite3_reset(stmt_);
}

double Statement::Real(int col) const {
  if (IsNull(col)) return std::nan("");
  return sqlite3_column_double(stmt_, col);
}

std::string Statement::Text(int col) const {
  const unsigned char* text = sqlite3_column_text(stmt_, col);
  if (!text) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<size_t>(sqlite3_column_bytes(stmt_, col)));
}

Transaction::Transaction(sqlite3* db, int* depth) : db_(db), depth_(depth), level_(*depth) {
  if (level_ == 0) Exec(db_, "BEGIN IMMEDIATE");
  else Exec(db_, "SAVEPOINT sp" + std::to_string(level_));
  ++*depth_;
}

Transaction::~Transaction() {
  if (done_) return;
  --*depth_;
  try {
    if (level_ == 0) {
      Exec(db_, "ROLLBACK");
    } else {
      const std::string name = "sp" + std::to_string(level_);
      Exec(db_, "ROLLBACK TO " + name);
      Exec(db_, "RELEASE " + name);
    }
  } catch (const SqliteError&) {
    // The transaction may already be rolled back by SQLite itself (e.g. after SQLITE_FULL).
  }
}

void Transaction::Commit() {
  if (level_ == 0) Exec(db_, "COMMIT");
  else Exec(db_, "RELEASE sp" + std::to_string(level_));
  --*depth_;
  done_ = true;
}

}  // namespace twinlabel::sqlite
