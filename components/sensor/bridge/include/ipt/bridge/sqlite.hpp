// Minimal RAII over sqlite3 for the bridge's and the archive's stores: a database and prepared
// statements. Errors throw std::runtime_error naming the file and SQLite's message.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>

namespace ipt::bridge {

class Database {
 public:
  explicit Database(const std::string& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  void exec(const std::string& sql);
  // The integer value of `PRAGMA name` on this connection (e.g. synchronous: 2 = FULL).
  std::int64_t pragma(const std::string& name);
  sqlite3* get() { return db_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what);

 private:
  sqlite3* db_{nullptr};
  std::string path_;
};

class Statement {
 public:
  Statement(Database& db, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, double v);
  Statement& bind(int i, const std::string& v);
  // True while a row is available; false when done. Resets itself when done.
  bool step();
  // Runs to completion; returns sqlite3_changes.
  int run();
  std::int64_t col_int(int i) const { return sqlite3_column_int64(stmt_, i); }
  double col_double(int i) const { return sqlite3_column_double(stmt_, i); }
  std::string col_text(int i) const;
  void reset();

 private:
  Database& db_;
  sqlite3_stmt* stmt_{nullptr};
};

// BEGIN IMMEDIATE ... COMMIT, rolled back if not committed.
class Transaction {
 public:
  explicit Transaction(Database& db) : db_(db) { db_.exec("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    db_.exec("COMMIT");
    done_ = true;
  }

 private:
  Database& db_;
  bool done_{false};
};

}  // namespace ipt::bridge
