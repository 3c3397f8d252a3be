#pragma once
// Thin RAII layer over the SQLite C API used by the project store (internal to labelling/). Failures throw
// SqliteError; the store catches them at its public boundary and returns a Status.
#include <sqlite3.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace twinlabel::sqlite {

// An SQLite failure: the result code and a message naming what was attempted.
class SqliteError : public std::runtime_error {
 public:
  SqliteError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// Throws SqliteError for a result code other than SQLITE_OK / SQLITE_ROW / SQLITE_DONE.
void Check(sqlite3* db, int rc, std::string_view what);
// Runs one or more statements without results.
void Exec(sqlite3* db, std::string_view sql);
// Message a user can act on for an SQLite result code (read-only, locked, disk full, corrupt ...).
std::string Explain(int code, const std::string& detail);

// A prepared statement. Bind indices are 1-based, column indices 0-based, as in the C API.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& BindInt(int index, int64_t value);
  // Non-finite values are bound as NULL.
  Statement& BindReal(int index, double value);
  Statement& BindText(int index, std::string_view value);
  Statement& BindNull(int index);
  // Steps once: true when a row is available, false when the statement is done.
  bool Step();
  // Steps a statement that returns no rows.
  void Run();
  // Resets for re-execution with new bindings (bindings are kept unless rebound).
  void Reset();

  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  // NULL reads as NaN.
  double Real(int col) const;
  // For NOT NULL columns on hot paths: no NULL check (NULL would read as 0).
  double RealNotNull(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string Text(int col) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE at depth 0, a SAVEPOINT inside an outer transaction; rolls back unless committed.
class Transaction {
 public:
  Transaction(sqlite3* db, int* depth);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void Commit();

 private:
  sqlite3* db_;
  int* depth_;
  int level_;
  bool done_ = false;
};

}  // namespace twinlabel::sqlite
