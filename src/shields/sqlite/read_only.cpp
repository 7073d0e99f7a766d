#include "shields/sqlite/read_only.hpp"

#include <fmt/format.h>

namespace shields::sqlite {

std::string uri(const std::filesystem::path& file, const std::string& options) {
  std::string text = "file:";
  for (const char c : std::filesystem::absolute(file).string()) {
    if (c == '%' || c == '?' || c == '#') text += fmt::format("%{:02X}", static_cast<unsigned char>(c));
    else text += c;
  }
  return text + "?" + options;
}

ReadOnly open_read_only(const std::filesystem::path& file) {
  ReadOnly r;
  for (const char* options : {"mode=ro", "mode=ro&immutable=1"}) {
    if (r.db) sqlite3_close(r.db);
    r = ReadOnly{};
    r.rc = sqlite3_open_v2(uri(file, options).c_str(), &r.db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI,
                           nullptr);
    if (r.rc != SQLITE_OK) {
      r.message = r.db ? sqlite3_errmsg(r.db) : "out of memory";
      sqlite3_close(r.db);
      r.db = nullptr;
      return r;
    }
    sqlite3_busy_timeout(r.db, 30000);
    r.rc = sqlite3_exec(r.db, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
    if (r.rc == SQLITE_OK) return r;
    r.message = sqlite3_errmsg(r.db);
    const int primary = r.rc & 0xff;
    if (primary != SQLITE_CANTOPEN && primary != SQLITE_READONLY && primary != SQLITE_IOERR) return r;
  }
  return r;
}

}  // namespace shields::sqlite
