#include "ipt/bridge/sqlite.hpp"

#include <stdexcept>

namespace ipt::bridge {

Database::Database(const std::string& path) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("cannot open database " + path + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  // WAL + synchronous=FULL: every COMMIT fsyncs the WAL before it returns. Acks hang on these
  // commits: the archive acknowledges a chunk (and the bridge then releases it and acks it down to
  // the node, which deletes it) right after its COMMIT, and the bridge acks the node only what it
  // committed to custody. With NORMAL a commit survives a process kill but may roll back after a
  // power cut (the WAL is synced only at checkpoints) while its ack is already out: a reading
  // deleted on the node and lost here. FULL costs one fsync per commit (one per chunk).
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
}

Database::~Database() {
  if (db_ != nullptr) sqlite3_close(db_);
}

std::int64_t Database::pragma(const std::string& name) {
  Statement st(*this, ("PRAGMA " + name).c_str());
  if (!st.step()) fail("PRAGMA " + name + " returned no value");
  const std::int64_t v = st.col_int(0);
  st.reset();
  return v;
}

void Database::fail(const std::string& what) {
  throw std::runtime_error("database " + path_ + ": " + what + ": " + sqlite3_errmsg(db_));
}

void Database::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err != nullptr ? err : "?";
    sqlite3_free(err);
    throw std::runtime_error("database " + path_ + ": '" + sql.substr(0, 60) + "': " + msg);
  }
}

Statement::Statement(Database& db, const char* sql) : db_(db) {
  if (sqlite3_prepare_v2(db.get(), sql, -1, &stmt_, nullptr) != SQLITE_OK) {
    db.fail(std::string("prepare '") + sql + "'");
  }
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::bind(int i, std::int64_t v) {
  sqlite3_bind_int64(stmt_, i, v);
  return *this;
}
Statement& Statement::bind(int i, double v) {
  sqlite3_bind_double(stmt_, i, v);
  return *this;
}
Statement& Statement::bind(int i, const std::string& v) {
  sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc != SQLITE_DONE) {
    reset();
    db_.fail("step");
  }
  reset();
  return false;
}

int Statement::run() {
  while (step()) {
  }
  return sqlite3_changes(db_.get());
}

std::string Statement::col_text(int i) const {
  const auto* t = sqlite3_column_text(stmt_, i);
  return t != nullptr ? reinterpret_cast<const char*>(t) : "";
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

}  // namespace ipt::bridge
