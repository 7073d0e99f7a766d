// SQLite statements and transactions of the catalog (catalog*.cpp alone), and its failures.
#pragma once
#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <variant>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/base/error.hpp"
#include "shields/model/params.hpp"

namespace shields::sweep {

// A failure of SQLite: the disk or the file system (full, read-only, unreadable) is an I/O failure
// (IoError, exit 5: README "Failure behaviour"), anything else a bad catalog (Error, exit 2).
[[noreturn]] inline void catalog_failure(sqlite3* db, int rc, const std::string& what) {
  const int primary = rc & 0xff;
  const std::string message = fmt::format("catalog: {}{}", db ? sqlite3_errmsg(db) : sqlite3_errstr(rc), what);
  if (primary == SQLITE_FULL || primary == SQLITE_IOERR || primary == SQLITE_READONLY ||
      primary == SQLITE_CANTOPEN || primary == SQLITE_NOMEM)
    throw IoError(message + (primary == SQLITE_FULL ? " (the disk is full)" : ""));
  throw Error(message);
}

// RAII prepared statement.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql) : db_(db) {
    if (const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr); rc != SQLITE_OK)
      catalog_failure(db, rc, fmt::format(" (in: {})", sql.substr(0, 120)));
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  sqlite3_stmt* get() { return s_; }
  void bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void bind(int i, const char* v) { bind(i, std::string(v)); }
  void bind(int i, double v) {
    if (std::isfinite(v)) sqlite3_bind_double(s_, i, v);
    else if (std::isnan(v)) sqlite3_bind_null(s_, i);
    else sqlite3_bind_double(s_, i, v);  // SQLite stores +-Inf
  }
  void bind(int i, std::int64_t v) { sqlite3_bind_int64(s_, i, v); }
  void bind(int i, int v) { sqlite3_bind_int64(s_, i, v); }
  void bind_null(int i) { sqlite3_bind_null(s_, i); }
  void bind_value(int i, const ParamValue& v) {
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, bool>) bind(i, std::int64_t{x ? 1 : 0});
          else if constexpr (std::is_same_v<T, std::int64_t>) bind(i, x);
          else if constexpr (std::is_same_v<T, double>) bind(i, x);
          else if constexpr (std::is_same_v<T, std::string>) bind(i, x);
          else bind(i, format_value(v));
        },
        v);
  }
  // Binds a JSON number or null.
  void bind_json(int i, const nlohmann::json* j) {
    if (!j || j->is_null()) bind_null(i);
    else if (j->is_number_integer()) bind(i, j->get<std::int64_t>());
    else if (j->is_number()) bind(i, j->get<double>());
    else if (j->is_string()) bind(i, j->get<std::string>());
    else bind(i, j->dump());
  }
  bool step() {
    int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    catalog_failure(db_, rc, "");
  }
  std::string text(int col) {
    const unsigned char* t = sqlite3_column_text(s_, col);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  bool null(int col) { return sqlite3_column_type(s_, col) == SQLITE_NULL; }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { run("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    run("COMMIT");
    done_ = true;
  }

 private:
  void run(const char* sql) {
    if (const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr); rc != SQLITE_OK)
      catalog_failure(db_, rc, fmt::format(" (in: {})", sql));
  }
  sqlite3* db_;
  bool done_ = false;
};

}  // namespace shields::sweep
